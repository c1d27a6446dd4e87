"""Colloids in a Lees–Edwards box: everything that meets through the sheared boundary meets
the other's image (displaced by delta along x, moving U faster), checked against the same
physical pair away from any boundary, against naive twins, and by momentum bookkeeping."""

import naive
import numpy as np
import pytest
from inputs import compute_one_type, one_type_pair

from nanorheo import Box, Simulation, Species, State, force
from nanorheo.core import rng
from nanorheo.md.build import random_packing, solvent_outside
from nanorheo.nlist import _kernels as nlist_kernels
from nanorheo.srd import SRDIntegrator
from nanorheo.srd import _colloid_kernels as K
from nanorheo.srd.colloids import bounce_back, colloid_state
from nanorheo.srd.coupled import ColloidSRDIntegrator

L3 = np.array([10.0, 9.0, 11.0])


@pytest.mark.parametrize("ncell", [(4, 3, 4), (1, 1, 1), (2, 3, 2), (4, 4, 3)])
def test_sheared_neighbor_list_matches_all_pairs(ncell):
    rg = np.random.default_rng(2)
    x = rg.random((150, 3)) * L3
    delta, rcut = 3.7, 2.5
    start, neigh = nlist_kernels.neighbor_list(x, L3, rcut, np.array(ncell), delta)
    d = naive.sheared_separation(x[:, None] - x[None], L3, delta)
    close = (d**2).sum(-1) < rcut**2
    np.fill_diagonal(close, False)
    for i in range(len(x)):
        assert list(neigh[start[i]:start[i + 1]]) == list(np.flatnonzero(close[i]))


