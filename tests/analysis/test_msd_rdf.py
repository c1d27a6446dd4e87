"""MSD / diffusion against exact Brownian motion; Yeh–Hummer; g(r) of an ideal gas."""

import math

import numpy as np
import pytest

from nanorheo import Box
from nanorheo.analysis.msd import diffusion, msd
from nanorheo.analysis.rdf import rdf
from nanorheo.core.errors import ConfigError
from nanorheo.theory.periodic import yeh_hummer


def _brownian(D, dt, frames, n, seed):
    rg = np.random.default_rng(seed)
    steps = rg.normal(0.0, math.sqrt(2 * D * dt), (frames, n, 3))
    steps[0] = 0.0
    return np.cumsum(steps, axis=0)


def test_msd_matches_naive_definition():
    x = _brownian(0.3, 0.1, 40, 7, 1)
    m = msd(x, 10)
    for lag in (1, 4, 10):
        naive = np.mean([np.sum((x[t + lag] - x[t]) ** 2, axis=1).mean()
                         for t in range(40 - lag)])
        assert m[lag] == pytest.approx(naive, rel=1e-12)
    assert m[0] == 0.0


def test_diffusion_of_brownian_walk_within_error():
    D, dt = 0.25, 0.05
    x = _brownian(D, dt, 2000, 200, 2)
    d, err = diffusion(x, dt, t_min=0.5, t_max=2.0, blocks=10)
    assert abs(d - D) < 4 * err
    assert err < 0.05 * D  # 200 walkers x 10 blocks: a few percent


def test_yeh_hummer():
    assert yeh_hummer(0.1, 1.0, 2.0, 10.0) == pytest.approx(0.1 + 2.837297 / (6 * math.pi * 20))
    with pytest.raises(ConfigError):
        yeh_hummer(0.1, 1.0, 0.0, 10.0)


def test_rdf_of_ideal_gas_is_one():
    box = Box(12.0, 12.0, 12.0)
    rg = np.random.default_rng(3)
    frames = [rg.random((3000, 3)) * box.lengths for _ in range(5)]
    r, g = rdf(frames, box, r_max=5.0, bins=25)
    assert r[0] == pytest.approx(0.1) and len(g) == 25
    # expected counts per bin ~ 5 frames x 3000 x 3000/V x shell volume; Poisson error
    shell = 4 * math.pi * r**2 * 0.2 * 5 * 3000**2 / box.volume / 2
    sel = r > 1.0
    assert np.all(np.abs(g[sel] - 1) < 5 / np.sqrt(shell[sel]))
    with pytest.raises(ConfigError, match="r_max"):
        rdf(frames, box, r_max=7.0)
