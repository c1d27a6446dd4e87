"""Time correlation functions on the fly: the multiple-tau correlator (Ramírez, Sukumaran,
Vorselaars & Likhtman, J. Chem. Phys. 133, 154103 (2010)), and the Green–Kubo integral of a
stress autocorrelation.

Level 0 keeps the last ``p`` samples and correlates lags 0 .. p-1; each further level receives
averages of ``m`` consecutive values of the level below and correlates lags p/m .. p-1 of its
own spacing m^k, so lags to m^levels samples cost O(p log) memory and time per sample.
"""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import require


class MultipleTau:
    """Autocorrelation <x_c(t0) x_c(t0 + t)> of ``components`` signals sampled every ``dt``
    [time], each component separately (average them afterwards)."""

    def __init__(self, dt: float, components: int = 1, p: int = 16, m: int = 2,
                 levels: int = 24):
        require(dt > 0, "correlator.dt", dt, "must be > 0")
        require(p >= 2 * m and p % m == 0, "correlator.p", p,
                f"must be a multiple of m = {m} and >= 2 m")
        self.dt, self.p, self.m, self.levels = float(dt), p, m, levels
        self._buffer = np.zeros((levels, p, components))  # newest first
        self._filled = np.zeros(levels, dtype=np.int64)
        self._sum = np.zeros((levels, p, components))
        self._count = np.zeros((levels, p), dtype=np.int64)
        self._acc = np.zeros((levels, components))
        self._acc_n = np.zeros(levels, dtype=np.int64)

    def add(self, x) -> None:
        """Append one sample (``components`` values)."""
        value = np.asarray(x, dtype=np.float64)
        for k in range(self.levels):
            buf = self._buffer[k]
            buf[1:] = buf[:-1]
            buf[0] = value
            self._filled[k] = min(self._filled[k] + 1, self.p)
            first = 0 if k == 0 else self.p // self.m
            last = self._filled[k]
            if last > first:
                self._sum[k, first:last] += value * buf[first:last]
                self._count[k, first:last] += 1
            self._acc[k] += value
            self._acc_n[k] += 1
            if self._acc_n[k] < self.m:
                return
            value = self._acc[k] / self.m
            self._acc[k] = 0.0
            self._acc_n[k] = 0

    _ARRAYS = ("_buffer", "_filled", "_sum", "_count", "_acc", "_acc_n")

    def state_dict(self) -> dict:
        """The correlator's arrays (a restarted run continues it bit-identically)."""
        return {k.lstrip("_"): getattr(self, k).copy() for k in self._ARRAYS}

    def load_state_dict(self, state: dict) -> None:
        for k in self._ARRAYS:
            getattr(self, k)[...] = state[k.lstrip("_")]

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """(lags [time] (L,), correlation (L, components)) at every lag with samples."""
        lags, corr = [], []
        for k in range(self.levels):
            first = 0 if k == 0 else self.p // self.m
            for j in range(first, self.p):
                if self._count[k, j] > 0:
                    lags.append(j * self.m**k * self.dt)
                    corr.append(self._sum[k, j] / self._count[k, j])
        return np.array(lags), np.array(corr).reshape(len(lags), -1)


def integral(lags: np.ndarray, corr: np.ndarray, t_max: float) -> np.ndarray:
    """Trapezoidal integral of ``corr`` (L, ...) over ``lags`` from 0 to ``t_max`` [time x
    corr]."""
    keep = lags <= t_max
    require(keep.sum() >= 2, "green_kubo.t_max", t_max, "must cover at least two lags")
    return np.trapezoid(corr[keep], lags[keep], axis=0)


def green_kubo_viscosity(lags: np.ndarray, corr: np.ndarray, volume: float, kT: float,
                         t_max: float) -> float:
    """eta = V / kT int_0^t_max <P_ab(0) P_ab(t)> dt, averaged over the off-diagonal components
    of ``corr`` (L, C) (Allen & Tildesley, section 8.5)."""
    return float(volume / kT * integral(lags, corr, t_max).mean())
