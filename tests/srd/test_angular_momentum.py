"""The angular-momentum-conserving SRD collision (SRD+a): its kernels against the numpy twin,
per-cell conservation of momentum and angular momentum, the thermostat's energy, and total
momentum and angular momentum of a suspension with colloids over 1000 steps."""

from __future__ import annotations

import naive
import numba
import numpy as np
import pytest

from nanorheo.core import _kernels as core_kernels
from nanorheo.core import rng
from nanorheo.core.box import Box
from nanorheo.core.cells import CellGrid
from nanorheo.core.errors import ConfigError
from nanorheo.simulation import Simulation
from nanorheo.srd import SRDIntegrator
from nanorheo.srd import _angular_kernels as A
from nanorheo.srd import _kernels as K
from nanorheo.srd.build import random_fluid
from nanorheo.srd.walls import Walls

RULES = {"random-axis": K.RULE_RANDOM_AXIS, "lammps": K.RULE_LAMMPS}


def _collision(rule, thermostat=K.THERMO_NONE, density=5.0, seed=4, kT=1.0):
    """A fluid with a flow, binned in a shifted grid; returns (x, v, v', cells, shift, a0, R)."""
    a0 = 0.8
    shape = (5, 4, 3)
    box = Box(*(n * a0 for n in shape))
    st = random_fluid(box, density, a0=a0, seed=seed)
    x = st.positions
    v = st.velocities + np.array([0.3, -0.2, 0.1]) + 0.5 * np.sin(x[:, [2, 0, 1]])
    grid = CellGrid(box, a0)
    shift = np.array([0.31, -0.17, 0.05]) * a0
    ox, oy, oz = grid.offsets(shift)
    cell = np.empty(st.N, dtype=np.int32)
    core_kernels.bin_cells(x, 1 / a0, ox, oy, oz, grid.tables, cell)
    key = rng.key(seed, 7, rng.STREAM_ROTATION)
    alpha = 130.0
    R = naive.rotations(key, grid.ncells, rule, alpha)
    a = np.radians(alpha)
    mom = np.empty((grid.ncells, A.MOMENT_COLS))
    rec = np.empty((grid.ncells, A.RECORD_COLS))
    vn = v.copy()
    A.collide(x, vn, cell, 1 / a0, (ox, oy, oz), a0, key, rng.key(seed, 7, rng.STREAM_THERMOSTAT),
              rule, np.cos(a), np.sin(a), thermostat, kT, mom, rec)
    return x, v, vn, cell, grid.ncells, shift, a0, R


@pytest.mark.parametrize("rule", RULES.values())
def test_collision_matches_naive(rule):
    x, v, vn, cell, ncells, shift, a0, R = _collision(rule)
    # the naive twin (numpy pseudo-inverse) agrees to rounding, and cells did change
    ref = naive.collide_angular(x, v, cell, ncells, R, shift, a0)
    np.testing.assert_allclose(vn, ref, rtol=0, atol=1e-12)
    assert np.abs(vn - v).max() > 0.1
    # and the cell coordinates are those of the binning: within [0, a0)
    r = naive.cell_coordinates(x, shift, a0)
    assert r.min() >= 0 and r.max() < a0


def _per_cell_p_and_l(x, v, cell, ncells, shift, a0):
    r = naive.cell_coordinates(x, shift, a0)
    p = np.zeros((ncells, 3))
    lam = np.zeros((ncells, 3))
    np.add.at(p, cell, v)
    np.add.at(lam, cell, np.cross(r, v))  # about the cell's corner: any fixed point will do
    return p, lam


@pytest.mark.parametrize("thermostat", [K.THERMO_NONE, K.THERMO_RESCALE, K.THERMO_MBS])
@pytest.mark.parametrize("rule", RULES.values())
def test_each_cell_keeps_momentum_and_angular_momentum(rule, thermostat):
    x, v, vn, cell, ncells, shift, a0, _ = _collision(rule, thermostat)
    p0, l0 = _per_cell_p_and_l(x, v, cell, ncells, shift, a0)
    p1, l1 = _per_cell_p_and_l(x, vn, cell, ncells, shift, a0)
    scale_p = np.abs(v).sum() / ncells
    scale_l = a0 * scale_p
    assert np.abs(p1 - p0).max() < 1e-12 * scale_p
    assert np.abs(l1 - l0).max() < 1e-12 * scale_l
    # the plain SRD rotation does not keep the cell angular momentum: the test can fail
    xs, vs, _, cs, nc, sh, a, R = _collision(rule)
    plain = naive.collide(vs, cs, nc, R)
    assert np.abs(_per_cell_p_and_l(xs, plain, cs, nc, sh, a)[1] - l0).max() > 1e-3 * scale_l


