"""The particle engine: neighbour lists and pair forces vs naive twins, per-type-pair
parameters, md.Integrator (NVE on filters), packings."""

import math

import numpy as np
import pytest
from inputs import compute_one_type, one_type_pair

from nanorheo import Box, Simulation, Species, State, force, md
from nanorheo.core import filter
from nanorheo.core.errors import ConfigError, SimulationError
from nanorheo.force import _kernels, formulas
from nanorheo.md.build import check_no_overlap, random_packing, solvent_outside, volume_fraction
from nanorheo.nlist import Cell
from nanorheo.nlist import _kernels as nlist_kernels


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
    start, neigh = nlist_kernels.neighbor_list(x, L, 2.5, np.array(ncell), 0.0)
    _, r = _naive_distances(x, L)
    for i in range(len(x)):
        assert list(neigh[start[i]:start[i + 1]]) == list(np.flatnonzero(r[i] < 2.5))


FORMS = [(force.WCA, dict(epsilon=1.0, sigma_add=0.0), 1.2),
         (force.LJ, dict(epsilon=1.0, sigma=1.0), 2.5),
         (force.Colloid, dict(A=39.478, sigma=0.1), 2.0),
         (force.YukawaColloid, dict(A=50.0, kappa=10.0), 1.6),
         (force.DLVO, dict(A_yukawa=50.0, kappa=10.0, A_hamaker=2.0, sigma=0.1), 1.6)]
PAIR = ("colloid", "colloid")


@pytest.mark.parametrize("cls,params,rcut", FORMS, ids=[f[0].__name__ for f in FORMS])
def test_pair_forces_match_naive_sum(cls, params, rcut):
    box = Box(8.0, 8.0, 8.0)
    x = random_packing(box, 0.5, phi=0.25, seed=3)
    pot = one_type_pair(cls, rcut, 0.2, **params)
    f, e, _ = compute_one_type(pot, x, 0.5, box)
    d, r = _naive_distances(x, box.lengths)
    f_naive = np.zeros_like(x)
    e_naive = 0.0
    rc_eff = 2 ** (1 / 6) if cls is force.WCA else rcut
    shift = 0.0 if cls is force.WCA else pot.energy(rcut, 0.5, 0.5, PAIR)[0]
    for i in range(len(x)):
        for j in np.flatnonzero(r[i] < rc_eff):
            u, du = pot.energy(r[i, j], 0.5, 0.5, PAIR)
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
    pot = one_type_pair(force.LJ, 2.5, 0.2, epsilon=1.0, sigma=1.0)  # many cut segments
    windows = np.array([[0.8, 3.1, 1.0], [4.3, 6.6, -0.5]])
    plain = compute_one_type(pot, x, 0.5, box)[2]
    windowed = compute_one_type(pot, x, 0.5, box, windows)[2]
    whole = compute_one_type(pot, x, 0.5, box, np.array([[0.0, box.Lz, 1.0]]))[2]
    d, r = _naive_distances(x, box.lengths)
    t = (np.arange(4000) + 0.5) / 4000
    naive_plain = naive_windowed = 0.0
    for i, j in zip(*np.nonzero(np.triu(r < 2.5, 1)), strict=True):
        fx = -pot.energy(r[i, j], 0.5, 0.5, PAIR)[1] * d[i, j, 0] / r[i, j]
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
    wca = one_type_pair(force.WCA, 1.2, epsilon=1.0, sigma_add=0.0)
    vv = md.Integrator(0.002, methods=[md.methods.NVE()], forces=[wca])
    sim.operations.integrator = vv
    sim.run(1, progress=False)
    e0, p0 = st.kinetic_energy() + vv.potential_energy, st.momentum()
    sim.run(2000, progress=False)
    assert abs(st.kinetic_energy() + vv.potential_energy - e0) < 1e-4 * e0
    assert np.abs(st.momentum() - p0).max() < 1e-11
    assert vv.nlist.builds > 1  # the list was rebuilt as particles moved


def test_md_in_a_sheared_box_is_refused_until_sllod():
    st = State(Box(5, 5, 5, shear_rate=0.1), np.ones((1, 3)), np.zeros((1, 3)))
    sim = Simulation(st, seed=1)
    sim.operations.integrator = md.Integrator(0.001, methods=[md.methods.NVE()])
    with pytest.raises(ConfigError, match="md.Integrator = 'Lees–Edwards box': is not supported"):
        sim.run(1, progress=False)


def test_overlapping_colloids_are_reported():
    box = Box(5, 5, 5)
    x = np.array([[1.0, 1.0, 1.0], [1.3, 1.0, 1.0], [3.0, 3.0, 3.0]])
    with pytest.raises(ConfigError, match=r"colloids = '0 and 1': overlap: centre distance 0.3"):
        check_no_overlap(x, np.full(3, 0.5), box)
    st = State(box, x, np.zeros((3, 3)), species=[Species("c", radius=0.5)])
    sim = Simulation(st, seed=1)
    wca = one_type_pair(force.WCA, 1.2, type_name="c", epsilon=1.0, sigma_add=0.0)
    sim.operations.integrator = md.Integrator(0.001, methods=[md.methods.NVE()], forces=[wca])
    with pytest.raises(SimulationError, match="step 0: particles overlap"):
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
        formulas.colloid_colloid(11.0, 39.478, 1.0, 5.0, 5.0)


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
    assert math.isclose(nlist_kernels.max_displacement_sq(x, x0, L, 0.0), expected, rel_tol=1e-14)
    assert expected < 3.0  # the wrapped moves were taken as the short ones


