"""SRD and cell kernels against their slow numpy twins (tests/naive.py), conservation laws,
thread-count and restart determinism, and the statistics of the collision rules."""

from __future__ import annotations

import math

import naive
import numba
import numpy as np
import pytest
from scipy import stats

from nanorheo.core import _kernels as core_kernels
from nanorheo.core import rng
from nanorheo.core.box import Box
from nanorheo.core.cells import CellGrid
from nanorheo.core.state import State
from nanorheo.simulation import Simulation
from nanorheo.srd import SRDIntegrator
from nanorheo.srd import _kernels as K
from nanorheo.srd.build import random_fluid

RULES = {"random-axis": K.RULE_RANDOM_AXIS, "lammps": K.RULE_LAMMPS}
THERMOS = {"none": K.THERMO_NONE, "mbs": K.THERMO_MBS, "rescale": K.THERMO_RESCALE}
#: wall arguments of collide_cells for a periodic box (no walls)
NO_WALLS = (0, 1, -1, -1, 0.0, 0.0, np.uint64(0), np.zeros((2, 0, 3)), np.zeros(1))
#: Lees–Edwards arguments of the kernels for a plain periodic box (no image flags)
NO_LE = (None, 0.0)
two_threads = pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2,
                                 reason="needs NUMBA_NUM_THREADS >= 2")


def _fluid(n_cells=(6, 5, 4), a0=0.7, density=5.0, seed=3):
    box = Box(*(n * a0 for n in n_cells))
    return random_fluid(box, density, a0=a0, seed=seed), a0


class Work:
    """The work arrays of one collision, as the integrator allocates them."""

    def __init__(self, ncells, n):
        nblocks = (ncells + K._BLOCK - 1) // K._BLOCK
        self.partial = np.zeros((K.SUM_CHUNKS, ncells, 4))
        self.touched = np.zeros((K.SUM_CHUNKS, nblocks), dtype=np.uint8)
        self.counts = np.empty(ncells, dtype=np.int32)
        self.data = np.empty((ncells, K.CELL_DATA_COLS))
        self.block_max = np.zeros(nblocks, dtype=np.int32)
        self.cell = np.empty(n, dtype=np.int32)

    def collide(self, v, key, rule, alpha, thermostat=K.THERMO_NONE, kT=1.0, key_t=None):
        a = math.radians(alpha)
        ca, sa = (0.0, 1.0) if rule == K.RULE_LAMMPS else (math.cos(a), math.sin(a))
        return K.collide_cells(v, self.cell, self.partial, self.touched, self.counts,
                               self.data, self.block_max, key, key if key_t is None else key_t,
                               rule, ca, sa, thermostat, kT, *NO_WALLS, *NO_LE)


def _one_collision(st, a0, shift, rule, alpha=130.0, thermostat=K.THERMO_NONE, seed=11):
    """Bin, collide (dt = 0: no streaming); returns (cells, v_before, v_after, work)."""
    g = CellGrid(st.box, a0)
    w = Work(g.ncells, st.N)
    g.bin_into(st.positions, shift, w.cell)
    cell = w.cell.copy()
    v0 = st.velocities.copy()
    w.collide(st.velocities, rng.key(seed, 0, rng.STREAM_ROTATION), rule, alpha, thermostat,
              key_t=rng.key(seed, 0, rng.STREAM_THERMOSTAT))
    L = st.box.lengths
    K.rotate_stream_bin(st.positions, st.velocities, st.images, w.cell, w.data, 0.0,
                        L[0], L[1], L[2], 1.0 / a0, *g.offsets(shift), g.tables,
                        False, 0.0, 0.0, np.zeros(0), *NO_LE, 0.0)
    return cell, v0, st.velocities.copy(), w, g


# ------------------------------------------------------------------------------ binning, sort

def test_binning_matches_floor():
    st, a0 = _fluid()
    g = CellGrid(st.box, a0)
    cell = np.empty(st.N, dtype=np.int32)
    rg = np.random.default_rng(0)
    shifts = [np.zeros(3), *((rg.random((5, 3)) - 0.5) * a0), np.full(3, -0.5 * a0)]
    for shift in shifts:
        g.bin_into(st.positions, shift, cell)
        np.testing.assert_array_equal(cell, naive.bin_cells(st.positions, shift, a0, g.shape))