def test_pair_force_through_the_sheared_boundary_is_the_image_pair():
    """Two WCA colloids meeting through z = Lz: forces and the pair virial z_ij F_x equal those
    of the same pair placed in the middle of a plain box."""
    delta = 2.35
    box = Box(*L3, shear_rate=0.1, shear_offset=delta)
    wca = dict(epsilon=1.0, sigma_add=0.0)
    # colloid 1 near the top; colloid 0 near the bottom, seen from 1 at x + delta, z + Lz
    x = np.array([[4.45, 4.0, 0.2], [5.0, 4.3, 10.4]])
    f, e, w = compute_one_type(one_type_pair(force.WCA, 2 ** (1 / 6) * 2.0, **wca), x, 1.0, box)
    y = np.array([[4.45 + delta, 4.0, 0.2 + 11.0], [5.0, 4.3, 10.4]])
    y[:, 2] -= 5.0  # both away from the z boundary of a plain box
    g, e2, w2 = compute_one_type(one_type_pair(force.WCA, 2 ** (1 / 6) * 2.0, **wca), y, 1.0,
                                 Box(*L3))
    assert np.abs(f[0]).max() > 0.1  # they do touch
    np.testing.assert_allclose(f, g, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(e, e2, rtol=1e-12)
    dz = y[0, 2] - y[1, 2]
    assert w.sum() == pytest.approx(dz * g[0, 0], rel=1e-12)
    assert w.sum() == pytest.approx(w2.sum(), rel=1e-12)


@pytest.mark.parametrize("side", [-1, 1])
@pytest.mark.parametrize("rule", ["no-slip", "slip"])
def test_bounce_through_the_sheared_boundary_is_the_image_bounce(side, rule):
    """A particle at the bottom (side -1) or top (+1) of a Lees–Edwards box hits a colloid on
    the other side through the sheared boundary. The same physical pair in a box twice as
    tall, the particle put in the colloid's frame (x - n delta(t), z - n Lz, v_x - n U), gives
    the same bounce: particle, colloid velocity, spin and position to rounding."""
    L = np.array([20.0, 20.0, 20.0])
    delta_end, U, dt = 7.3, 0.8, 1.0
    c0 = np.array([5.0, 5.0, 19.5 if side == -1 else 0.5])
    vc = np.array([0.1, 0.02, -0.05])
    n = side  # how many boxes the particle lies above the colloid
    # the particle's start in its own frame: it heads for the colloid's image
    v = np.array([0.05, 0.0, 0.6 * n])
    # ends 0.3 along x from the image's centre, c_x + vc_x dt + n delta
    x_start = np.array([c0[0] + vc[0] * dt + n * delta_end + 0.3 - v[0] * dt, 5.2,
                        0.9 if n == -1 else 19.1])
    omega = np.array([0.0, 0.1, 0.0])

    def run(box, x0, vel):
        x0 = np.array([x0])
        st = State(box, x0 + vel * dt, np.array([vel]), species=[Species("srd", mass=1.0)])
        box.wrap(st.positions, st.images)
        col = colloid_state(np.array([c0 + vc * dt]), np.array([vc]), np.array([omega]), 1.0,
                            10.0)
        stats = bounce_back(st, col, np.array([c0]), dt, rule, kT=1.0, seed=3, timestep=5)
        assert stats.bounces == 1 and stats.pushed == 0
        return st, col, stats

    st, col, s1 = run(Box(*L, shear_rate=U / L[2], shear_offset=delta_end), x_start, v)
    # the twin: the particle's copy in the colloid's frame, in a plain box 40 tall (the
    # colloid 10 up from where it was, away from every boundary)
    up = np.array([0.0, 0.0, 10.0])
    twin_x = x_start - np.array([n * (delta_end - U * dt), 0.0, n * L[2]]) + up
    twin_v = v - np.array([n * U, 0.0, 0.0])
    c_saved = c0.copy()
    c0[:] = c0 + up
    tw, tcol, s2 = run(Box(20.0, 20.0, 40.0), twin_x, twin_v)
    c0[:] = c_saved
    got = st.positions[0] - np.array([n * delta_end, 0.0, n * L[2]]) + up
    want = tw.positions[0].copy()
    want[:2] = (want[:2] + L[:2] - got[:2] + L[:2] / 2) % L[:2] + got[:2] - L[:2] / 2  # x, y
    np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(st.velocities[0] - np.array([n * U, 0, 0]), tw.velocities[0],
                               atol=1e-13)
    np.testing.assert_allclose(col.velocities, tcol.velocities, atol=1e-14)
    np.testing.assert_allclose(col.angular_velocities, tcol.angular_velocities, atol=1e-14)
    np.testing.assert_allclose(col.positions + up, tcol.positions, atol=1e-12)
    assert s1.virial_xz == pytest.approx(s2.virial_xz, rel=1e-10, abs=1e-14)
    assert s1.virial_xz != 0.0


def test_colloid_map_lists_every_sheared_image():
    rg = np.random.default_rng(5)
    delta = 4.1
    c = rg.random((14, 3)) * L3
    c[:5, 2] = rg.choice([0.3, 10.8, -0.2, 11.1, 0.0], 5)  # at and just beyond z = 0, Lz
    radius = rg.uniform(0.5, 2.0, 14)
    ncell = np.array([9, 8, 10])
    mstart, mlist = K.colloid_map(c, radius, L3, ncell, 0.0, delta)
    pts = rg.random((20000, 3)) * L3
    d = naive.sheared_separation(pts[:, None] - c[None], L3, delta)
    inside = np.sqrt((d**2).sum(-1)) < radius[None]
    assert inside[:, :5].any(0).all()
    cc = np.minimum((pts / L3 * ncell).astype(int), ncell - 1)
    cells = (cc[:, 2] * ncell[1] + cc[:, 1]) * ncell[0] + cc[:, 0]
    for p in range(len(pts)):
        listed = set(mlist[mstart[cells[p]]:mstart[cells[p] + 1]])
        assert set(np.flatnonzero(inside[p])) <= listed


@pytest.mark.parametrize("cz, sz", [(0.9, 0.2), (0.9, -0.2), (10.3, 0.2), (10.3, -0.2)])
def test_virtual_cells_through_the_sheared_boundary_match_sampling(cz, sz):
    """A colloid cut by the sheared boundary: its virtual particles sit in the cells of the box's
    own frame that its images cover (naive twin sampling every cell), with the image's
    velocity v_x + n U, and the frame n of each cell."""
    c = np.array([4.37, 5.02, cz])
    a, a0, samples, delta, U = 1.7, 0.5, 3, 3.3, 0.7
    shift = np.array([0.13, -0.21, sz])
    dims = (20, 18, 22)
    L = np.array(dims) * a0
    vc = np.array([[0.2, 0.0, 0.0]])
    key = rng.key(3, 1, rng.STREAM_VIRTUAL)
    M = 1e6  # n_v = M f is never rounded to zero: every covered cell is listed
    cells, sums, lever, frame = K.virtual_cells(c[None], vc, np.zeros((1, 3)), np.array([a]),
                                                a0, shift, np.array(dims), M, 0.0, key,
                                                samples, 800, delta, U)
    ref = naive.covered_cells_sheared(c, a, a0, shift, samples, dims, L, delta)
    used = cells[0] >= 0
    assert used.sum() == len(ref)
    assert set(frame[0, used]) == {0, 1 if cz < 5 else -1}
    for cell, s, lev, n in zip(cells[0, used], sums[0, used], lever[0, used], frame[0, used],
                               strict=True):
        n_in, centroid = ref[cell]
        assert abs(s[3] - M * n_in / samples**3) <= 1.0
        np.testing.assert_allclose(lev, centroid, atol=1e-12)
        assert s[0] == pytest.approx(s[3] * (0.2 + n * U), rel=1e-12)
        kz = cell // (dims[0] * dims[1])
        assert (n != 0) == (abs(kz * a0 - cz) > L[2] / 2)  # image cells: the far side


def _sheared_suspension(rate=0.05, seed=1):
    box = Box(12, 12, 12, shear_rate=rate)
    R = 2.0
    c = random_packing(box, R, n=5, seed=seed)
    c[:2, 2] = [0.25, 11.75]  # two colloids across the sheared boundary from the start
    c[:2, 0] = [3.0, 9.0]
    x = solvent_outside(box, c, np.full(len(c), R), 5.0, seed=seed + 1)
    rg = np.random.default_rng(seed + 2)
    v = rg.normal(0, 1, (len(x), 3))
    v -= v.mean(0)
    st = State(box, x, v, species=[Species("srd")])
    mass = 5.0 * 4.0 / 3.0 * np.pi * R**3
    vcol = rg.normal(0, 0.05, (len(c), 3))
    vcol[:2, 2] = [-0.3, 0.3]  # heading through z = 0 and z = Lz (0.25 away; the friction
    # stops them within ~0.5)
    col = colloid_state(c, vcol, rg.normal(0, 0.05, (len(c), 3)), R, mass)
    sim = Simulation(st, seed=seed)
    pot = one_type_pair(force.WCA, 2 ** (1 / 6) * 2 * R + 0.01, 0.3 * R, epsilon=1.0,
                        sigma_add=0.0)
    srd = SRDIntegrator(dt=0.1)
    sim.operations.integrator = ColloidSRDIntegrator(srd, col, pot, md_steps=5)
    return sim, col


def test_sheared_suspension_momentum_changes_only_through_the_boundary():
    """Without thermostat, x-momentum changes only when a particle or colloid passes the
    sheared boundary (by -m U per pass upwards): P_x + U (m sum n_z + sum M n_z) is constant
    to rounding, P_y and P_z are conserved; colloids do pass, and bounce through it."""
    sim, col = _sheared_suspension()
    st = sim.state
    it = sim.operations.integrator
    U = st.box.shear_velocity

    def ledger():
        p = st.momentum() + col.momentum()
        p[0] += U * (st.species[0].mass * st.images[:, 2].sum()
                     + (col.masses * it.z_crossings).sum())
        return p

    p0 = ledger()
    passes, last = 0, it.z_crossings.copy()
    for _ in range(30):
        sim.run(20, progress=False)
        passes += int(np.abs(it.z_crossings - last).sum())
        last = it.z_crossings.copy()
    assert passes >= 2
    assert np.abs(st.images[:, 2]).sum() > 1000
    scale = np.abs(st.velocities).sum()
    assert np.abs(ledger() - p0).max() < 1e-10 * scale
    assert it.pushed < 1e-3 * it.bounces
    # no SRD particle inside a colloid or one of its sheared images
    delta = st.box.shear_offset
    assert delta == st.box.offset_at(sim.timestep * it.dt)
    d = naive.sheared_separation(st.positions[:, None] - col.positions[None],
                                 st.box.lengths, delta)
    assert np.sqrt((d**2).sum(-1)).min() >= 2.0 * (1 - 1e-9)
    assert (col.positions[:, 2] >= 0).all() and (col.positions[:, 2] < st.box.Lz).all()


def test_sheared_suspension_is_bit_identical_for_threads_and_restart(tmp_path):
    """A Lees–Edwards suspension (virtual particles, WCA colloids, profile thermostat): 1 and 2
    threads, and a checkpoint + restart, give the same particles and stress bit for bit."""
    from nanorheo.io import config as cfg
    from nanorheo.validate.srd import restart_identical, threads_identical

    config = cfg.parse({
        "system": {"cells": [10, 10, 20]},
        "colloids": {"volume_fraction": 0.1},
        "srd": {"thermostat": "profile"},
        "shear": {"method": "lees-edwards", "shear_rate": 0.05, "slabs": 10},
        "run": {"equilibration_steps": 100, "production_steps": 400, "blocks": 4,
                "trajectory_every": 0, "checkpoint_every": 0}})
    assert threads_identical(config).passed
    assert restart_identical(tmp_path, config).passed

