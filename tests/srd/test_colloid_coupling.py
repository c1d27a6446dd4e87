"""SRD–colloid bounce-back: hand-computed collisions, the no-slip distribution, and exact
conservation of linear and angular momentum by the exchange."""

import math

import numba
import numpy as np
import pytest
from numba import njit

from nanorheo import Box, Species, State
from nanorheo.core import rng
from nanorheo.srd import _colloid_kernels as K
from nanorheo.srd.colloids import BounceWork, bounce_back, colloid_state


def _one(x0, v, c, vc=(0, 0, 0), omega=(0, 0, 0), a=1.0, dt=1.5, rule="slip", M=10.0):
    """One SRD particle streamed from x0 for dt, one colloid moving from c with vc."""
    box = Box(20, 20, 20)
    x0, v = np.array([x0], float), np.array([v], float)
    st = State(box, x0 + v * dt, v, species=[Species("srd", mass=1.0)])
    col = colloid_state(np.array([c], float) + np.array([vc], float) * dt, np.array([vc], float),
                   np.array([omega], float), a, M)
    stats = bounce_back(st, col, np.array([c], float), dt, rule, kT=1.0, seed=1, timestep=0)
    assert stats.pushed == 0
    return st, col, stats.bounces


def test_slip_head_on_by_hand():
    # hits the sphere of radius 1 at (4,5,5) after 1.0 of 1.5: an elastic head-on collision
    # of masses 1 and 10, v' = (1 - 10) / 11 = -9/11, V' = 2 / 11
    st, col, n = _one((3, 5, 5), (1, 0, 0), (5, 5, 5))
    assert n == 1
    np.testing.assert_allclose(st.velocities[0], (-9 / 11, 0, 0), atol=1e-15)
    np.testing.assert_allclose(st.positions[0], (4 - 0.5 * 9 / 11, 5, 5), atol=1e-14)
    np.testing.assert_allclose(col.velocities[0], (2 / 11, 0, 0), atol=1e-15)
    np.testing.assert_allclose(col.positions[0], (5 + 0.5 * 2 / 11, 5, 5), atol=1e-14)
    np.testing.assert_allclose(col.angular_velocities[0], 0, atol=1e-15)
    kinetic = 0.5 * st.velocities[0] @ st.velocities[0] + 5.0 * col.velocities[0] @ \
        col.velocities[0]
    assert kinetic == pytest.approx(0.5, rel=1e-15)


def test_slip_oblique_on_moving_spinning_colloid_by_hand():
    # impact at 45 degrees in the x-y plane; the colloid moves with (0.5, 0, 0) and spins
    # about z: the normal component relative to the surface velocity is reversed
    a = 1.0
    nrm = np.array([-1, -1, 0]) / math.sqrt(2)
    c = np.array([5.0, 5.0, 5.0])
    vc = np.array([0.5, 0.0, 0.0])
    omega = np.array([0.0, 0.0, 0.3])
    v = np.array([1.0, 1.0, 0.2])
    t_hit = 1.0
    contact = c + vc * t_hit + a * nrm
    x0 = contact - v * t_hit
    st, col, n = _one(x0, v, c, vc, omega, dt=1.5)
    s = vc + np.cross(omega, a * nrm)
    expect = v - 2 * (10 / 11) * np.dot(v - s, nrm) * nrm  # reduced mass 10/11
    np.testing.assert_allclose(st.velocities[0], expect, atol=1e-13)
    np.testing.assert_allclose(st.positions[0], contact + expect * 0.5, atol=1e-12)
    dp = v - expect  # particle mass 1
    np.testing.assert_allclose(col.velocities[0], vc + dp / 10.0, atol=1e-13)
    np.testing.assert_allclose(col.angular_velocities[0],
                               omega + np.cross(a * nrm, dp) / (0.4 * 10.0 * a * a), atol=1e-13)


def test_bounce_back_reverses_the_relative_velocity_by_hand():
    # oblique hit on a moving, spinning colloid: v' = 2 v_s - v with v_s the surface velocity
    a, nrm = 1.0, np.array([-1.0, 0.0, 0.0])
    c, vc, omega = np.array([5.0, 5.0, 5.0]), np.array([0.2, 0.0, 0.0]), np.array([0, 0, 0.5])
    v = np.array([1.0, 0.3, -0.1])
    contact = c + vc * 1.0 + a * nrm
    st, col, n = _one(contact - v * 1.0, v, c, vc, omega, rule="bounce-back")
    expect = 2 * (vc + np.cross(omega, a * nrm)) - v
    assert n == 1
    np.testing.assert_allclose(st.velocities[0], expect, atol=1e-14)
    dp = v - expect
    np.testing.assert_allclose(col.velocities[0], vc + dp / 10.0, atol=1e-14)
    np.testing.assert_allclose(col.angular_velocities[0],
                               omega + np.cross(a * nrm, dp) / (0.4 * 10.0), atol=1e-14)


