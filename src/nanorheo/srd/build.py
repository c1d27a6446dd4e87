"""Builders of SRD fluids."""

from __future__ import annotations

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.core.state import Species, State


def random_fluid(box: Box, density: float, kT: float = 1.0, mass: float = 1.0,
                 a0: float = 1.0, seed: int = 0, flow=(0.0, 0.0, 0.0)) -> State:
    """Ideal SRD gas: N = round(density * V / a0^3) particles uniform in ``box``.

    Velocities are Maxwell–Boltzmann at ``kT`` [energy] with the total momentum set exactly to
    ``N mass flow`` (``flow`` (3,) [length/time], zero for a fluid at rest).
    """
    require(density > 0, "system.density", density, "must be > 0 particles per cell")
    require(kT > 0, "system.kT", kT, "must be > 0")
    n = int(round(density * box.volume / a0**3))
    require(n >= 2, "system.density", density, "gives fewer than 2 particles in the box")
    rg = np.random.default_rng(seed)
    x = rg.random((n, 3)) * box.lengths
    v = rg.normal(0.0, np.sqrt(kT / mass), (n, 3))
    v -= v.mean(axis=0)
    v += np.asarray(flow, dtype=np.float64)
    return State(box, x, v, species=[Species("srd", mass=mass)])