def test_counting_sort_matches_stable_argsort():
    rg = np.random.default_rng(1)
    ncells = 97
    cell = rg.integers(0, ncells, 5000).astype(np.int32)
    start = np.empty(ncells + 1, dtype=np.int32)
    order = np.empty(cell.shape[0], dtype=np.int32)
    for nchunks in (1, 3, 8):
        chunks = core_kernels.new_chunk_counts(nchunks, ncells)
        core_kernels.counting_sort(cell, ncells, chunks, start, order)
        o, s = naive.counting_sort(cell, ncells)
        np.testing.assert_array_equal(order, o)
        np.testing.assert_array_equal(start, s)


def test_gathers_and_sorted_cells():
    rg = np.random.default_rng(2)
    order = rg.permutation(300).astype(np.int32)
    src = rg.random((300, 3))
    dst = np.empty_like(src)
    core_kernels.gather_rows(src, order, dst)
    np.testing.assert_array_equal(dst, src[order])
    ids = rg.integers(0, 10**9, 300)
    out = np.empty_like(ids)
    core_kernels.gather(ids, order, out)
    np.testing.assert_array_equal(out, ids[order])
    start = np.array([0, 2, 2, 5, 9], dtype=np.int32)
    cell = np.empty(9, dtype=np.int32)
    core_kernels.fill_sorted_cells(start, cell)
    np.testing.assert_array_equal(cell, [0, 0, 2, 2, 2, 3, 3, 3, 3])


