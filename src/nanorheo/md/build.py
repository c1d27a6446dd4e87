"""Builders of particle systems: LJ lattices and thermal velocities, random non-overlapping
packings of colloids, solvent around them."""

from __future__ import annotations

import math
import warnings

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import SimulationError, require
from nanorheo.core.state import Species, State
from nanorheo.force import _kernels
from nanorheo.nlist import _kernels as nlist_kernels
from nanorheo.nlist.cell import Cell

RANDOM_CLOSE_PACKING = 0.64
#: the four sites of the face-centred cubic unit cell, in units of the lattice constant
FCC_BASIS = np.array([[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5], [0.0, 0.5, 0.5]])


def fcc(density: float, cells) -> tuple[Box, np.ndarray]:
    """(box, positions (4 nx ny nz, 3)) of an fcc lattice of number ``density`` [1/length^3]
    with ``cells`` = (nx, ny, nz) unit cells of edge (4 / density)^(1/3) (LAMMPS
    ``lattice fcc`` in reduced units, ``region box block 0 nx 0 ny 0 nz``)."""
    require(density > 0, "density", density, "must be > 0")
    n = np.asarray(cells, dtype=np.int64)
    require(n.shape == (3,) and bool((n >= 1).all()), "cells", list(n.ravel()),
            "must be three integers >= 1")
    a = (4.0 / density) ** (1.0 / 3.0)
    grid = np.stack(np.meshgrid(*(np.arange(k) for k in n), indexing="ij"), -1).reshape(-1, 3)
    x = ((grid[:, None, :] + FCC_BASIS[None]) * a).reshape(-1, 3)
    return Box(*(a * n.astype(float))), x


def thermal_velocities(masses: np.ndarray, kT: float, seed: int = 0) -> np.ndarray:
    """Gaussian velocities (N, 3) with zero total momentum, scaled so that
    sum m v^2 = (3 N - 3) kT exactly (LAMMPS ``velocity create ... mom yes``)."""
    require(kT >= 0, "kT", kT, "must be >= 0")
    m = np.asarray(masses, dtype=np.float64)
    v = np.random.default_rng(seed).standard_normal((len(m), 3)) / np.sqrt(m)[:, None]
    v -= (m[:, None] * v).sum(axis=0) / m.sum()
    twice_ke = float((m[:, None] * v * v).sum())
    return v * math.sqrt((3 * len(m) - 3) * kT / twice_ke) if twice_ke > 0 else v


def lj_liquid(density: float, cells, kT: float, seed: int = 0,
              species: Species | None = None) -> State:
    """An LJ system on an fcc lattice at ``density`` with thermal velocities at ``kT`` (melt
    it with a run; the standard LJ benchmark is density 0.8442, kT 3.0)."""
    box, x = fcc(density, cells)
    sp = Species("lj") if species is None else species
    return State(box, x, thermal_velocities(np.full(len(x), sp.mass), kT, seed), species=[sp])


def volume_fraction(box: Box, radii: np.ndarray) -> float:
    """phi = sum (4/3) pi a^3 / V."""
    return float(4.0 / 3.0 * math.pi * (np.asarray(radii) ** 3).sum() / box.volume)


def count_for_phi(box: Box, radius: float, phi: float) -> int:
    """Number of spheres of ``radius`` closest to volume fraction ``phi`` in ``box``."""
    return int(round(phi * box.volume / (4.0 / 3.0 * math.pi * radius**3)))


def check_no_overlap(positions: np.ndarray, radii: np.ndarray, box: Box) -> None:
    """Raise a one-line error naming the first overlapping pair (centre distance < a_i + a_j)."""
    nl = Cell(buffer=0.0, r_cut=2.0 * float(np.max(radii)))
    nl.update(positions, box, force=True)
    L = box.lengths
    for i in range(len(positions)):
        for j in nl.neigh[nl.start[i]:nl.start[i + 1]]:
            if j <= i:
                continue
            d = positions[i] - positions[j]
            d -= L * np.round(d / L)
            r = float(np.sqrt(d @ d))
            if r < radii[i] + radii[j]:
                require(False, "colloids", f"{i} and {j}",
                        f"overlap: centre distance {r:.6g} < a_i + a_j = {radii[i] + radii[j]:.6g}")