def test_per_type_pair_parameters_and_cutoffs_match_a_naive_sum():
    """Two types of different radii, LJ with its own epsilon, sigma and r_cut per type pair
    (the B-B pair left out: it does not interact), shifted per pair, against a naive sum."""
    box = Box(9.0, 9.0, 9.0)
    rg = np.random.default_rng(7)
    x = random_packing(box, 0.5, n=120, seed=7)
    typeid = (rg.random(len(x)) < 0.4).astype(np.int32)
    species = [Species("A", radius=0.5), Species("B", radius=0.3)]
    radius = np.array([0.5, 0.3])[typeid]
    lj = force.LJ(Cell(buffer=0.25))
    table = {("A", "A"): (1.0, 1.0, 2.5), ("A", "B"): (0.7, 0.8, 2.0)}
    for pair, (eps, sig, rc) in table.items():
        lj.params[pair] = dict(epsilon=eps, sigma=sig)
        lj.r_cut[pair] = rc
    assert lj.params[("B", "A")] == lj.params[("A", "B")]  # unordered keys
    n = len(x)
    f, e, w = np.zeros((n, 3)), np.zeros(n), np.zeros(n)
    lj.compute(x, typeid, radius, species, box, f, e, w)
    d, r = _naive_distances(x, box.lengths)
    f_naive, e_naive = np.zeros_like(x), 0.0
    names = "AB"
    for i in range(n):
        for j in range(n):
            key = tuple(sorted((names[typeid[i]], names[typeid[j]])))
            if i == j or key not in table:
                continue
            eps, sig, rc = table[key]
            if r[i, j] >= rc:
                continue
            u, du = formulas.lj(r[i, j], eps, sig)
            f_naive[i] -= du * d[i, j] / r[i, j]
            e_naive += 0.5 * (u - formulas.lj(rc, eps, sig)[0])
    np.testing.assert_allclose(f, f_naive, rtol=1e-10, atol=1e-10)
    assert e.sum() == pytest.approx(e_naive, rel=1e-10)
    assert lj.nlist.r_cut == 2.5  # the list reaches the largest cutoff


def test_pair_force_input_errors_name_the_field():
    lj = force.LJ(Cell(), default_r_cut=2.5)
    lj.params[("A", "A")] = dict(epsilon=1.0)
    with pytest.raises(ConfigError, match=r"lj.params\[\('A', 'A'\)\].*needs exactly the "
                                          r"parameters \['epsilon', 'sigma'\]"):
        lj.tables([Species("A")])
    wca = force.WCA(Cell(), default_r_cut=1.0)
    wca.params[("A", "A")] = dict(epsilon=1.0, sigma_add=0.0)
    with pytest.raises(ConfigError, match=r"wca.r_cut.*must be >= the range 1.12246"):
        wca.tables([Species("A", radius=0.5)])
    with pytest.raises(ConfigError, match="mode = 'cut': must be one of"):
        force.LJ(Cell(), mode="cut")
    with pytest.raises(ConfigError, match="type pair"):
        lj.params["A"] = {}


def test_nve_on_a_type_filter_moves_only_that_type():
    """NVE on filter.Type('B'): the A particles keep their positions and velocities bit for
    bit while feeling the forces; the B particles move as a full NVE would move them."""
    box = Box(8.0, 8.0, 8.0)
    x = random_packing(box, 0.5, n=60, seed=2)
    rg = np.random.default_rng(2)
    v = rg.normal(0, 1, x.shape)
    typeid = (np.arange(60) % 2).astype(np.int32)
    species = [Species("A", mass=1.0, radius=0.5), Species("B", mass=3.0, radius=0.5)]

    def run(method_filter):
        st = State(box, x.copy(), v.copy(), species=species, typeid=typeid.copy())
        sim = Simulation(st, seed=1)
        wca = force.WCA(Cell(buffer=0.3), default_r_cut=1.2)
        for pair in (("A", "A"), ("A", "B"), ("B", "B")):
            wca.params[pair] = dict(epsilon=1.0, sigma_add=0.0)
        sim.operations.integrator = md.Integrator(0.002, methods=[md.methods.NVE(method_filter)],
                                                  forces=[wca])
        sim.run(50, progress=False)
        return st

    part = run(filter.Type("B"))
    a = typeid == 0
    assert np.array_equal(part.positions[a], x[a]) and np.array_equal(part.velocities[a], v[a])
    assert np.abs(part.positions[~a] - x[~a]).max() > 0.01
    whole = run(filter.All())
    assert not np.array_equal(whole.positions[a], x[a])
    with pytest.raises(ConfigError, match="filter.Type = 'C': must be one of the types"):
        filter.Type("C")(part)
