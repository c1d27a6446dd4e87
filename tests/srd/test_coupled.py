"""The coupled SRD–colloid integrator: conservation, input rules, restart."""

import warnings

import numpy as np
import pytest
from inputs import one_type_pair

from nanorheo import Box, Simulation, Species, State, force
from nanorheo.core.errors import ConfigError
from nanorheo.io import checkpoint
from nanorheo.md.build import random_packing, solvent_outside
from nanorheo.srd import SRDIntegrator
from nanorheo.srd.colloids import colloid_state
from nanorheo.srd.coupled import ColloidSRDIntegrator


def _system(n_colloids=4, R=2.0, L=12, seed=1, rule="no-slip", virtual=True, potential=True,
            virtual_density_ratio=1.0, **srd_options):
    box = Box(L, L, L)
    c = random_packing(box, R, n=n_colloids, seed=seed)
    x = solvent_outside(box, c, np.full(len(c), R), 5.0, seed=seed + 1)
    rg = np.random.default_rng(seed + 2)
    v = rg.normal(0, 1, (len(x), 3))
    v -= v.mean(0)
    st = State(box, x, v, species=[Species("srd")])
    mass = 5.0 * 4.0 / 3.0 * np.pi * R**3  # density matched to the solvent
    col = colloid_state(c, rg.normal(0, 0.05, (len(c), 3)), rg.normal(0, 0.05, (len(c), 3)), R,
                        mass)
    sim = Simulation(st, seed=seed)
    pot = one_type_pair(force.WCA, 2 ** (1 / 6) * 2 * R + 0.01, 0.3 * R, epsilon=1.0,
                        sigma_add=0.0) if potential else None
    sim.operations.integrator = ColloidSRDIntegrator(SRDIntegrator(dt=0.1, **srd_options), col, pot,
                                                     md_steps=5, rule=rule, virtual=virtual,
                                                     virtual_density_ratio=virtual_density_ratio)
    return sim, col


@pytest.mark.parametrize("rule, ratio", [("no-slip", 1.0), ("slip", 1.0), ("no-slip", 4.0)])
def test_total_momentum_conserved_over_1000_steps(rule, ratio):
    sim, col = _system(rule=rule, virtual_density_ratio=ratio)
    st = sim.state
    p0 = st.momentum() + col.momentum()
    sim.run(1000, progress=False)
    p1 = st.momentum() + col.momentum()
    scale = np.abs(st.velocities).sum()
    assert np.abs(p1 - p0).max() < 1e-10 * scale
    it = sim.operations.integrator
    assert it.bounces > 10_000
    assert it.pushed < 1e-3 * it.bounces
    # no SRD particle inside a colloid at the end
    L = st.box.lengths
    d = st.positions[:, None] - (col.positions % L)[None]
    d -= L * np.round(d / L)
    assert np.sqrt((d**2).sum(-1)).min() >= 2.0 * (1 - 1e-9)


def test_slip_colloids_take_no_torque_from_bounces_or_virtual_particles():
    """Specular bounces and the normal part of the virtual particles' exchange both act
    through the centre: a slip colloid's spin stays as it was, to rounding, while its velocity
    changes."""
    sim, col = _system(rule="slip")
    w0, v0 = col.angular_velocities.copy(), col.velocities.copy()
    with pytest.warns(UserWarning, match="slip colloids with the standard collision"):
        sim.run(200, progress=False)
    np.testing.assert_allclose(col.angular_velocities, w0, rtol=0, atol=1e-14)
    assert np.abs(col.velocities - v0).max() > 1e-3


def test_slip_virtual_particles_need_the_standard_collision():
    col = colloid_state(np.array([[6.0, 6.0, 6.0]]), np.zeros((1, 3)), np.zeros((1, 3)), 2.0, 100.0)
    srd = SRDIntegrator(dt=0.1, angular_momentum=True)
    with pytest.raises(ConfigError, match="colloids.virtual = True: must be false for slip"):
        ColloidSRDIntegrator(srd, col, None, rule="slip", virtual=True)
    ColloidSRDIntegrator(srd, col, None, rule="slip", virtual=False)  # allowed