def test_no_slip_reproduces_its_random_numbers():
    st, col, n = _one((3, 5, 5), (1, 0, 0), (5, 5, 5), rule="no-slip")
    key = rng.key(1, 0, rng.STREAM_COLLOID)

    @njit
    def draws():
        a1, a2 = rng.normal_pair(key, 0, 1)
        return math.sqrt(-2.0 * math.log(1.0 - rng.uniform(key, 0, 0))), a1, a2

    vn, a1, a2 = draws()
    n_hat = np.array([-1.0, 0, 0])
    t1x, t1y, t1z, t2x, t2y, t2z = K.tangent_basis(*n_hat)
    expect = vn * n_hat + a1 * np.array([t1x, t1y, t1z]) + a2 * np.array([t2x, t2y, t2z])
    np.testing.assert_allclose(st.velocities[0], expect, atol=1e-15)
    np.testing.assert_allclose(st.positions[0], np.array([4.0, 5, 5]) + 0.5 * expect, atol=1e-14)


def test_no_slip_distribution():
    """Outgoing velocities relative to a resting wall: normal component Rayleigh
    (mean sigma sqrt(pi/2)), tangential Gaussian (mean 0, variance sigma^2), kT = 1, m = 1."""

    @njit
    def sample(n):
        key = rng.make_key(5, 0, rng.STREAM_COLLOID)
        out = np.empty((n, 3))
        for i in range(n):
            out[i] = K.bounce_velocity(0.3, 0.1, -2.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0,
                                       K.RULE_NO_SLIP, 1.0, key, i, 0, 1.0)
        return out

    w = sample(200_000)
    err = 5 / math.sqrt(len(w))
    assert (w[:, 2] > 0).all()
    assert w[:, 2].mean() == pytest.approx(math.sqrt(math.pi / 2), abs=2 * err)
    assert (w[:, 2] ** 2).mean() == pytest.approx(2.0, abs=6 * err)
    for k in (0, 1):
        assert w[:, k].mean() == pytest.approx(0.0, abs=err)
        assert (w[:, k] ** 2).mean() == pytest.approx(1.0, abs=3 * err)


@pytest.mark.parametrize("rule,colloid_mass", [("slip", 1000.0), ("no-slip", 1000.0),
                                               ("slip", 70.0), ("no-slip", 70.0)])
def test_exchange_conserves_momentum_and_angular_momentum(rule, colloid_mass):
    # colloids kept >= a + 3 from the box faces: in a periodic box angular momentum is only
    # conserved for exchanges that do not reach across a boundary
    box = Box(20, 20, 20)
    rg = np.random.default_rng(7)
    c0 = np.array([[6.0, 6.0, 6.0], [12.0, 7.0, 10.0], [8.0, 13.0, 13.0], [14.0, 14.0, 6.0]])
    vc = rg.normal(0, 0.1, (4, 3))
    omega = rg.normal(0, 0.2, (4, 3))
    n = 100000
    x0 = rg.random((n, 3)) * box.lengths
    d = x0[:, None] - c0[None]
    d -= box.lengths * np.round(d / box.lengths)
    x0 = x0[(np.sqrt((d**2).sum(-1)) > 1.6).all(axis=1)]  # start outside every colloid
    v = rg.normal(0, 1, (len(x0), 3))
    dt = 0.5
    st = State(box, x0.copy(), v, species=[Species("srd", mass=1.0)])
    col = colloid_state(c0.copy(), vc.copy(), omega.copy(), 1.5, colloid_mass)
    xu0 = st.unwrapped_positions()
    p0 = st.momentum() + col.momentum()
    l0 = np.cross(xu0, v).sum(axis=0) + col.angular_momentum()
    # stream everything freely, then exchange
    st.positions += st.velocities * dt
    box.wrap(st.positions, st.images)
    col.positions += col.velocities * dt
    stats = bounce_back(st, col, c0, dt, rule, kT=1.0, seed=3, timestep=0)
    assert stats.bounces > 100
    # a heavy colloid barely changes course within a step: nearly every exchange is a clean
    # bounce (a no-slip particle re-emitted with a normal speed ~0 may stay inside by rounding);
    # at a realistic mass (density of the solvent) a few grazing particles end up inside and
    # are pushed out (a radial move: momentum kept, angular momentum slightly off)
    if colloid_mass >= 1000:
        assert stats.pushed <= (0 if rule == "slip" else 0.01 * stats.bounces)
    else:
        assert stats.pushed < 0.03 * stats.bounces
    p1 = st.momentum() + col.momentum()
    l1 = np.cross(st.unwrapped_positions(), st.velocities).sum(axis=0) + col.angular_momentum()
    scale_p = np.abs(st.velocities).sum()
    scale_l = np.abs(np.cross(st.unwrapped_positions(), st.velocities)).sum()
    assert np.abs(p1 - p0).max() < 1e-12 * scale_p
    if stats.pushed == 0:
        assert np.abs(l1 - l0).max() < 1e-12 * scale_l
    # nobody is left inside a colloid
    d = st.positions[:, None] - (col.positions % box.lengths)[None]
    d -= box.lengths * np.round(d / box.lengths)
    assert np.sqrt((d**2).sum(-1)).min() >= 1.5 * (1 - 1e-9)


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_bounce_back_is_thread_count_independent():
    results = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        box = Box(16, 16, 16)
        rg = np.random.default_rng(11)
        c0 = np.array([[5.0, 5.0, 5.0], [10.0, 11.0, 9.0]])
        x0 = rg.random((30000, 3)) * box.lengths
        d = x0[:, None] - c0[None]
        x0 = x0[(np.sqrt((d**2).sum(-1)) > 2.2).all(axis=1)]
        v = rg.normal(0, 1, (len(x0), 3))
        st = State(box, x0 + 0.5 * v, v, species=[Species("srd")])
        col = colloid_state(c0 + 0.05, np.full((2, 3), 0.1), np.zeros((2, 3)), 2.0, 70.0)
        bounce_back(st, col, c0, 0.5, "no-slip", kT=1.0, seed=2, timestep=4)
        results.append((st.positions.copy(), st.velocities.copy(), col.positions.copy(),
                        col.velocities.copy(), col.angular_velocities.copy()))
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    for a, b in zip(*results, strict=True):
        assert np.array_equal(a, b)


