"""eta(k) of an SRD fluid at rest (transverse current autocorrelation,
:mod:`nanorheo.analysis.current`), and what a k-dependent viscosity does to the mobility of a
sphere in a periodic box (docs/colloids.md, "Is the viscosity the colloid feels the measured
one?")."""

from __future__ import annotations

import math
import time

import numpy as np

from nanorheo.analysis.current import TransverseCurrents, wavevector_viscosity
from nanorheo.analysis.fits import weighted_lstsq
from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.simulation import Simulation
from nanorheo.srd import SRDIntegrator, theory
from nanorheo.srd.build import random_fluid


def srd_fluid(cells: int = 32, density: float = 5.0, lam: float = 0.1, steps: int = 40_000,
              angular_momentum: bool = False, thermostat: str | None = None, n_max: int = 8,
              seed: int = 1, threads: int | None = None, equilibration: int = 2000,
              blocks: int = 4) -> dict:
    """eta(k), k = 2 pi n / L (n = 1..``n_max``), of an SRD fluid in a ``cells``^3 box (a0 = m
    = kT = 1, M = ``density``, mean free path ``lam``, random-axis rule at 90 degrees, random
    grid shift), currents recorded every step over ``steps`` after ``equilibration``; SRD+a with
    ``angular_momentum``. ``thermostat`` defaults to ``"none"`` for the standard collision and
    ``"mbs"`` for SRD+a (which does not keep energy). Returns :func:`wavevector_viscosity`'s
    dict plus the kinetic theory's eta and the run's inputs and wall time."""
    require(int(cells) >= 4, "cells", cells, "must be an integer >= 4")
    require(int(steps) >= 100, "steps", steps, "must be an integer >= 100")
    thermostat = thermostat or ("mbs" if angular_momentum else "none")
    box = Box(cells, cells, cells)
    sim = Simulation(random_fluid(box, density, seed=seed), seed=seed, threads=threads)
    sim.operations.integrator = SRDIntegrator(dt=lam, angular_momentum=angular_momentum,
                                              thermostat=thermostat)
    sim.run(int(equilibration), progress=False)
    rec = TransverseCurrents(n_max)
    sim.operations.computes.append(rec)
    t0 = time.perf_counter()
    sim.run(int(steps), progress=False)
    wall = time.perf_counter() - t0
    out = wavevector_viscosity(np.array(rec.samples), lam, box.lengths, density,
                               blocks=blocks)
    th = theory.transport(density, lam, angular_momentum=angular_momentum)
    fit = small_k_fit(out["k"], out["eta"], out["eta_err"]) if n_max >= 3 else None
    return {**out, "small_k_fit": fit, "eta_theory": th.eta, "cells": int(cells),
            "density": density, "lam": lam,
            "steps": int(steps), "angular_momentum": bool(angular_momentum),
            "thermostat": thermostat, "seed": seed, "kT_final": sim.state.temperature(),
            "wall_s": wall}


def small_k_fit(k, eta, err) -> dict:
    """Weighted least-squares eta(k) = a + b k^2 over the measured points (nan ones dropped):
    a is the k -> 0 (hydrodynamic) viscosity. Returns a, b, their standard errors and
    chi^2/dof."""
    k, eta, err = (np.asarray(v, dtype=float) for v in (k, eta, err))
    ok = np.isfinite(eta) & np.isfinite(err) & (err > 0)
    require(int(ok.sum()) >= 3, "eta", eta.tolist(), "needs >= 3 finite points with errors")
    p, cov, chi2 = weighted_lstsq(np.column_stack([np.ones(ok.sum()), k[ok] ** 2]), eta[ok],
                                  err[ok])
    return {"a": float(p[0]), "a_err": float(math.sqrt(cov[0, 0])), "b": float(p[1]),
            "b_err": float(math.sqrt(cov[1, 1])), "chi2_per_dof": chi2 / (int(ok.sum()) - 2)}


def sphere_mobility(L: float, R: float, eta_of_k, k_max_R: float = 60.0) -> float:
    """Self-mobility [time/m] of a sphere of radius ``R`` in a periodic cube of edge ``L`` in a
    fluid of wavevector-dependent viscosity ``eta_of_k`` (callable on an array of |k|): the
    Oseen tensor averaged over the sphere's surface, summed over the reciprocal lattice,
    mu = (1/L^3) sum_{k != 0} (2/3) j0(kR)^2 / (eta(k) k^2), for |k| R <= ``k_max_R`` (one
    lattice plane at a time). For a constant eta it is 1/(6 pi eta R) x (1 - 2.837 R/L + ...)
    (Hasimoto 1959); the ratio of two such sums tells how much a k-dependence of eta changes a
    colloid's D (or its friction)."""
    require(L > 2 * R > 0, "R", R, f"must be in (0, L/2 = {L / 2:g})")
    dk = 2.0 * math.pi / L
    n = int(k_max_R / (dk * R)) + 1
    g = np.arange(-n, n + 1)
    kx, ky = np.meshgrid(g * dk, g * dk, indexing="ij")
    kxy2 = (kx**2 + ky**2).ravel()
    total = 0.0
    for kz in g * dk:
        k = np.sqrt(kxy2 + kz * kz)
        k = k[(k > 0) & (k * R <= k_max_R)]
        j0 = np.sin(k * R) / (k * R)
        total += float(np.sum(j0**2 / (np.asarray(eta_of_k(k)) * k**2)))
    return (2.0 / 3.0) * total / L**3


def measured_eta_of_k(k: list[float], eta: list[float]):
    """eta(|k|) interpolated linearly between measured points and held constant beyond them
    (a callable for :func:`sphere_mobility`)."""
    ks, es = np.asarray(k, dtype=float), np.asarray(eta, dtype=float)
    return lambda q: np.interp(q, ks, es)
