"""Mean and min-max bands of many runs on a common time grid, for the experiment plots."""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = ["on_grid", "band"]


def on_grid(t: Sequence[float], y: Sequence[float], grid: np.ndarray) -> np.ndarray:
    """Sample-and-hold of a step series (the value after the last step at or before each grid time)."""
    t_arr = np.asarray(t, dtype=float)
    y_arr = np.asarray(y, dtype=float)
    idx = np.searchsorted(t_arr, grid, side="right") - 1
    out = np.full(grid.shape, np.nan)
    ok = idx >= 0
    out[ok] = y_arr[idx[ok]]
    return out


def band(series: Sequence[tuple[Sequence[float], Sequence[float]]], grid: np.ndarray
         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(mean, min, max, sd) across runs at each grid time; NaN where no run has a value. The sd is
    the sample's (ddof 1), as the sweep's table gives it beside the mean: NaN where only one run has a value."""
    stack = np.vstack([on_grid(t, y, grid) for t, y in series])
    with np.errstate(all="ignore"):
        valid = ~np.isnan(stack).all(axis=0)
        mean = np.full(grid.shape, np.nan)
        lo, hi, sd = mean.copy(), mean.copy(), mean.copy()
        mean[valid] = np.nanmean(stack[:, valid], axis=0)
        lo[valid] = np.nanmin(stack[:, valid], axis=0)
        hi[valid] = np.nanmax(stack[:, valid], axis=0)
        spread = (~np.isnan(stack)).sum(axis=0) > 1  # a sample sd needs two runs' values
        sd[spread] = np.nanstd(stack[:, spread], axis=0, ddof=1)
    return mean, lo, hi, sd
