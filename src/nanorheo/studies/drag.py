"""Drag on one colloid pulled at constant velocity through the SRD solvent.

The colloid sits in a periodic box, i.e. in a simple cubic array of spheres, so the measured
drag is compared with Stokes' law times the periodic-array factor K of x = R/L. In the
convention of Zick & Homsy (J. Fluid Mech. 115, 13 (1982)), F the whole force per sphere that
balances the mean pressure drop and U the superficial velocity: for no-slip, Hasimoto's series
K = 1 / (1 - 2.8373 x + 4.19 x^3 - 27.4 x^6) (Hasimoto, J. Fluid Mech. 5, 317 (1959)); for
slip, 1 / (1 - (2/3) 2.8373 x), the point-force mobility correction 1/xi = 1/(4 pi eta R) -
2.8373/(6 pi eta L), which has no x^3 term (a slip sphere has no Faxén Laplacian and no
degenerate quadrupole). :class:`~nanorheo.srd.pull.PulledColloid` measures something else: the
impulse the fluid gives the sphere (without the body force's share on the sphere volume,
c F) and the speed relative to the fluid particles' mean (the interstitial velocity, U / (1 - c)),
so its drag is (1 - c)^2 F, c = 4 pi x^3 / 3 (1.6 % at x = 1/8). The finite-element solution of
the same periodic problem (:mod:`nanorheo.fem.slip` for slip) checks both (tests/test_fem.py).
"""

from __future__ import annotations

import math
import time

import numpy as np

from nanorheo.analysis.blocks import block_mean
from nanorheo.srd.colloids import stokes_coefficient
from nanorheo.srd.coupled import VIRTUAL_DENSITY_RATIO
from nanorheo.srd.pull import PulledColloid
from nanorheo.studies.diffusion import reference_eta, single_colloid

HASIMOTO = (2.8373, 4.19, 27.4)


def periodic_array_factor(rule: str, x: float) -> float:
    """K(x = R/L) of a simple cubic array of no-slip or slip spheres in Stokes flow, in the
    Zick–Homsy convention (whole force per sphere, superficial velocity; module docstring)."""
    if stokes_coefficient(rule) == 6.0:
        a1, a3, a6 = HASIMOTO
        return 1.0 / (1.0 - a1 * x + a3 * x**3 - a6 * x**6)
    return 1.0 / (1.0 - 2.0 / 3.0 * HASIMOTO[0] * x)


def periodic_drag(rule: str, eta: float, radius: float, L: float, speed: float) -> float:
    """Hydrodynamic drag [force] the fluid exerts on a sphere of a simple cubic array of period
    L held against a uniform body force on the fluid, at ``speed`` relative to the fluid's
    mean (interstitial) velocity: Stokes' drag times K (1 - c)^2 (module docstring)."""
    x = radius / L
    c = 4.0 * math.pi / 3.0 * x**3
    return (stokes_coefficient(rule) * math.pi * eta * radius * speed
            * periodic_array_factor(rule, x) * (1.0 - c) ** 2)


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
    expected = periodic_drag(rule, eta, radius, L, u_rel)
    return {"rule": rule, "virtual": virtual, "virtual_density_ratio": virtual_density_ratio,
            "angular_momentum": angular_momentum, "L": L, "radius": radius, "lam": lam,
            "speed": speed, "relative_speed": u_rel, "steps": steps, "seed": seed, "drag": f,
            "drag_err": f_err, "drag_theory": expected, "ratio": f / expected,
            "ratio_err": f_err / expected, "eta_theory": eta, "eta_source": eta_source,
            "density": density, "reynolds": speed * 2 * radius * density / eta,
            "bounces": integ.bounces, "pushed": integ.pushed, "wall_s": wall}