def test_stream_matches_naive_and_fused_binning_matches_bin():
    st, a0 = _fluid()
    st.velocities *= 30.0  # many boundary crossings, some by more than one box
    L = st.box.lengths
    x0, img0 = st.positions.copy(), st.images.copy()
    xe, ie = naive.stream(x0, st.velocities, img0, 0.1, L)
    K.stream(st.positions, st.velocities, st.images, 0.1, L)
    np.testing.assert_allclose(st.positions, xe, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(st.images, ie)
    assert np.all((st.positions >= 0) & (st.positions < L))
    # stream_and_bin's cells == bin_cells of its output positions
    g = CellGrid(st.box, a0)
    shift = np.array([0.3, -0.35, 0.1]) * a0
    cell, ref = np.empty(st.N, dtype=np.int32), np.empty(st.N, dtype=np.int32)
    K.stream_and_bin(st.positions, st.velocities, st.images, 0.1, L, 1.0 / a0,
                     *g.offsets(shift), g.tables, cell)
    g.bin_into(st.positions, shift, ref)
    np.testing.assert_array_equal(cell, ref)


# ------------------------------------------------------------------------------ collision

@pytest.mark.parametrize("rule", list(RULES))
def test_collision_matches_naive(rule):
    st, a0 = _fluid()
    shift = np.array([0.21, -0.4, 0.05]) * a0
    alpha = 90.0 if rule == "lammps" else 130.0
    x0 = st.positions.copy()
    cell, v0, v1, w, g = _one_collision(st, a0, shift, RULES[rule], alpha)
    np.testing.assert_array_equal(cell, naive.bin_cells(x0, shift, a0, g.shape))
    R = naive.rotations(rng.key(11, 0, rng.STREAM_ROTATION), g.ncells, RULES[rule], alpha)
    expect = naive.collide(v0, cell, g.ncells, R)
    np.testing.assert_allclose(v1, expect, rtol=0, atol=1e-13)
    counts, u = naive.cell_means(v0, cell, g.ncells)
    np.testing.assert_array_equal(w.counts, counts)
    # the record: t = u - R u, then R row-major
    t = u - np.einsum("cij,cj->ci", w.data[:, 3:].reshape(-1, 3, 3), u)
    np.testing.assert_allclose(w.data[:, :3][counts >= 2], t[counts >= 2], rtol=0, atol=1e-14)
    # lone particles exactly unchanged; dt = 0 leaves positions alone
    lone = counts[cell] < 2
    assert lone.any()
    np.testing.assert_array_equal(v1[lone], v0[lone])
    np.testing.assert_array_equal(st.positions, x0)


@pytest.mark.parametrize("rule", list(RULES))
@pytest.mark.parametrize("thermostat", list(THERMOS))
def test_cell_momentum_and_energy_conserved(rule, thermostat):
    st, a0 = _fluid(seed=5)
    st.velocities += np.array([3.0, -1.0, 0.5])  # a mean flow makes rounding errors visible
    shift = np.array([-0.3, 0.12, 0.44]) * a0
    alpha = 90.0 if rule == "lammps" else 130.0
    cell, v0, v1, w, g = _one_collision(st, a0, shift, RULES[rule], alpha, THERMOS[thermostat])
    p0, e0 = naive.cell_momentum_energy(v0, cell, g.ncells)
    p1, e1 = naive.cell_momentum_energy(v1, cell, g.ncells)
    scale_p = np.zeros((g.ncells, 3))
    np.add.at(scale_p, cell, np.abs(v0))
    occupied = w.counts > 0
    assert np.all(np.abs(p1 - p0)[occupied] <= 1e-12 * scale_p[occupied] + 1e-300)
    assert not np.array_equal(v0, v1)
    if thermostat == "none":
        np.testing.assert_allclose(e1[occupied], e0[occupied], rtol=1e-12, atol=0)
    elif thermostat == "rescale":
        er = naive.relative_energy(v1, cell, g.ncells)
        full = w.counts >= 2
        np.testing.assert_allclose(er[full], 1.5 * (w.counts[full] - 1) * 1.0, rtol=1e-12)
    else:  # mbs: relative energies follow Gamma(3(n-1)/2) kT, mean 3(n-1)/2 kT
        er = naive.relative_energy(v1, cell, g.ncells)
        full = w.counts >= 2
        ratio = er[full].sum() / (1.5 * (w.counts[full] - 1)).sum()
        assert 0.9 < ratio < 1.1


def test_lammps_rule_gives_the_six_cartesian_quarter_turns():
    allowed = []
    for axis in range(3):
        for s in (1.0, -1.0):
            R = np.eye(3)
            i, j = [k for k in range(3) if k != axis]
            R[i, i] = R[j, j] = 0.0
            R[i, j], R[j, i] = -s, s
            allowed.append(R)
    allowed = np.array(allowed)
    st, a0 = _fluid(n_cells=(10, 10, 10), a0=1.0, density=3.0)
    _, _, _, w, g = _one_collision(st, a0, np.zeros(3), K.RULE_LAMMPS, 90.0)
    R = w.data[:, 3:].reshape(-1, 3, 3)[w.counts >= 2]
    match = np.all(R[:, None] == allowed[None], axis=(2, 3))
    assert np.all(match.sum(axis=1) == 1)
    seen = match.sum(axis=0)
    assert np.all(seen > 0.1 * len(R) / 6)
    for M in allowed:  # each is a proper rotation by 90 degrees
        np.testing.assert_array_equal(M @ M.T, np.eye(3))
        assert np.linalg.det(M) == 1.0 and np.trace(M) == 1.0


def test_random_axis_rule_angle_and_axis():
    st, a0 = _fluid(n_cells=(12, 12, 12), a0=1.0, density=3.0)
    alpha = 130.0
    _, _, _, w, g = _one_collision(st, a0, np.zeros(3), K.RULE_RANDOM_AXIS, alpha)
    R = w.data[:, 3:].reshape(-1, 3, 3)[w.counts >= 2]
    np.testing.assert_allclose(np.einsum("nij,nkj->nik", R, R), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-14)
    tr = np.trace(R, axis1=1, axis2=2)
    np.testing.assert_allclose(tr, 1 + 2 * math.cos(math.radians(alpha)), atol=1e-13)
    # signed axis (R - R^T)/2 = sin(a) [n]x: z component uniform on [-1, 1]
    nz = (R[:, 1, 0] - R[:, 0, 1]) / (2 * math.sin(math.radians(alpha)))
    assert stats.kstest(nz, "uniform", args=(-1, 2)).pvalue > 1e-3


# ------------------------------------------------------------------------------ integrator

def _run(rule, thermostat, threads, steps=12, sort_every=5, period=1, seed=7, state=None):
    old = numba.get_num_threads()
    numba.set_num_threads(threads)
    try:
        st = state if state is not None else _fluid(seed=seed)[0]
        sim = Simulation(st, seed=seed)
        sim.operations.integrator = SRDIntegrator(
            dt=0.13, a0=0.7, rule=rule, alpha=90.0 if rule == "lammps" else 120.0,
            thermostat=thermostat, kT=1.3, collision_period=period, sort_every=sort_every)
        sim.run(steps, progress=False)
        return sim
    finally:
        numba.set_num_threads(old)


def _by_id(st):
    o = np.argsort(st.ids)
    return st.positions[o], st.velocities[o], st.images[o]


@two_threads
@pytest.mark.parametrize("rule", list(RULES))
@pytest.mark.parametrize("thermostat", list(THERMOS))
def test_bit_identical_for_one_and_two_threads(rule, thermostat):
    a = _run(rule, thermostat, 1).state
    b = _run(rule, thermostat, 2).state
    for name in ("positions", "velocities", "images", "ids", "typeid"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("period", [1, 3])
def test_restart_from_arrays_is_bit_identical(period):
    full = _run("random-axis", "mbs", 1, steps=20, sort_every=4, period=period)
    first = _run("random-axis", "mbs", 1, steps=11, sort_every=4, period=period)
    st = first.state
    saved = {k: getattr(st, k).copy() for k in ("positions", "velocities", "images", "ids",
                                                 "typeid")}
    sd = first.operations.integrator.state_dict()
    st2 = State(st.box, saved["positions"], saved["velocities"], images=saved["images"],
                ids=saved["ids"], typeid=saved["typeid"])
    sim = Simulation(st2, seed=7)
    sim.timestep = first.timestep
    integ = SRDIntegrator(dt=0.13, a0=0.7, rule="random-axis", alpha=120.0, thermostat="mbs",
                          kT=1.3, collision_period=period, sort_every=4)
    integ.load_state_dict(sd)
    sim.operations.integrator = integ
    sim.run(9, progress=False)
    for name in ("positions", "velocities", "images", "ids", "typeid"):
        np.testing.assert_array_equal(getattr(sim.state, name), getattr(full.state, name))


def test_momentum_energy_conserved_and_sorting_keeps_particles():
    st = _fluid(seed=9)[0]
    p0, e0 = st.velocities.sum(axis=0), 0.5 * (st.velocities ** 2).sum()
    ids0 = np.sort(st.ids)
    sim = _run("random-axis", "none", 1, steps=15, sort_every=2, state=st)
    v = sim.state.velocities
    np.testing.assert_allclose(v.sum(axis=0), p0, atol=1e-11)
    np.testing.assert_allclose(0.5 * (v ** 2).sum(), e0, rtol=1e-12)
    np.testing.assert_array_equal(np.sort(sim.state.ids), ids0)
    g = sim.operations.integrator.grid
    assert np.all(np.diff(g.start) >= 0)  # grid.order/start from the last sort


def test_velocity_changes_between_steps_are_seen():
    """An updater may change velocities between steps: the next collision must use them."""
    st = _fluid(seed=4)[0]
    sim = _run("random-axis", "none", 1, steps=3, state=st)
    st.velocities[:] = 0.0
    st.velocities[0] = (1.0, 2.0, 3.0)
    sim.run(1, progress=False)
    np.testing.assert_allclose(st.velocities.sum(axis=0), (1.0, 2.0, 3.0), atol=1e-13)


def test_relaxation_to_maxwell_boltzmann():
    kT = 1.0
    box = Box(10.0, 10.0, 10.0)
    rg = np.random.default_rng(12)
    n = 10_000
    v = (rg.random((n, 3)) - 0.5) * 2 * math.sqrt(3 * kT)  # uniform in a cube, variance kT
    v -= v.mean(axis=0)
    st = State(box, rg.random((n, 3)) * 10.0, v.copy())
    sim = Simulation(st, seed=12)
    sim.operations.integrator = SRDIntegrator(dt=0.5, rule="random-axis", alpha=130.0)
    sim.run(50, progress=False)
    vx = st.velocities[:, 0] / math.sqrt((st.velocities ** 2).mean())
    edges = np.concatenate([[-np.inf], np.linspace(-3, 3, 25), [np.inf]])
    observed = np.histogram(vx, edges)[0]
    expected = n * np.diff(stats.norm.cdf(edges))
    chi2 = ((observed - expected) ** 2 / expected).sum()
    p = stats.chi2.sf(chi2, len(observed) - 2)
    assert p > 1e-3, (chi2, p)
    # the initial uniform distribution is clearly rejected by the same test
    vx0 = v[:, 0] / math.sqrt((v ** 2).mean())
    obs0 = np.histogram(vx0, edges)[0]
    assert stats.chi2.sf(((obs0 - expected) ** 2 / expected).sum(), len(obs0) - 2) < 1e-10