def _warnings_of_one_colloid(lam, rule="slip", thermostat="mbs"):
    """The warnings a one-step SRD+a run with one colloid of radius 2 (8^3 box, mean free path
    ``lam``) gives, as strings."""
    from nanorheo.srd.build import fluid_around

    box = Box(8.0, 8.0, 8.0)
    c = np.array([[4.0, 4.0, 4.0]])
    sim = Simulation(fluid_around(box, c, np.array([2.0]), 5.0, seed=1), seed=1)
    col = colloid_state(c, np.zeros((1, 3)), np.zeros((1, 3)), 2.0, 167.0)
    srd = SRDIntegrator(dt=lam, angular_momentum=True, thermostat=thermostat)
    sim.operations.integrator = ColloidSRDIntegrator(srd, col, None, rule=rule, virtual=False)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        sim.run(1, progress=False)
    return [str(w.message) for w in caught]


def test_srda_rescale_thermostat_with_colloids_warns():
    """Rescaling SRD+a cells at lambda < 0.5 cools colloids (docs/srd.md): the run says so."""
    for thermostat, warns in (("rescale", True), ("mbs", False)):
        said = [m for m in _warnings_of_one_colloid(0.1, thermostat=thermostat)
                if "srd.thermostat = 'rescale'" in m]
        assert bool(said) == warns, said
        if warns:
            assert "srd.mean_free_path = 0.1 < 0.5" in said[0]


def test_slip_colloids_at_a_long_mean_free_path_warn():
    """Slip friction falls with lambda/R (~0.75 of Stokes' at lambda = 0.6, docs/colloids.md):
    a slip run at lambda >= 0.5 says so, a no-slip one or one at 0.3 does not."""
    for lam, rule, warns in ((0.6, "slip", True), (0.3, "slip", False), (0.6, "no-slip", False)):
        said = [m for m in _warnings_of_one_colloid(lam, rule) if "Knudsen" in m]
        assert bool(said) == warns, (lam, rule, said)
        if warns:
            assert "srd.mean_free_path = 0.6 >= 0.5" in said[0]


def test_slip_conserves_kinetic_energy():
    """Elastic slip bounces (with the colloid's recoil), energy-conserving SRD collisions, no
    virtual particles or potential: total kinetic energy is constant to rounding."""
    sim, col = _system(rule="slip", virtual=False, potential=False)
    st = sim.state

    def energy():
        return st.kinetic_energy() + 0.5 * float(
            (col.masses[:, None] * col.velocities**2).sum()
            + (col.inertia[:, None] * col.angular_velocities**2).sum())

    e0 = energy()
    sim.run(300, progress=False)
    assert sim.operations.integrator.bounces > 3000
    assert energy() == pytest.approx(e0, rel=1e-11)


def test_pulled_colloid_keeps_its_velocity_and_total_momentum():
    from nanorheo.srd.pull import PulledColloid

    sim, col = _system(n_colloids=1, potential=False)
    pull = PulledColloid(0, (0.1, 0.0, 0.0))
    sim.operations.updaters.append(pull)
    sim.run(1, progress=False)
    p0 = sim.state.momentum() + col.momentum()
    x0 = col.positions[0].copy()
    pull.reset()
    sim.run(200, progress=False)
    np.testing.assert_array_equal(col.velocities[0], (0.1, 0.0, 0.0))
    p1 = sim.state.momentum() + col.momentum()
    assert np.abs(p1 - p0).max() < 1e-10 * np.abs(sim.state.velocities).sum()
    assert pull.steps == 200 and pull.impulse[0] < 0  # the fluid drags it back
    # held, it is heavy: the impulses within a step barely move it off the imposed path
    # (with its own mass it ran ~7 % slow), and the speed it is compared with is its actual one
    dt = sim.operations.integrator.dt
    actual = (col.positions[0, 0] - x0[0]) / (200 * dt)
    assert actual == pytest.approx(0.1, rel=1e-3)
    assert pull.relative[0] / 200 == pytest.approx(actual - sim.state.velocities[:, 0].mean(),
                                                   abs=1e-3 * 0.1)
    with pytest.raises(ConfigError, match="pull.index = 3: must be in 0..0"):
        s2, _ = _system(n_colloids=1, potential=False)
        s2.operations.updaters.append(PulledColloid(3, (0.1, 0, 0)))
        s2.run(1, progress=False)


