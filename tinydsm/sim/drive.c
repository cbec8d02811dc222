/* The world's motor and wheel-friction model, stepped with pymunk's own chipmunk.
 *
 * drive_advance is World._advance (tinydsm/sim/world.py) line for line: the same double
 * operations in the same order, so a trajectory is bit-identical to the Python loop's.
 * Built without floating-point contraction or builtins (tinydsm/sim/drive.py), so no FMA
 * fuses a product into a sum and cos/sin are libm's calls, as Python's math module makes.
 * Chipmunk is reached through function pointers taken from pymunk's module: the rigid
 * body is still integrated by cpSpaceStep, only the Python per-step loop is gone.
 */
#include <math.h>

#include "drive.h"

#define EPS_MS 1e-9 /* event times are compared in float ms (world.py _EPS_MS) */

static double clamp(double f, double bound) {
    return f > bound ? bound : f < -bound ? -bound : f;
}

double drive_advance(const drive_chipmunk *cp, void *space, void *body, const drive_params *p,
                     double e1, double e2, double t, double t_end, int stop_at_rest, int *rest_out) {
    const double m = p->mass, inv_m = 1.0 / p->mass, inv_i = 1.0 / p->moment;
    const double hb = p->half_track, dt = p->step_ms, rest_v = p->rest_speed;
    const double mu = p->mu_wheel, mu_lat = p->mu_lat;
    const drive_vec left = {0.0, hb}, right = {0.0, -hb};
    int rest = 0;
    while (t < t_end - EPS_MS) {
        const double h_ms = t_end - t < dt ? t_end - t : dt;
        const double h = h_ms / 1000.0;
        const drive_vec vel = cp->get_velocity(body);
        const double vx = vel.x, vy = vel.y;
        const double w = cp->get_angular_velocity(body);
        const double a = cp->get_angle(body);
        const double c = cos(a), s = sin(a);
        const double v = vx * c + vy * s;
        const double lat = vy * c - vx * s;
        const double d = p->couple * w;
        const double pl = e1 - p->c_motor * (v - w * hb) + d;
        const double pr = e2 - p->c_motor * (v + w * hb) - d;
        /* Friction impulses that stop each wheel, clamped to the Coulomb bound: two
         * Gauss-Seidel sweeps of the 2x2 problem (world.py explains). */
        const double a0 = h * inv_m;
        const double c0 = hb * hb * h * inv_i;
        const double aa = a0 + c0, bb = a0 - c0;
        const double vn = v + (pl + pr) * a0;
        const double wn = w + hb * (pr - pl) * h * inv_i;
        const double vl = vn - wn * hb, vr = vn + wn * hb;
        double fl = clamp(-vl / aa, mu);
        double fr = clamp(-(vr + bb * fl) / aa, mu);
        fl = clamp(-(vl + bb * fr) / aa, mu);
        fr = clamp(-(vr + bb * fl) / aa, mu);
        const double flat = clamp(-lat * m / h, mu_lat);
        const drive_vec force_l = {pl + fl, 0.5 * flat}, force_r = {pr + fr, 0.5 * flat};
        cp->apply_force_at_local_point(body, force_l, left);
        cp->apply_force_at_local_point(body, force_r, right);
        cp->space_step(space, h);
        t += h_ms;
        const double ul = vl + aa * fl + bb * fr, ur = vr + bb * fl + aa * fr, ulat = lat + flat * a0;
        rest = -rest_v < ul && ul < rest_v && -rest_v < ur && ur < rest_v && -rest_v < ulat && ulat < rest_v;
        if (rest && stop_at_rest) break;
    }
    *rest_out = rest;
    return t;
}
