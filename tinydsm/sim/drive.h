/* drive.c's interface; also the cffi cdef of its module (tinydsm/sim/drive.py), so it has no # lines. */

typedef struct { double x, y; } drive_vec; /* chipmunk's cpVect (cpFloat = double) */

/* The chipmunk functions drive_advance calls, taken from pymunk's own module. */
typedef struct {
    void (*space_step)(void *space, double dt);
    drive_vec (*get_velocity)(const void *body);
    double (*get_angular_velocity)(const void *body);
    double (*get_angle)(const void *body);
    void (*apply_force_at_local_point)(void *body, drive_vec force, drive_vec point);
} drive_chipmunk;

/* The constants of one _advance call, computed by World exactly as its Python loop does. */
typedef struct {
    double mass, moment;  /* kg, kg*mm^2: the body's, payload included */
    double c_motor;       /* back-EMF damping per wheel, stall force / free speed */
    double half_track;    /* mm */
    double couple;        /* yaw damping / track width */
    double mu_wheel, mu_lat; /* Coulomb bounds per wheel and sideways, mN */
    double rest_speed;    /* mm/s */
    double step_ms;       /* physics step */
} drive_params;

/* World._advance from t to t_end ms: returns the time reached, *rest_out whether at rest. */
double drive_advance(const drive_chipmunk *cp, void *space, void *body, const drive_params *p,
                     double e1, double e2, double t, double t_end, int stop_at_rest, int *rest_out);