def test_restart_is_bit_identical(tmp_path):
    a, ca = _system()
    a.run(60, progress=False)
    b, cb = _system()
    b.run(25, progress=False)
    checkpoint.save(tmp_path / "c.npz", b)
    c, cc = _system()
    checkpoint.load(tmp_path / "c.npz", c)
    c.run(35, progress=False)
    oa, oc = np.argsort(a.state.ids), np.argsort(c.state.ids)
    assert np.array_equal(a.state.positions[oa], c.state.positions[oc])
    assert np.array_equal(ca.positions, cc.positions)
    assert np.array_equal(ca.angular_velocities, cc.angular_velocities)


def test_virtual_particles_fill_the_colloids_at_the_chosen_density():
    """The virtual particles of all cells a colloid covers number ratio x M x its volume
    (stochastic rounding per cell, 27-point sampling of cut cells: a few per cent)."""
    for ratio in (1.0, 3.5):
        sim, col = _system(n_colloids=4, virtual_density_ratio=ratio)
        sim.run(1, progress=False)
        it = sim.operations.integrator
        counts = [it.virtual_sums(t, np.random.default_rng(t).random(3), it.srd.grid)[1][:, 3].sum()
                  for t in range(20)]
        expected = ratio * 5.0 * 4 * (4.0 / 3.0) * np.pi * 2.0**3
        assert abs(np.mean(counts) / expected - 1) < 0.02, (ratio, np.mean(counts), expected)


def test_input_rules():
    box = Box(8, 8, 8)
    st = State(box, np.random.default_rng(0).random((2000, 3)) * 8, np.zeros((2000, 3)))
    col = colloid_state(np.array([[2.0, 2.0, 2.0], [2.5, 2.0, 2.0]]), np.zeros((2, 3)),
                   np.zeros((2, 3)), 1.0, 10.0)
    sim = Simulation(st, seed=1)
    sim.operations.integrator = ColloidSRDIntegrator(SRDIntegrator(dt=0.1), col)
    with pytest.raises(ConfigError, match="overlap"):
        sim.run(1, progress=False)
    small = colloid_state(np.array([[4.0, 4.0, 4.0]]), np.zeros((1, 3)), np.zeros((1, 3)), 0.4, 1.0)
    sim = Simulation(st, seed=1)
    sim.operations.integrator = ColloidSRDIntegrator(SRDIntegrator(dt=0.1), small)
    with pytest.warns(UserWarning, match="colloid radius 0.4 < a0 = 1"):
        sim.run(1, progress=False)
    with pytest.raises(ConfigError, match="srd.collision_period = 2: must be 1 with colloids"):
        ColloidSRDIntegrator(SRDIntegrator(dt=0.1, collision_period=2), small)
    with pytest.raises(ConfigError, match=r"colloids.virtual_density_ratio = 0: must be in "
                                          r"\(0, 20\]"):
        ColloidSRDIntegrator(SRDIntegrator(dt=0.1), small, virtual_density_ratio=0)


def test_cells_after_the_bounces_equal_a_full_rebinning():
    """The bounce-back re-bins only the shell of particles it may have moved; the cells must
    equal binning every particle afresh for the next collision."""
    from nanorheo.core import _kernels as core_kernels

    sim, col = _system()
    sim.run(30, progress=False)
    srd = sim.operations.integrator.srd
    assert srd._binned_for == sim.timestep  # the fused cells were kept
    full = np.empty_like(srd._cell)
    core_kernels.bin_cells(sim.state.positions, 1.0 / srd.a0, *srd._offsets(sim.timestep),
                           srd.grid.tables, full)
    np.testing.assert_array_equal(srd._cell, full)