def test_group_events_is_a_sort_by_colloid_then_time_then_index():
    """The parallel counting sort against its naive twin: events grouped by colloid, each
    group sorted by (entry time, particle index); non-hits (-1) dropped; ties in time kept."""
    rg = np.random.default_rng(5)
    n, nc = 20011, 37
    candidates = rg.permutation(3 * n)[:n].astype(np.int64)  # not in index order
    hit_col = np.where(rg.random(n) < 0.3, rg.integers(0, nc, n), -1).astype(np.int64)
    hit_t = np.round(rg.random(n), 2)  # many equal times: the index decides
    ev_start, ev = K.group_events(candidates, hit_col, hit_t, nc)
    for j in range(nc):
        mine = np.flatnonzero(hit_col == j)
        order = sorted(mine, key=lambda k: (hit_t[k], candidates[k]))
        np.testing.assert_array_equal(ev[ev_start[j]:ev_start[j + 1]], candidates[order])
    assert ev_start[-1] == (hit_col >= 0).sum()


def test_reused_bounce_work_gives_the_same_bounces():
    """Work arrays kept between steps give the bounces of fresh arrays: the same step replayed
    with one BounceWork (last-bounce times reset), then with fewer particles (re-allocated)."""
    box = Box(12, 12, 12)
    c0 = np.array([[4.0, 5.0, 6.0], [8.5, 7.0, 5.5]])

    def step(n, work):
        rg = np.random.default_rng(n)
        x0 = rg.random((n, 3)) * box.lengths
        d = x0[:, None] - c0[None]
        x0 = x0[(np.sqrt((d**2).sum(-1)) > 2.1).all(axis=1)]
        v = rg.normal(0, 1, (len(x0), 3))
        st = State(box, x0 + 0.4 * v, v, species=[Species("srd")])
        col = colloid_state(c0 + 0.02, np.full((2, 3), 0.05), np.zeros((2, 3)), 2.0, 70.0)
        stats = bounce_back(st, col, c0, 0.4, "no-slip", kT=1.0, seed=n, timestep=1, work=work)
        return stats.bounces, st.positions, st.velocities, col.velocities

    work = BounceWork()
    for n in (8000, 8000, 6000):
        fresh, reused = step(n, None), step(n, work)
        assert fresh[0] == reused[0] > 20
        for a, b in zip(fresh[1:], reused[1:], strict=True):
            assert np.array_equal(a, b)


