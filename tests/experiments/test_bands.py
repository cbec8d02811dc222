"""The bands of the experiment plots: sample-and-hold on a grid, and their spread."""

from __future__ import annotations

import math

import numpy as np

from tinydsm.experiments.bands import band, on_grid


def test_a_series_holds_its_value_from_its_time_and_is_nan_before():
    grid = np.array([0.0, 0.5, 1.0, 2.5])
    assert np.array_equal(on_grid([0.5, 2.0], [1.0, 3.0], grid), [math.nan, 1.0, 1.0, 3.0], equal_nan=True)


def test_the_band_s_sd_is_the_sample_sd_the_sweep_table_gives():
    """im_health.png's "mean ± sd" and the sweep table's "mean ± sd" are one sd (ddof 1)."""
    grid = np.array([0.0, 1.0])
    runs = [([0.0], [1.0]), ([0.0], [2.0]), ([0.0, 1.0], [4.0, 6.0])]
    mean, lo, hi, sd = band(runs, grid)
    assert mean.tolist() == [7 / 3, 3.0] and lo.tolist() == [1.0, 1.0] and hi.tolist() == [4.0, 6.0]
    assert sd[0] == np.std([1.0, 2.0, 4.0], ddof=1) and sd[1] == np.std([1.0, 2.0, 6.0], ddof=1)
    _, _, _, one = band(runs[:1], grid)  # one run has no spread to give
    assert np.isnan(one).all()