#: the largest volume fraction the random packing reliably reaches (random close packing: 0.64)
MAX_PACKING = 0.55


def random_packing(box: Box, radius: float, phi: float | None = None, n: int | None = None,
                   seed: int = 0, max_iterations: int = 20000) -> np.ndarray:
    """Positions (n, 3) of non-overlapping spheres of ``radius`` at random in ``box``.

    Random centres, then overlaps are removed by steepest descent on the harmonic overlap
    energy sum (2a - r)^2 / 2 (pair form ``KIND_OVERLAP``), the radii inflated by 1e-6 during
    the descent so the result has a margin. Works up to phi ~ ``MAX_PACKING``; random close
    packing (0.64) is the hard limit.
    """
    require((phi is None) != (n is None), "packing", (phi, n), "give exactly one of phi and n")
    require(radius > 0, "colloid radius", radius, "must be > 0")
    if n is None:
        require(0 < phi < RANDOM_CLOSE_PACKING, "phi", phi,
                f"must be in (0, {RANDOM_CLOSE_PACKING}) (random close packing)")
        n = count_for_phi(box, radius, phi)
    phi_actual = volume_fraction(box, np.full(n, radius))
    require(phi_actual < RANDOM_CLOSE_PACKING, "phi", round(phi_actual, 4),
            f"must be < {RANDOM_CLOSE_PACKING} (random close packing)")
    require(min(box.lengths) > 2 * radius, "box", box.lengths.tolist(),
            f"every edge must exceed the colloid diameter {2 * radius}")
    if phi_actual > MAX_PACKING:
        warnings.warn(f"phi = {phi_actual:.3f} > {MAX_PACKING}: random packing may not "
                      "converge", stacklevel=2)
    rg = np.random.default_rng(seed)
    x = rg.random((n, 3)) * box.lengths
    grow = np.full(n, radius * (1.0 + 1e-6))
    nl = Cell(buffer=0.5 * radius, r_cut=2.0 * grow[0])
    overlap = np.zeros((1, 1, 1))
    cut2 = np.full((1, 1), (2.0 * grow[0]) ** 2)
    typeid = np.zeros(n, dtype=np.int32)
    force = np.empty_like(x)
    energy = np.empty(n)
    no_shift = np.zeros((1, 1))
    worst = np.inf
    for _ in range(max_iterations):
        nl.update(x, box)
        closest, _ = _kernels.pair_forces(x, box.lengths, typeid, grow, nl.start, nl.neigh,
                                       _kernels.KIND_OVERLAP, overlap, cut2, no_shift, force,
                                       energy, 0.0, np.empty(n), _kernels.NO_WINDOWS, False,
                                       _kernels.NO_TENSOR)
        worst = 2.0 * grow[0] * (1.0 - min(closest, 1.0))  # largest overlap [length]
        if worst <= 1e-7 * radius:  # inside the 1e-6 margin: the true spheres do not touch
            break
        x += 0.5 * force  # steepest descent: half of each overlap per step
        box.wrap(x)
    else:
        raise SimulationError(f"random packing at phi = {phi_actual:.3f} did not converge in "
                              f"{max_iterations} iterations (largest overlap {worst:.3g})")
    check_no_overlap(x, np.full(n, radius), box)
    return x


def solvent_outside(box: Box, centers: np.ndarray, radii: np.ndarray, density: float,
                    a0: float = 1.0, seed: int = 0) -> np.ndarray:
    """SRD particle positions uniform in the box outside the spheres, ``density`` per a0^3 of
    free volume (so M per cell on average where a cell is not covered)."""
    require(density > 0, "density", density, "must be > 0")
    free = box.volume - 4.0 / 3.0 * math.pi * float((np.asarray(radii) ** 3).sum())
    n_target = int(round(density * free / a0**3))
    rg = np.random.default_rng(seed)
    ncell = np.maximum(1, np.floor(box.lengths / (2.0 * float(np.max(radii))))).astype(np.int64)
    kept = []
    have = 0
    while have < n_target:
        trial = rg.random((int(1.2 * (n_target - have)) + 16, 3)) * box.lengths
        outside = trial[~nlist_kernels.inside_spheres(trial, centers, np.asarray(radii, float),
                                                 box.lengths, ncell)]
        kept.append(outside[: n_target - have])
        have += len(kept[-1])
    return np.concatenate(kept)