def test_rescale_thermostat_sets_the_internal_energy():
    kT = 0.7
    x, v, vn, cell, ncells, shift, a0, _ = _collision(K.RULE_RANDOM_AXIS, K.THERMO_RESCALE, kT=kT)
    r = naive.cell_coordinates(x, shift, a0)
    checked = 0
    for c in range(ncells):
        idx = np.flatnonzero(cell == c)
        n = len(idx)
        if n < 2:
            assert np.array_equal(vn[idx], v[idx])  # lone particles are left alone
            continue
        d = r[idx] - r[idx].mean(axis=0)
        w = vn[idx] - vn[idx].mean(axis=0)
        inertia = (d * d).sum() * np.eye(3) - d.T @ d
        omega = np.linalg.pinv(inertia) @ np.cross(d, w).sum(axis=0)
        internal = w - np.cross(omega, d)  # velocities relative to the cell's rigid motion
        dof = 1 if n == 2 else 3 * n - 6
        assert 0.5 * (internal**2).sum() == pytest.approx(0.5 * dof * kT, rel=1e-10)
        checked += 1
    assert checked > 40


def test_fluid_keeps_temperature_with_rescale_and_total_momentum():
    box = Box(6.0, 6.0, 6.0)
    st = random_fluid(box, 5.0, a0=1.0, seed=2, kT=1.0)
    sim = Simulation(st, seed=5)
    sim.operations.integrator = SRDIntegrator(dt=0.3, thermostat="rescale",
                                              angular_momentum=True)
    p0 = st.velocities.sum(axis=0)
    sim.run(300, progress=False)
    np.testing.assert_allclose(st.velocities.sum(axis=0), p0, atol=1e-10 * st.N)
    kT = (st.velocities**2).sum() / (3 * st.N)
    # equipartition: sampled kT within 3 standard errors of a 1080-particle gas
    assert kT == pytest.approx(1.0, abs=3 * np.sqrt(2 / (3 * st.N)))


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_bit_identical_for_one_and_two_threads():
    out = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            st = random_fluid(Box(5.0, 4.0, 6.0), 5.0, a0=1.0, seed=8)
            sim = Simulation(st, seed=3)
            sim.operations.integrator = SRDIntegrator(dt=0.2, thermostat="rescale",
                                                      angular_momentum=True)
            sim.run(40, progress=False)
            out.append(st.velocities.copy())
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(out[0], out[1])


def test_unsupported_combinations_are_refused():
    with pytest.raises(ConfigError, match="srd.angular_momentum"):
        SRDIntegrator(dt=0.1, walls=Walls(), angular_momentum=True)


def _kurtosis_after(thermostat, steps=600, samples=12, every=50):
    """<w^4>/<w^2>^2 of the velocity components of an SRD+a fluid at lambda = 0.1 (6^3 cells,
    M = 5), sampled every ``every`` steps after ``steps``; and the mean kT."""
    st = random_fluid(Box(6.0, 6.0, 6.0), 5.0, a0=1.0, seed=3, kT=1.0)
    sim = Simulation(st, seed=7)
    sim.operations.integrator = SRDIntegrator(dt=0.1, thermostat=thermostat,
                                              angular_momentum=True)
    sim.run(steps, progress=False)
    m2 = m4 = 0.0
    for _ in range(samples):
        sim.run(every, progress=False)
        w = st.velocities - st.velocities.mean(axis=0)
        m2 += (w**2).mean() / samples
        m4 += (w**4).mean() / samples
    return m4 / m2**2, m2


def test_mbs_keeps_srda_velocities_maxwellian():
    # Rescaling each cell to its mean internal energy makes the velocities sub-Gaussian at small
    # lambda (kurtosis ~2.75 here; a slip colloid then runs ~10 % cold, docs/srd.md); drawing
    # that energy from Gamma(dof/2) kT keeps them Maxwellian (kurtosis 3). Standard error of
    # the kurtosis of ~39 000 components: sqrt(24/N) ~ 0.025 if independent; 0.1 allows for
    # the correlation between samples.
    k_mbs, kT = _kurtosis_after("mbs")
    assert k_mbs == pytest.approx(3.0, abs=0.1)
    assert kT == pytest.approx(1.0, abs=0.03)
    k_rescale, _ = _kurtosis_after("rescale")
    assert k_rescale < 2.85  # the test can fail: rescaling is measurably not Maxwellian


def _suspension(angular, seed=1, virtual=False):
    """Two free colloids (radius 2, far apart, no potential) in a 12^3 SRD+a fluid."""
    from nanorheo import Species, State
    from nanorheo.md.build import solvent_outside
    from nanorheo.srd.colloids import colloid_state
    from nanorheo.srd.coupled import ColloidSRDIntegrator

    box = Box(12.0, 12.0, 12.0)
    R = 2.0
    c = np.array([[3.0, 3.0, 3.0], [9.0, 9.0, 9.0]])
    x = solvent_outside(box, c, np.full(2, R), 5.0, seed=seed)
    rg = np.random.default_rng(seed)
    v = rg.normal(0, 1, (len(x), 3))
    st = State(box, x, v, species=[Species("srd")])
    col = colloid_state(c, rg.normal(0, 0.05, (2, 3)), rg.normal(0, 0.05, (2, 3)), R,
                   5.0 * 4.0 / 3.0 * np.pi * R**3)
    sim = Simulation(st, seed=seed)
    sim.operations.integrator = ColloidSRDIntegrator(
        SRDIntegrator(dt=0.1, angular_momentum=angular), col, None, md_steps=5, rule="no-slip",
        virtual=virtual)
    return sim, col


