"""Development runs and what is measured on them: the paper's experiments.

- ``development``: one development run in the world, one row per step;
- ``jobs``: many runs across processes (a local pool or a Dask cluster), in job order;
- ``metrics``, ``summary``: E_t, N_max, H, mean fitness, IM Score, and a run's summary;
- ``plots``, ``bands``: the figures and their seed bands;
- ``paper``: the paper's reported numbers and its IM configurations;
- ``golden``: the golden runs (tests/golden/); ``replay``: a trace's steps, replayed;
- ``power_cuts``: a run cut off and resumed from the flash store;
- ``verify_cases``: the cases ``tinydsm verify`` checks.
"""
