"""Diffusion of one colloid in the SRD solvent, compared with Stokes–Einstein kT/(6 pi eta R)
(no-slip) or kT/(4 pi eta R) (slip) after the Yeh–Hummer finite-box correction (Yeh & Hummer,
J. Phys. Chem. B 108, 15873 (2004))."""

from __future__ import annotations

import math
import time

import numpy as np

from nanorheo.analysis.msd import diffusion
from nanorheo.core.box import Box
from nanorheo.simulation import Simulation
from nanorheo.srd import SRDIntegrator, theory
from nanorheo.srd.build import fluid_around
from nanorheo.srd.colloids import colloid_state, stokes_coefficient
from nanorheo.srd.coupled import VIRTUAL_DENSITY_RATIO, ColloidSRDIntegrator
from nanorheo.theory.periodic import yeh_hummer

#: the cell thermostat of SRD+a runs (SRD+a does not keep energy): Maxwell–Boltzmann scaling,
#: which keeps the velocities Maxwellian; rescaling to the mean made a slip colloid run ~10 %
#: cold at lambda = 0.1 (docs/colloids.md)
SRDA_THERMOSTAT = "mbs"


def single_colloid(rule: str, L: int, radius: float, lam: float, seed: int, virtual: bool,
                   threads: int | None, density: float = 5.0, angular_momentum: bool = False,
                   virtual_density_ratio: float = VIRTUAL_DENSITY_RATIO
                   ) -> tuple[Simulation, ColloidSRDIntegrator]:
    """One density-matched colloid at rest in the centre of an L^3 SRD box: see
    :func:`colloids_in_fluid`."""
    return colloids_in_fluid(Box(L, L, L), np.array([[L / 2.0] * 3]), rule, radius, lam, seed,
                             virtual, threads, density, angular_momentum,
                             virtual_density_ratio)


def colloids_in_fluid(box: Box, centers: np.ndarray, rule: str, radius: float, lam: float,
                      seed: int, virtual: bool, threads: int | None, density: float = 5.0,
                      angular_momentum: bool = False,
                      virtual_density_ratio: float = VIRTUAL_DENSITY_RATIO
                      ) -> tuple[Simulation, ColloidSRDIntegrator]:
    """Density-matched colloids of ``radius`` at rest at ``centers`` (K, 3) in an SRD fluid
    filling ``box`` (a0 = 1, M = ``density``, mean free path ``lam``), no pair potential, one
    MD step per SRD step; the standard collision without thermostat, or SRD+a
    (``angular_momentum``) with the :data:`SRDA_THERMOSTAT`; virtual particles at
    ``virtual_density_ratio`` x M."""
    k = len(centers)
    state = fluid_around(box, centers, np.full(k, radius), density, seed=seed)
    mass = density * 4.0 / 3.0 * math.pi * radius**3
    col = colloid_state(centers, np.zeros((k, 3)), np.zeros((k, 3)), radius, mass)
    sim = Simulation(state, seed=seed, threads=threads)
    srd = SRDIntegrator(dt=lam, angular_momentum=angular_momentum,
                        thermostat=SRDA_THERMOSTAT if angular_momentum else "none")
    integ = ColloidSRDIntegrator(srd, col, None, md_steps=1, rule=rule, virtual=virtual,
                                 virtual_density_ratio=virtual_density_ratio)
    sim.operations.integrator = integ
    return sim, integ


def box_relaxation_time(eta: float, density: float, L: float) -> float:
    """L^2 / (4 pi^2 nu) [tau], nu = eta/density: the decay time of the slowest shear mode of
    a periodic box of edge L (a0 = m = kT = 1 units)."""
    return L * L * density / (4.0 * math.pi**2 * eta)


def reference_eta(eta: float | None, density: float, lam: float, angular_momentum: bool
                  ) -> tuple[float, str]:
    """The solvent viscosity a one-colloid result is compared with, and its source: ``eta``
    if given (a measured value), else SRD kinetic theory at M = ``density``, mean free path
    ``lam`` (SRD+a with ``angular_momentum``)."""
    if eta is not None:
        return eta, "given (measured)"
    return theory.transport(density, lam, angular_momentum=angular_momentum).eta, \
        "SRD kinetic theory"


def one_colloid(rule: str = "no-slip", steps: int = 200_000, L: int = 16, radius: float = 2.0,
                lam: float = 0.1, every: int = 10, seed: int = 1, virtual: bool = True,
                t_fit: tuple[float, float] | None = None, threads: int | None = None,
                angular_momentum: bool = False, eta: float | None = None,
                virtual_density_ratio: float = VIRTUAL_DENSITY_RATIO) -> dict:
    """D of one density-matched colloid from its MSD (10 blocks), the Yeh–Hummer
    infinite-box value, and kT/(6 pi eta R) (no-slip) or kT/(4 pi eta R) (slip) with eta from
    SRD kinetic theory, or ``eta`` if given (a measured solvent viscosity); box L^3 (a0 = 1),
    M = 5, mean free path ``lam``; SRD+a with ``angular_momentum``.

    The MSD is fitted over ``t_fit`` [tau], by default 2–6 x :func:`box_relaxation_time`: the
    Yeh–Hummer correction is that of the long-time D in the periodic box, which the MSD slope
    reaches only once the box's shear modes have relaxed (an earlier window reads low;
    docs/colloids.md, "Parameters and defaults")."""
    sim, integ = single_colloid(rule, L, radius, lam, seed, virtual, threads,
                               angular_momentum=angular_momentum,
                               virtual_density_ratio=virtual_density_ratio)
    col = integ.colloids
    sim.run(1000, progress=False)  # equilibrate the colloid's velocity
    frames = []
    t0 = time.perf_counter()
    for _ in range(steps // every):
        sim.run(every, progress=False)
        frames.append(col.positions.copy())
    wall = time.perf_counter() - t0
    eta, eta_source = reference_eta(eta, 5.0, lam, angular_momentum)
    if t_fit is None:
        t_box = box_relaxation_time(eta, 5.0, L)
        t_fit = (2.0 * t_box, 6.0 * t_box)
    d, err = diffusion(np.array(frames), every * lam, t_min=t_fit[0], t_max=t_fit[1], blocks=10)
    d_se = 1.0 / (stokes_coefficient(rule) * math.pi * eta * radius)
    d_inf = yeh_hummer(d, 1.0, eta, L)
    return {"rule": rule, "virtual": virtual, "virtual_density_ratio": virtual_density_ratio,
            "angular_momentum": angular_momentum, "L": L, "radius": radius, "lam": lam,
            "steps": steps, "seed": seed, "t_fit": list(t_fit), "D_pbc": d, "D_pbc_err": err,
            "D_inf": d_inf, "D_stokes_einstein": d_se, "ratio": d_inf / d_se,
            "ratio_err": err / d_se,
            "eta_theory": eta, "eta_source": eta_source, "bounces": integ.bounces,
            "pushed": integ.pushed, "wall_s": wall}
