"""Block averages and jackknife errors (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989))."""

from __future__ import annotations

import numpy as np


def block_mean(values: np.ndarray) -> tuple[float, float]:
    """Mean and standard error of the mean of independent block values (n >= 2)."""
    values = np.asarray(values, dtype=np.float64)
    n = len(values)
    if n < 2:
        return float(values.mean()) if n else float("nan"), float("nan")
    return float(values.mean()), float(values.std(ddof=1) / np.sqrt(n))


def jackknife_ratio(num: np.ndarray, den: np.ndarray) -> tuple[float, float]:
    """Estimate of mean(num)/mean(den) with its jackknife standard error over blocks."""
    num, den = np.asarray(num, dtype=np.float64), np.asarray(den, dtype=np.float64)
    n = len(num)
    est = num.mean() / den.mean()
    if n < 2:
        return float(est), float("nan")
    loo = (num.sum() - num) / (den.sum() - den)
    err = np.sqrt((n - 1) / n * ((loo - loo.mean()) ** 2).sum())
    return float(est), float(err)


def blocked_jackknife_ratio(num: np.ndarray, den: np.ndarray,
                            min_blocks: int = 5) -> tuple[float, float]:
    """:func:`jackknife_ratio` with a blocking analysis against correlated blocks.

    Adjacent blocks are merged pairwise (Flyvbjerg & Petersen 1989) while at least
    ``min_blocks`` remain; the error is the largest of the levels' estimates, which guards
    against blocks shorter than the correlation time (conservative when they are not).
    """
    num, den = np.asarray(num, dtype=np.float64), np.asarray(den, dtype=np.float64)
    est, err = jackknife_ratio(num, den)
    while len(num) // 2 >= min_blocks:
        m = len(num) // 2 * 2
        num = num[:m].reshape(-1, 2).mean(axis=1)
        den = den[:m].reshape(-1, 2).mean(axis=1)
        err = max(err, jackknife_ratio(num, den)[1])
    return est, err