def test_colloid_map_lists_every_colloid_reaching_a_cell():
    rg = np.random.default_rng(4)
    L = np.array([10.0, 9.0, 11.0])
    c = rg.random((12, 3)) * L * 1.5 - 2.0  # unwrapped, some outside the box
    radius = rg.uniform(0.5, 2.0, 12)
    ncell = np.array([9, 8, 10])
    mstart, mlist = K.colloid_map(c, radius, L, ncell, 0.0, 0.0)
    pts = rg.random((20000, 3)) * L
    d = pts[:, None] - c[None]
    d -= L * np.round(d / L)
    inside = np.sqrt((d**2).sum(-1)) < radius[None]
    cells = ((np.minimum((pts[:, 2] / L[2] * ncell[2]).astype(int), ncell[2] - 1) * ncell[1]
              + np.minimum((pts[:, 1] / L[1] * ncell[1]).astype(int), ncell[1] - 1)) * ncell[0]
             + np.minimum((pts[:, 0] / L[0] * ncell[0]).astype(int), ncell[0] - 1))
    for p in range(len(pts)):
        listed = set(mlist[mstart[cells[p]]:mstart[cells[p] + 1]])
        assert set(np.flatnonzero(inside[p])) <= listed


def test_virtual_cells_fill_the_colloid_volume():
    """Virtual particles of a colloid (radius 1.3, a0 = 0.5, M = 5): their number is M per
    covered cell volume, and without noise (kT = 0) their momentum is that of the rigid body."""
    c = np.array([[3.1, 2.9, 3.3]])
    vc = np.array([[0.3, -0.2, 0.1]])
    omega = np.array([[0.0, 0.0, 0.7]])
    a0, M = 0.5, 5.0
    key = rng.key(1, 2, rng.STREAM_VIRTUAL)
    cells, sums, lever, _ = K.virtual_cells(c, vc, omega, np.array([1.3]), a0,
                                            np.array([0.1, -0.2, 0.05]), np.array([14, 14, 14]),
                                            M, 0.0, key, 5, 400, 0.0, 0.0)
    used = cells[0] >= 0
    n_v = sums[0, used, 3]
    expected = M * 4 / 3 * math.pi * 1.3**3 / a0**3
    assert abs(n_v.sum() - expected) < 0.03 * expected  # sampling (5^3 points) + rounding
    assert len(set(cells[0, used])) == used.sum()  # each cell once
    # rigid-body momentum: n_v (v_c + omega x r) per cell, exactly at kT = 0
    rigid = n_v[:, None] * (vc[0] + np.cross(omega[0], lever[0, used]))
    np.testing.assert_allclose(sums[0, used, :3], rigid, atol=1e-12)
    # the levers average to the centre (a full sphere)
    assert np.abs((n_v[:, None] * lever[0, used]).sum(0) / n_v.sum()).max() < 0.05


def test_virtual_cells_match_sampling_every_cell():
    """The kernel skips cells outside the sphere and takes inside cells whole; the covered
    counts and centroids equal those of sampling every cell (naive twin)."""
    import naive

    c, a, a0, shift, samples = np.array([4.37, 5.02, 3.81]), 1.7, 0.5, (0.13, -0.21, 0.4), 3
    M = 1e6  # n_v = M f is then never rounded to zero: every covered cell is listed
    key = rng.key(3, 1, rng.STREAM_VIRTUAL)
    cells, sums, lever, _ = K.virtual_cells(c[None], np.zeros((1, 3)), np.zeros((1, 3)),
                                            np.array([a]), a0, np.array(shift),
                                            np.array([40, 40, 40]), M, 0.0, key, samples, 800,
                                            0.0, 0.0)
    ref = naive.covered_cells(c, a, a0, shift, samples)
    used = cells[0] >= 0
    assert used.sum() == len(ref)
    flat = {((k[2] % 40) * 40 + k[1] % 40) * 40 + k[0] % 40: v for k, v in ref.items()}
    for cell, s, lev in zip(cells[0, used], sums[0, used], lever[0, used], strict=True):
        n_in, centroid = flat[cell]
        assert abs(s[3] - M * n_in / samples**3) <= 1.0  # stochastic rounding
        np.testing.assert_allclose(lev, centroid, atol=1e-12)


def test_suspension_run_is_bit_identical_for_threads_and_restart(tmp_path):
    """A small sheared suspension (virtual particles, WCA colloids, Müller-Plathe on the
    solvent): 1 and 2 numba threads, and a checkpoint + restart, give the same particles and
    fluxes bit for bit (the parallel event grouping, virtual cells and impulses included)."""
    from nanorheo.io import config as cfg
    from nanorheo.validate.srd import restart_identical, threads_identical

    config = cfg.parse({
        "system": {"cells": [10, 10, 20]},
        "colloids": {"volume_fraction": 0.1},
        "shear": {"method": "muller-plathe", "slabs": 10},
        "run": {"equilibration_steps": 100, "production_steps": 400, "blocks": 4,
                "trajectory_every": 0, "checkpoint_every": 0}})
    assert threads_identical(config).passed
    assert restart_identical(tmp_path, config).passed