#: the LJ material density rho_1 sigma^3 of the report's nanoparticles (mass (4/3) pi a^3 rho_1)
NANOPARTICLE_MATERIAL_DENSITY = 1.0
#: solvent atoms closer than radius + this [sigma] to a nanoparticle centre are removed when the
#: suspension is merged (U_ns there ~ +1 kT for A_ns = 72; LAMMPS' shared build input)
SOLVENT_DELETE_MARGIN = 0.7
#: the packing keeps nanoparticle surfaces at least 2 x this [sigma] apart at the start (less
#: where the inflated spheres would pass :data:`MARGIN_PACKING`)
PACKING_MARGIN = 0.5
#: the largest volume fraction of the margin-inflated spheres the packing is asked for
MARGIN_PACKING = 0.5


def nanoparticle_species(radius: float) -> Species:
    """Type "np": radius a [sigma], mass (4/3) pi a^3 rho_1 m with rho_1 sigma^3 = 1 (the
    report)."""
    return Species("np", mass=4.0 / 3.0 * math.pi * radius**3 * NANOPARTICLE_MATERIAL_DENSITY,
                   radius=radius)


def suspension_box(radius: float, count: int, phi: float) -> Box:
    """The cubic box in which ``count`` spheres of ``radius`` fill phi_v = 4 N pi a^3 / (3 V)."""
    require(count >= 1, "nanoparticles.count", count, "must be >= 1")
    require(0 < phi < RANDOM_CLOSE_PACKING, "nanoparticles.volume_fraction", phi,
            f"must be in (0, {RANDOM_CLOSE_PACKING})")
    edge = (count * 4.0 / 3.0 * math.pi * radius**3 / phi) ** (1.0 / 3.0)
    return Box(edge, edge, edge)


def suspension(radius: float, count: int, phi: float, solvent_density: float | None, kT: float,
               seed: int = 0, delete_within: float | None = None) -> State:
    """The report's suspension (section III): ``count`` nanoparticles of ``radius`` at random,
    their surfaces >= 2 x :data:`PACKING_MARGIN` apart (less at high phi_v), in the cubic box
    of phi_v, merged with
    a solvent fcc lattice of about ``solvent_density`` (its cells fitted to the box edge), the
    solvent atoms within ``delete_within`` (default radius + :data:`SOLVENT_DELETE_MARGIN`) of a
    nanoparticle centre removed; thermal velocities at ``kT``. ``solvent_density=None`` gives
    the implicit-solvent twin: the same nanoparticles in the same box, no solvent (for one
    ``seed`` both hold the same packing). Nanoparticles carry ids 0..count-1."""
    box = suspension_box(radius, count, phi)
    fits = radius * ((MARGIN_PACKING / phi) ** (1.0 / 3.0) - 1.0)
    margin = min(PACKING_MARGIN, max(fits, 0.0))
    centers = random_packing(box, radius + margin, n=count, seed=seed)
    species = [nanoparticle_species(radius)]
    x, typeid = centers, np.zeros(count, dtype=np.int32)
    if solvent_density is not None:
        require(solvent_density > 0, "solvent.density", solvent_density, "must be > 0")
        lattice = (4.0 / solvent_density) ** (1.0 / 3.0)
        cells = max(1, round(box.Lx / lattice))
        _, sites = fcc(4.0 * cells**3 / box.volume, (cells, cells, cells))
        reach = radius + SOLVENT_DELETE_MARGIN if delete_within is None else delete_within
        ncell = np.maximum(1, np.floor(box.lengths / (2.0 * reach))).astype(np.int64)
        inside = nlist_kernels.inside_spheres(sites, centers, np.full(count, reach),
                                              box.lengths, ncell)
        solvent = sites[~inside]
        species = [Species("solvent"), *species]
        x = np.concatenate([centers, solvent])
        typeid = np.concatenate([np.ones(count, np.int32), np.zeros(len(solvent), np.int32)])
    m = np.array([s.mass for s in species])[typeid]
    return State(box, x, thermal_velocities(m, kT, seed), species=species, typeid=typeid)