@pytest.mark.parametrize("held", [False, True])
def test_virtual_particles_move_with_the_colloids_midpoint_velocity(held):
    """The implicit exchange: the velocity (V, Omega) of every virtual particle of a colloid
    is the mean of the colloid's velocity before and after it takes their impulse, to
    rounding (a held colloid's V does not move); total momentum is conserved either way."""
    sim, col = _system(n_colloids=1, virtual_density_ratio=3.0)
    it = sim.operations.integrator
    sim.run(5, progress=False)
    col.velocities[:] = [[0.3, -0.2, 0.1]]
    col.angular_velocities[:] = [[0.05, 0.2, -0.1]]
    it.held[0] = held
    seen = []
    orig = it.midpoint_exchange

    def spy(data, counts, cells, sums, dp, m):
        before = sums.copy()
        x0 = np.concatenate([col.velocities[0], col.angular_velocities[0]])
        orig(data, counts, cells, sums, dp, m)
        seen.append((before, sums.copy(), dp.copy(), x0, m))

    it.midpoint_exchange = spy
    sim.run(1, progress=False)
    before, after, dp, x0, m = seen[0]
    lever, nv = it._v_lever, after[:, 3]
    assert len(nv) > 30 and np.array_equal(before[:, 3], nv)
    # (V_m - V) + (Omega_m - Omega) x lever = the shift of each slot's velocity
    rows = np.zeros((3 * len(nv), 6))
    for d in range(3):
        rows[d::3, d] = 1.0
    rows[0::3, 4], rows[0::3, 5] = lever[:, 2], -lever[:, 1]
    rows[1::3, 5], rows[1::3, 3] = lever[:, 0], -lever[:, 2]
    rows[2::3, 3], rows[2::3, 4] = lever[:, 1], -lever[:, 0]
    shift = ((after[:, :3] - before[:, :3]) / nv[:, None]).ravel()
    half = np.linalg.lstsq(rows, shift, rcond=None)[0]
    assert np.abs(rows @ half - shift).max() < 1e-12
    gain = np.concatenate([-m * dp.sum(0), -m * np.cross(lever, dp).sum(0)])
    w = np.concatenate([np.full(3, 0.0 if held else 1.0 / col.masses[0]),
                        np.full(3, 1.0 / col.inertia[0])])
    assert np.allclose(half, 0.5 * w * gain, rtol=1e-9, atol=1e-14)
    assert np.abs(half[3:]).max() > 1e-6 and (held or np.abs(half[:3]).max() > 1e-6)


def test_colloids_share_the_fluid_temperature_with_the_implicit_exchange():
    """Equipartition at the default virtual density: four free colloids' translational and
    rotational kT within 6 % of the fluid's (20 000 steps, no thermostat; measured -3 % and
    -1 %, statistical error ~1.2 %, so 6 % is ~3 sigma beyond a 2 % systematic). The
    explicit exchange at the same density runs the rotation 11 % hot (docs/colloids.md)."""
    sim, col = _system(n_colloids=4, virtual_density_ratio=3.0)
    sim.run(500, progress=False)
    trans, rot, fluid = [], [], []
    for _ in range(1000):
        sim.run(20, progress=False)
        trans.append((col.masses[:, None] * col.velocities**2).mean())
        rot.append((col.inertia[:, None] * col.angular_velocities**2).mean())
        fluid.append((sim.state.velocities**2).mean())
    kt_fluid = np.mean(fluid)
    assert abs(np.mean(trans) / kt_fluid - 1) < 0.06, (np.mean(trans), kt_fluid)
    assert abs(np.mean(rot) / kt_fluid - 1) < 0.06, (np.mean(rot), kt_fluid)


def _slip_srda_colloid_kT(thermostat, steps=20_000):
    """Mean translational kT of four free slip colloids in SRD+a at lambda = 0.1 (12^3)."""
    sim, col = _system(n_colloids=4, rule="slip", virtual=False, angular_momentum=True,
                       thermostat=thermostat)
    sim.run(500, progress=False)
    trans = []
    for _ in range(steps // 20):
        sim.run(20, progress=False)
        trans.append((col.masses[:, None] * col.velocities**2).mean())
    return float(np.mean(trans))


def test_slip_colloids_in_srda_take_the_fluid_temperature_with_mbs():
    """Slip colloids exchange energy with SRD+a only through elastic bounces, so they feel the
    fluid's velocity law: with the mbs thermostat (Maxwellian) their kT is within 5 % of kT = 1;
    the rescale thermostat (sub-Gaussian velocities) runs them cold (one colloid, 100 000 steps:
    0.905 +- 0.011 against 1.002 +- 0.011 with mbs; here ~1.2 % statistical error, docs/srd.md)."""
    assert abs(_slip_srda_colloid_kT("mbs") - 1.0) < 0.05
    with pytest.warns(UserWarning, match="srd.thermostat = 'rescale'"):
        assert _slip_srda_colloid_kT("rescale") < 0.95  # the test can fail
