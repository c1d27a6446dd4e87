"""Mean-square displacement and diffusion coefficients, with block errors and the periodic-box
(Yeh–Hummer) correction.

MSD(t) = < |r_i(t0 + t) - r_i(t0)|^2 > over particles i and time origins t0, from unwrapped
positions. D from the slope of MSD(t) = 6 D t over a fitting window; the error comes from
splitting the trajectory into blocks, each giving its own D. In a periodic cubic box of edge L
the hydrodynamic self-interaction lowers D (:func:`nanorheo.theory.periodic.yeh_hummer`).
"""

from __future__ import annotations

import math

import numpy as np

from nanorheo.analysis.blocks import block_mean
from nanorheo.core.errors import require


def msd(unwrapped: np.ndarray, max_lag: int | None = None) -> np.ndarray:
    """MSD for lags 0..max_lag frames [length^2], averaged over particles and all origins.

    ``unwrapped``: (frames, N, 3) positions. Direct O(frames x max_lag) average, exact for
    any lag (no FFT windowing).
    """
    x = np.asarray(unwrapped, dtype=np.float64)
    require(x.ndim == 3 and x.shape[2] == 3, "unwrapped.shape", x.shape,
            "must be (frames, N, 3)")
    nf = x.shape[0]
    max_lag = nf - 1 if max_lag is None else min(int(max_lag), nf - 1)
    out = np.zeros(max_lag + 1)
    for lag in range(1, max_lag + 1):
        d = x[lag:] - x[:-lag]
        out[lag] = float((d * d).sum(axis=2).mean())
    return out


def diffusion_from_msd(lags_time: np.ndarray, values: np.ndarray, t_min: float,
                       t_max: float) -> float:
    """D [length^2/time] from a least-squares line MSD = 6 D t + c over t_min <= t <= t_max."""
    sel = (lags_time >= t_min) & (lags_time <= t_max)
    require(sel.sum() >= 2, "fit window", (t_min, t_max), "must contain >= 2 lags")
    slope = np.polyfit(lags_time[sel], values[sel], 1)[0]
    return float(slope / 6.0)


def diffusion(unwrapped: np.ndarray, frame_dt: float, t_min: float, t_max: float,
              blocks: int = 5) -> tuple[float, float]:
    """Diffusion coefficient and its standard error from ``blocks`` trajectory blocks.

    Each block (frames, N, 3) gives an MSD and a D fitted over [t_min, t_max]; returns the mean
    and the standard error of the block values [length^2/time].
    """
    x = np.asarray(unwrapped, dtype=np.float64)
    nf = x.shape[0]
    per = nf // blocks
    max_lag = int(math.ceil(t_max / frame_dt))
    require(per > max_lag, "blocks", blocks,
            f"too many: each block needs > {max_lag} frames to reach t_max = {t_max}")
    values = []
    for b in range(blocks):
        m = msd(x[b * per:(b + 1) * per], max_lag)
        values.append(diffusion_from_msd(np.arange(max_lag + 1) * frame_dt, m, t_min, t_max))
    return block_mean(np.array(values))