def _total_angular_momentum(st, col):
    r = st.box.unwrap(st.positions, st.images)
    return np.cross(r, st.velocities).sum(0) + col.angular_momentum(), \
        float(np.linalg.norm(np.cross(r, st.velocities), axis=1).sum())


@pytest.mark.parametrize("virtual", [False, True])
def test_suspension_keeps_total_angular_momentum_over_1000_steps(monkeypatch, virtual):
    """Solvent (SRD+a, no thermostat) plus two no-slip colloids: P and L to 1e-10 relative.

    A periodic box has no total angular momentum of its own: the unwrapped L = sum r x p
    changes where an exchange joins particles of different periodic images (a collision cell
    or a bounce across the boundary) by K x dp, K the lattice vector between the images. The
    test books those image terms (from the velocity changes the kernels made) and checks
    L - booked, which every collision and every bounce must keep exactly."""
    import nanorheo.srd._colloid_kernels as colloid_kernels
    import nanorheo.srd.coupled as coupled_module

    sim, col = _suspension(angular=True, seed=1, virtual=virtual)
    it = sim.operations.integrator
    st = sim.state
    L = st.box.lengths
    a0 = 1.0
    booked = np.zeros(3)
    collide, bounce = A.collide, coupled_module.bounce_back

    def booked_collide(x, v, cell, inv_a0, offsets, *args):
        nonlocal booked
        v0 = v.copy()
        xv, vv = (args[-1][0], args[-1][1]) if args[-1] is not None else (None, None)
        vv0 = None if vv is None else vv.copy()
        collide(x, v, cell, inv_a0, offsets, *args)
        shift = a0 - np.asarray(offsets)
        lattice = st.box.unwrap(x, st.images) - naive.cell_coordinates(x, shift, a0)
        booked += np.cross(lattice, v - v0).sum(0)
        if xv is not None:  # virtual particles: unwrapped at their colloid's centre + lever
            unwrapped = col.positions[it._v_owner] + it._v_lever
            lattice = unwrapped - naive.cell_coordinates(xv, shift, a0)
            booked += np.cross(lattice, vv - vv0).sum(0)

    def booked_bounce(state, colloids, *args, **kw):
        nonlocal booked
        v0 = state.velocities.copy()
        stats = bounce(state, colloids, *args, **kw)
        hit = np.flatnonzero(np.any(state.velocities != v0, axis=1))
        if len(hit):
            x = state.positions[hit]
            d = x[:, None] - colloids.positions[None]
            partner = np.argmin(((d - L * np.round(d / L)) ** 2).sum(-1), axis=1)
            rel = state.box.unwrap(x, state.images[hit]) - colloids.positions[partner]
            lattice = L * np.round(rel / L)  # unwrapped minus minimum-image separation
            booked += np.cross(lattice, state.velocities[hit] - v0[hit]).sum(0)
        return stats

    def booked_push_out(x, v, img, *args):
        """A push-out (the last resort for particles found inside a colloid) moves particles
        radially without an impulse: momentum is kept, angular momentum is not (dL = dx x p).
        These are not exchanges; they are booked separately and reported."""
        nonlocal pushed_dl
        before = st.box.unwrap(x, img)
        moved = push_out(x, v, img, *args)
        pushed_dl += np.cross(st.box.unwrap(x, img) - before, v).sum(0)
        return moved

    pushed_dl = np.zeros(3)
    push_out = colloid_kernels.push_out
    monkeypatch.setattr(colloid_kernels, "push_out", booked_push_out)
    monkeypatch.setattr(A, "collide", booked_collide)
    monkeypatch.setattr(coupled_module, "bounce_back", booked_bounce)
    p0 = st.momentum() + col.momentum()
    l0, scale = _total_angular_momentum(st, col)
    sim.run(1000, progress=False)
    assert it.bounces > 5000 and it.pushed < 1e-3 * it.bounces
    l1, _ = _total_angular_momentum(st, col)
    assert np.abs(st.momentum() + col.momentum() - p0).max() < 1e-10 * np.abs(st.velocities).sum()
    assert np.abs(l1 - booked - pushed_dl - l0).max() < 1e-10 * scale
    # what the few push-outs cost (0-4 per ~27 000 bounces): <= ~1e-8 of sum |r x p| in 1000 steps
    assert np.abs(pushed_dl).max() < 1e-7 * scale
    assert np.abs(booked).max() > 1e-4 * scale  # the image terms are there, and large


def test_plain_collision_does_not_keep_angular_momentum():
    """The same suspension with the plain SRD rotation: L changes by far more than 1e-10
    even without the image terms' bookkeeping being needed to see it (no SRD+a)."""
    sim, col = _suspension(angular=False)
    l0, scale = _total_angular_momentum(sim.state, col)
    sim.run(20, progress=False)
    assert np.abs(_total_angular_momentum(sim.state, col)[0] - l0).max() > 1e-4 * scale
