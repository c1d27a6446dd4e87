"""Drag on one colloid pulled at constant velocity through the SRD solvent.

The colloid sits in a periodic box, i.e. in a simple cubic array of spheres, so the measured
drag is compared with Stokes' law times the periodic-array factor K of x = R/L
(:mod:`nanorheo.theory.periodic`). :class:`~nanorheo.srd.pull.PulledColloid` measures: the
impulse the fluid gives the sphere (without the body force's share on the sphere volume,
c F) and the speed relative to the fluid particles' mean (the interstitial velocity, U / (1 - c)),
so its drag is (1 - c)^2 F, c = 4 pi x^3 / 3 (1.6 % at x = 1/8):
:func:`~nanorheo.theory.periodic.periodic_drag`. The finite-element solution of
the same periodic problem (:mod:`nanorheo.fem.slip` for slip) checks both (tests/fem/test_fem.py).
"""

from __future__ import annotations

import time

import numpy as np

from nanorheo.analysis.blocks import block_mean
from nanorheo.srd.coupled import VIRTUAL_DENSITY_RATIO
from nanorheo.srd.pull import PulledColloid
from nanorheo.studies.diffusion import reference_eta, single_colloid
from nanorheo.theory.periodic import periodic_drag


def pulled_colloid(rule: str = "no-slip", speed: float = 0.05, steps: int = 100_000,
                   L: int = 16, radius: float = 2.0, lam: float = 0.1, blocks: int = 10,
                   seed: int = 1, virtual: bool = True, equilibrate: int = 2000,
                   threads: int | None = None, density: float = 5.0,
                   angular_momentum: bool = False, eta: float | None = None,
                   virtual_density_ratio: float = VIRTUAL_DENSITY_RATIO) -> dict:
    """Mean drag on a density-matched colloid pulled along x at ``speed`` [a0/tau] in an
    L^3 box (a0 = 1, M = ``density``, mean free path ``lam``), with its block standard error,
    against :func:`periodic_drag` with eta from SRD kinetic theory, or ``eta`` if given (a
    measured solvent viscosity); SRD+a with ``angular_momentum``."""
    sim, integ = single_colloid(rule, L, radius, lam, seed, virtual, threads, density,
                                angular_momentum, virtual_density_ratio)
    pull = PulledColloid(0, (speed, 0.0, 0.0))
    sim.operations.updaters.append(pull)
    sim.run(equilibrate, progress=False)  # the flow around the colloid develops
    per_block = steps // blocks
    drag, rel = [], []
    t0 = time.perf_counter()
    for _ in range(blocks):
        pull.reset()
        sim.run(per_block, progress=False)
        drag.append(-pull.impulse[0] / (per_block * lam))
        rel.append(pull.relative[0] / per_block)
    wall = time.perf_counter() - t0
    f, f_err = block_mean(np.array(drag))
    u_rel = float(np.mean(rel))
    eta, eta_source = reference_eta(eta, density, lam, angular_momentum)
    expected = periodic_drag(eta, radius, L, u_rel, slip=rule == "slip")
    return {"rule": rule, "virtual": virtual, "virtual_density_ratio": virtual_density_ratio,
            "angular_momentum": angular_momentum, "L": L, "radius": radius, "lam": lam,
            "speed": speed, "relative_speed": u_rel, "steps": steps, "seed": seed, "drag": f,
            "drag_err": f_err, "drag_theory": expected, "ratio": f / expected,
            "ratio_err": f_err / expected, "eta_theory": eta, "eta_source": eta_source,
            "density": density, "reynolds": speed * 2 * radius * density / eta,
            "bounces": integ.bounces, "pushed": integ.pushed, "wall_s": wall}
