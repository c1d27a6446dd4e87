"""Colloid dynamics: neighbour lists and pair forces vs naive twins, Verlet NVE, packings."""

import math

import numpy as np
import pytest

from nanorheo import Box, Simulation, Species, State
from nanorheo.core.errors import ConfigError, SimulationError
from nanorheo.md import _kernels, pair
from nanorheo.md.build import check_no_overlap, random_packing, solvent_outside, volume_fraction
from nanorheo.md.integrate import VelocityVerlet
from nanorheo.md.nlist import NeighborList
from nanorheo.md.potential import PairPotential


def _naive_distances(x, L):
    d = x[:, None] - x[None]
    d -= L * np.round(d / L)
    r = np.sqrt((d**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    return d, r


@pytest.mark.parametrize("ncell", [(1, 1, 1), (2, 2, 2), (4, 4, 3)])
def test_neighbor_list_matches_all_pairs(ncell):
    rg = np.random.default_rng(0)
    L = np.array([10.0, 12.0, 9.0])
    x = rg.random((250, 3)) * L
    start, neigh = _kernels.neighbor_list(x, L, 2.5, np.array(ncell), 0.0)
    _, r = _naive_distances(x, L)
    for i in range(len(x)):
        assert list(neigh[start[i]:start[i + 1]]) == list(np.flatnonzero(r[i] < 2.5))


FORMS = [("wca", dict(eps=1.0, sigma_add=0.0), 1.2), ("lj", dict(eps=1.0, sigma=1.0), 2.5),
         ("colloid", dict(A=39.478, sigma=0.1), 2.0), ("yukawa", dict(A=50.0, kappa=10.0), 1.6),
         ("dlvo", dict(A_yukawa=50.0, kappa=10.0, A_hamaker=2.0, sigma=0.1), 1.6)]


@pytest.mark.parametrize("form,params,rcut", FORMS, ids=[f[0] for f in FORMS])
def test_pair_forces_match_naive_sum(form, params, rcut):
    box = Box(8.0, 8.0, 8.0)
    x = random_packing(box, 0.5, phi=0.25, seed=3)
    radius = np.full(len(x), 0.5)
    pot = PairPotential(form, rcut=rcut, shift=True, **params)
    f = np.zeros_like(x)
    e = np.zeros(len(x))
    pot.compute(x, radius, box, NeighborList(rcut, 0.2), f, e)
    d, r = _naive_distances(x, box.lengths)
    f_naive = np.zeros_like(x)
    e_naive = 0.0
    rc_eff = 2 ** (1 / 6) if form == "wca" else rcut
    shift = 0.0 if form == "wca" else pot.energy(rcut, 0.5, 0.5)[0]
    for i in range(len(x)):
        for j in np.flatnonzero(r[i] < rc_eff):
            u, du = pot.energy(r[i, j], 0.5, 0.5)
            f_naive[i] -= du * d[i, j] / r[i, j]
            if j > i:
                e_naive += u - shift
    np.testing.assert_allclose(f, f_naive, rtol=1e-10, atol=1e-10)
    assert e.sum() == pytest.approx(e_naive, rel=1e-10, abs=1e-10)
    assert np.abs(f.sum(axis=0)).max() < 1e-10 * max(1.0, np.abs(f).max())  # Newton 3


def test_windowed_pair_virial_is_the_sampled_irving_kirkwood_flux():
    """The pair virial through z windows (the Müller-Plathe branches) against the same flux
    from the pair segments sampled at 4000 points each; the whole-box window gives the plain
    sum over pairs of z_ij F_x,ij."""
    box = Box(6.0, 6.0, 7.0)
    x = random_packing(box, 0.5, phi=0.35, seed=5)
    x[:, 2] %= box.Lz
    radius = np.full(len(x), 0.5)
    pot = PairPotential("lj", rcut=2.5, eps=1.0, sigma=1.0)  # long range: many cut segments
    f, e, plain, windowed = (np.zeros_like(x), np.zeros(len(x)), np.zeros(len(x)),
                             np.zeros(len(x)))
    windows = np.array([[0.8, 3.1, 1.0], [4.3, 6.6, -0.5]])
    pot.compute(x, radius, box, NeighborList(2.5, 0.2), f, e, virial=plain)
    pot.compute(x, radius, box, NeighborList(2.5, 0.2), f, e, virial=windowed, windows=windows)
    whole = np.zeros(len(x))
    pot.compute(x, radius, box, NeighborList(2.5, 0.2), f, e, virial=whole,
                windows=np.array([[0.0, box.Lz, 1.0]]))
    d, r = _naive_distances(x, box.lengths)
    t = (np.arange(4000) + 0.5) / 4000
    naive_plain = naive_windowed = 0.0
    for i, j in zip(*np.nonzero(np.triu(r < 2.5, 1)), strict=True):
        fx = -pot.energy(r[i, j], 0.5, 0.5)[1] * d[i, j, 0] / r[i, j]
        z = (x[i, 2] - t * d[i, j, 2]) % box.Lz  # points of the segment from i to its partner
        weight = sum(w * ((z >= lo) & (z < hi)).mean() for lo, hi, w in windows)
        naive_plain += d[i, j, 2] * fx
        naive_windowed += d[i, j, 2] * fx * weight
    assert plain.sum() == pytest.approx(naive_plain, rel=1e-10)
    assert whole.sum() == pytest.approx(naive_plain, rel=1e-10)
    assert abs(naive_windowed) > 0.05 * abs(naive_plain)
    assert windowed.sum() == pytest.approx(naive_windowed, rel=2e-3)


def test_velocity_verlet_conserves_energy_and_momentum():
    box = Box(10, 10, 10)
    x = random_packing(box, 0.5, phi=0.3, seed=1)
    rg = np.random.default_rng(1)
    v = rg.normal(0, 1, (len(x), 3))
    v -= v.mean(0)
    st = State(box, x, v, species=[Species("colloid", mass=2.0, radius=0.5)])
    sim = Simulation(st, seed=1)
    vv = VelocityVerlet(0.002, PairPotential("wca", rcut=1.2, eps=1.0, sigma_add=0.0))
    sim.operations.integrator = vv
    sim.run(1, progress=False)
    e0, p0 = st.kinetic_energy() + vv.potential_energy, st.momentum()
    sim.run(2000, progress=False)
    assert abs(st.kinetic_energy() + vv.potential_energy - e0) < 1e-4 * e0
    assert np.abs(st.momentum() - p0).max() < 1e-11
    assert vv.nlist.builds > 1  # the list was rebuilt as particles moved


def test_overlapping_colloids_are_reported():
    box = Box(5, 5, 5)
    x = np.array([[1.0, 1.0, 1.0], [1.3, 1.0, 1.0], [3.0, 3.0, 3.0]])
    with pytest.raises(ConfigError, match=r"colloids = '0 and 1': overlap: centre distance 0.3"):
        check_no_overlap(x, np.full(3, 0.5), box)
    st = State(box, x, np.zeros((3, 3)), species=[Species("c", radius=0.5)])
    sim = Simulation(st, seed=1)
    sim.operations.integrator = VelocityVerlet(0.001, PairPotential("wca", rcut=1.2, eps=1.0,
                                                                    sigma_add=0.0))
    with pytest.raises(SimulationError, match="step 0: colloids overlap"):
        sim.run(1, progress=False)


@pytest.mark.parametrize("phi", [0.1, 0.3, 0.5])
def test_random_packing(phi):
    box = Box(9.0, 9.0, 9.0)
    x = random_packing(box, 0.5, phi=phi, seed=2)
    n = len(x)
    assert abs(volume_fraction(box, np.full(n, 0.5)) - phi) < 0.6 / (box.volume / (math.pi / 6))
    _, r = _naive_distances(x, box.lengths)
    assert r.min() >= 1.0
    assert ((x >= 0) & (x < box.lengths)).all()


def test_packing_bad_input():
    with pytest.raises(ConfigError, match=r"phi = 0.7: must be in \(0, 0.64\)"):
        random_packing(Box(9, 9, 9), 0.5, phi=0.7)
    with pytest.raises(ConfigError, match="every edge must exceed the colloid diameter"):
        random_packing(Box(0.8, 9, 9), 0.5, n=1)
    with pytest.raises(ConfigError, match="give exactly one of phi and n"):
        random_packing(Box(9, 9, 9), 0.5)


def test_solvent_outside_colloids():
    box = Box(8.0, 8.0, 8.0)
    x = random_packing(box, 1.0, phi=0.3, seed=4)
    radii = np.full(len(x), 1.0)
    s = solvent_outside(box, x, radii, 5.0, seed=5)
    free = box.volume * (1 - volume_fraction(box, radii))
    assert len(s) == round(5.0 * free)
    d = s[:, None] - x[None]
    d -= box.lengths * np.round(d / box.lengths)
    assert np.sqrt((d**2).sum(-1)).min() >= 1.0


def test_pair_kinds_reuse_the_scalar_forms():
    p = np.array([39.478, 1.0])
    assert _kernels.pair_energy(_kernels.KIND_COLLOID, 11.0, 5.0, 5.0, p) == \
        pair.colloid_colloid(11.0, 39.478, 1.0, 5.0, 5.0)


def test_skin_displacement_kernel_matches_numpy():
    """The neighbour list's skin test: largest squared minimum-image displacement, as numpy
    computes it, across the periodic boundary too."""
    rg = np.random.default_rng(3)
    L = np.array([7.0, 9.0, 11.0])
    x0 = rg.random((500, 3)) * L
    x = (x0 + rg.normal(0, 0.3, x0.shape)) % L  # some cross a face and wrap
    d = x - x0
    d -= L * np.round(d / L)
    expected = (d * d).sum(axis=1).max()
    assert math.isclose(_kernels.max_displacement_sq(x, x0, L, 0.0), expected, rel_tol=1e-14)
    assert expected < 3.0  # the wrapped moves were taken as the short ones
