"""Integration methods (NVE, Langevin, BAOAB, Nosé–Hoover chains), thermo, tail corrections
and the core-overlap stop of the particle engine, on small LJ systems and free particles."""

import math

import numpy as np
import pytest

from nanorheo import Box, Simulation, Species, State, force, md, nlist
from nanorheo.core import filter
from nanorheo.core.errors import ConfigError, SimulationError
from nanorheo.force import formulas
from nanorheo.io import checkpoint
from nanorheo.md.build import fcc, lj_liquid, thermal_velocities
from nanorheo.md.thermo import kinetic_tensor, thermo

LJ_PAIR = ("lj", "lj")


def _lj(r_cut=2.5, tail=False, buffer=0.3):
    lj = force.LJ(nlist.Cell(buffer=buffer), default_r_cut=r_cut, tail=tail)
    lj.params[LJ_PAIR] = dict(epsilon=1.0, sigma=1.0)
    return lj


def _lj_sim(method, kT=1.0, dt=0.005, cells=(4, 4, 4), density=0.8442, seed=1, tail=False,
            threads=None, bind=True):
    st = lj_liquid(density, cells, kT, seed=seed)
    integ = md.Integrator(dt, methods=[method], forces=[_lj(tail=tail)], virial_tensor=True)
    sim = Simulation(st, seed=seed, threads=threads)
    sim.operations.integrator = integ
    if bind:
        sim.run(0)
    return sim, integ


def _energy_series(sim, integ, blocks, steps):
    out = []
    for _ in range(blocks):
        sim.run(steps, progress=False)
        out.append(thermo(sim.state, integ))
    return out


def test_fcc_lattice_and_thermal_velocities():
    box, x = fcc(0.8442, (3, 4, 5))
    assert len(x) == 4 * 60 and box.volume == pytest.approx(len(x) / 0.8442, rel=1e-12)
    r = np.sqrt((box.nearest_image(x[1:] - x[0]) ** 2).sum(axis=1)).min()
    assert r == pytest.approx((4 / 0.8442) ** (1 / 3) / math.sqrt(2), rel=1e-12)
    m = np.linspace(1.0, 3.0, len(x))
    v = thermal_velocities(m, 1.7, seed=2)
    assert np.abs((m[:, None] * v).sum(axis=0)).max() < 1e-12
    assert (m[:, None] * v**2).sum() == pytest.approx((3 * len(x) - 3) * 1.7, rel=1e-12)


def test_nve_conserves_energy_to_order_dt2_and_momentum_to_rounding():
    """NVE of a melted LJ liquid (256 atoms, rc 2.5, shifted) over 10 tau: the energy's
    fluctuation stays below 2e-4 eps per particle at dt = 0.005 and shrinks as dt^2 (the
    measured order from dt and dt/2 lies in 1.6..3; 2.3 measured), the momentum stays zero
    to rounding."""
    spread = []
    for dt in (0.005, 0.0025):
        sim, integ = _lj_sim(md.methods.NVE(), kT=1.44, dt=dt)
        sim.run(int(0.5 / dt), progress=False)  # leave the lattice
        e0 = thermo(sim.state, integ)["conserved"]
        series = _energy_series(sim, integ, 40, int(0.25 / dt))
        spread.append(np.std([s["conserved"] - e0 for s in series]) / sim.state.N)
        assert np.abs(sim.state.momentum()).max() < 1e-11
    assert spread[0] < 2e-4
    assert 1.6 < math.log2(spread[0] / spread[1]) < 3.0


def test_nose_hoover_holds_temperature_and_conserves_its_energy():
    """NVT (chain of 3, tau 0.5) of the LJ liquid from its lattice at kT 1.44 to 0.722 over 10
    tau: kinetic + potential energy changes by 0.3 eps per particle, kinetic + potential + the
    chain's energy stays within 6e-4 eps per particle (NVE's own fluctuation at this dt is
    1-3e-4); the mean temperature of the last 5 tau within 3 % of the target (about 3 standard
    errors), the momentum zero."""
    method = md.methods.NoseHoover(kT=0.722, tau=0.5)
    sim, integ = _lj_sim(method, kT=1.44)
    t0 = thermo(sim.state, integ)
    series = _energy_series(sim, integ, 40, 50)
    hamiltonian = [s["kinetic_energy"] + s["potential_energy"] for s in series]
    n = sim.state.N
    h0 = t0["kinetic_energy"] + t0["potential_energy"]
    assert max(abs(h - h0) for h in hamiltonian) > 0.2 * n
    assert max(abs(s["conserved"] - t0["conserved"]) for s in series) < 6e-4 * n
    temps = np.array([s["temperature"] for s in series[20:]])
    assert temps.mean() == pytest.approx(0.722, rel=0.03)
    assert np.abs(sim.state.momentum()).max() < 1e-11
    assert method.dof == 3 * n - 3


def test_npt_conserves_its_energy_to_order_dt2_and_holds_pressure_and_temperature():
    """MTK NPT of the LJ liquid (256 atoms from rho 0.8, kT 1, P 1, tau 0.5, tau_p 2): kinetic
    + potential + chains + barostat + P V stays within 3e-3 eps per particle over 10 tau at
    dt = 0.005 and its spread shrinks as dt^2 (order 1.5..3; 1.9 measured); the box moves; mean
    temperature within 3 % and mean pressure within 0.3 (about 5 block errors) of the bath."""
    spread = []
    for dt in (0.005, 0.0025):
        method = md.methods.NPT(kT=1.0, pressure=1.0, tau=0.5, tau_p=2.0)
        sim, integ = _lj_sim(method, cells=(4, 4, 4), density=0.8, dt=dt)
        v0 = sim.state.box.volume
        t0 = thermo(sim.state, integ)
        series = _energy_series(sim, integ, 20, int(0.5 / dt))
        dev = np.array([s["conserved"] - t0["conserved"] for s in series]) / sim.state.N
        spread.append(dev.std())
        assert np.abs(dev).max() < 3e-3 * (dt / 0.005) ** 2
        assert abs(sim.state.box.volume / v0 - 1) > 0.01
        if dt == 0.005:
            late = _energy_series(sim, integ, 40, 100)
            assert np.mean([s["temperature"] for s in late]) == pytest.approx(1.0, rel=0.03)
            assert np.mean([s["pressure"] for s in late]) == pytest.approx(1.0, abs=0.3)
    assert 1.5 < math.log2(spread[0] / spread[1]) < 3.0


def _free_particles(n=20000, kT=0.0):
    box = Box(30.0, 30.0, 30.0)
    x = np.random.default_rng(0).random((n, 3)) * 30.0
    v = thermal_velocities(np.ones(n), kT, seed=1) if kT > 0 else np.zeros((n, 3))
    return State(box, x, v, species=[Species("gas", mass=2.0)])


@pytest.mark.parametrize("cls", [md.methods.Langevin, md.methods.BAOAB])
def test_langevin_methods_thermalise_free_particles_at_the_damping_rate(cls):
    """Free particles of mass 2 under a bath of kT 1.5, damp 0.5: from rest the kinetic
    temperature reaches kT (1 - exp(-2 t / damp)) and the velocities decorrelate as
    exp(-t / damp); 20 000 particles give a relative error of about 0.6 %, so 2.5 % is > 4
    error bars (and covers BAOAB's exactness and fix langevin's O(dt/damp) bias)."""
    st = _free_particles()
    sim = Simulation(st, seed=3)
    sim.operations.integrator = md.Integrator(0.01, methods=[cls(kT=1.5, damp=0.5)])
    sim.run(25, progress=False)  # t = damp / 2
    t = 0.25
    assert st.translational_temperature() == pytest.approx(1.5 * (1 - math.exp(-2 * t / 0.5)),
                                                           rel=0.025)
    sim.run(275, progress=False)  # t = 3: equilibrium
    assert st.translational_temperature() == pytest.approx(1.5, rel=0.025)
    v0 = st.velocities.copy()
    sim.run(50, progress=False)  # one damping time
    corr = (v0 * st.velocities).sum() / (v0 * v0).sum()
    assert corr == pytest.approx(math.exp(-1.0), abs=0.02)


def test_langevin_on_a_filter_leaves_the_others_alone():
    st = _free_particles(n=100, kT=1.0)
    st.species = [st.species[0], Species("held", mass=2.0)]
    st.typeid[:50] = 1
    v_held = st.velocities[:50].copy()
    x_held = st.positions[:50].copy()
    sim = Simulation(st, seed=3)
    sim.operations.integrator = md.Integrator(
        0.01, methods=[md.methods.Langevin(kT=1.0, damp=0.1, filter=filter.Type("gas"))])
    sim.run(10, progress=False)
    assert np.array_equal(st.velocities[:50], v_held) and np.array_equal(st.positions[:50],
                                                                          x_held)
    assert not np.array_equal(st.velocities[50:], _free_particles(n=100, kT=1.0).velocities[50:])


@pytest.mark.parametrize("cls", [md.methods.Langevin, md.methods.BAOAB,
                                 md.methods.NoseHoover, md.methods.NPT])
def test_thermostatted_runs_are_bit_identical_for_threads_and_restart(cls, tmp_path):
    """Langevin, BAOAB, Nosé–Hoover and NPT on the LJ liquid: 1 and 2 threads give the same
    bits, and 40 steps equal 20 + (a checkpoint loaded into a new simulation) + 20 (NPT: the
    box too)."""
    kw = {md.methods.NoseHoover: dict(kT=1.0, tau=0.5),
          md.methods.NPT: dict(kT=1.0, pressure=2.0, tau=0.5, tau_p=0.5)}.get(
              cls, dict(kT=1.0, damp=0.5))

    def run(threads, split):
        sim, _ = _lj_sim(cls(**kw), threads=threads, cells=(3, 3, 3))
        if not split:
            sim.run(40, progress=False)
            return sim.state
        sim.run(20, progress=False)
        checkpoint.save(tmp_path / "restart.npz", sim)
        sim2, _ = _lj_sim(cls(**kw), threads=threads, cells=(3, 3, 3), seed=9, bind=False)
        checkpoint.load(tmp_path / "restart.npz", sim2)
        sim2.run(20, progress=False)
        return sim2.state

    a, b, c = run(1, False), run(2, False), run(2, True)
    for s in (b, c):
        assert np.array_equal(a.positions, s.positions)
        assert np.array_equal(a.velocities, s.velocities)
        assert a.box.lengths.tolist() == s.box.lengths.tolist()


def test_tail_corrections_are_the_textbook_formulas():
    """U_tail / N = (8/3) pi rho [x^9/3 - x^3] and P_tail = (16/3) pi rho^2 [2 x^9/3 - x^3],
    x = sigma / rc (Allen & Tildesley, eqs. 2.144-2.145); the same with the particles split into
    two identical types."""
    st = lj_liquid(0.8, (3, 3, 3), 1.0)
    rho, x = 0.8, 1.0 / 2.5
    u, p = _lj(tail=True).tail_correction(st.typeid, st.species, st.box.volume)
    assert u / st.N == pytest.approx(8 / 3 * math.pi * rho * (x**9 / 3 - x**3), rel=1e-12)
    assert p == pytest.approx(16 / 3 * math.pi * rho**2 * (2 * x**9 / 3 - x**3), rel=1e-12)
    two = _lj(tail=True)
    for pair in [("a", "a"), ("a", "b"), ("b", "b")]:
        two.params[pair] = dict(epsilon=1.0, sigma=1.0)
    typeid = np.arange(st.N, dtype=np.int32) % 2
    u2, p2 = two.tail_correction(typeid, [Species("a"), Species("b")], st.box.volume)
    assert (u2, p2) == pytest.approx((u, p), rel=1e-12)
    assert formulas.lj_tail(1.0, 1.0, 2.5)[0] == pytest.approx(
        4 * (x**9 / 9 - x**3 / 3), rel=1e-14)


def test_thermo_adds_tails_and_the_kinetic_tensor():
    sim, integ = _lj_sim(md.methods.NVE(), cells=(3, 3, 3), tail=True)
    st = sim.state
    th = thermo(st, integ)
    u_tail, p_tail = integ.force_list[0].tail_correction(st.typeid, st.species, st.box.volume)
    kin = kinetic_tensor(st)
    assert th["potential_energy"] == pytest.approx(integ.potential_energy + u_tail, rel=1e-14)
    assert th["p_xx"] == pytest.approx((kin[0] + integ.virial[0]) / st.box.volume + p_tail)
    assert th["p_xz"] == pytest.approx((kin[4] + integ.virial[4]) / st.box.volume)
    assert th["temperature"] == pytest.approx(1.0, rel=1e-12)  # as created: 3N - 3 dof


def test_pairs_inside_their_core_stop_the_run_naming_both_ids():
    a = 2.5
    box = Box(20.0, 20.0, 20.0)
    st = State(box, [[5.0, 5.0, 5.0], [5.0 + a + 0.9, 5.0, 5.0], [12.0, 12.0, 12.0]],
               np.zeros((3, 3)), species=[Species("np", mass=50.0, radius=a), Species("lj")],
               typeid=[0, 1, 1])
    col = force.Colloid(nlist.Cell(buffer=0.3))
    col.params[("np", "lj")] = dict(A=100.0, sigma=1.0)
    col.r_cut[("np", "lj")] = a + 4.0
    col.params[("lj", "lj")] = dict(A=144.0, sigma=1.0)
    col.r_cut[("lj", "lj")] = 3.0
    st.velocities[1, 0] = -40.0  # the solvent atom runs into the nanoparticle
    sim = Simulation(st, seed=1)
    sim.operations.integrator = md.Integrator(0.005, methods=[md.methods.NVE()], forces=[col])
    with pytest.raises(SimulationError, match=r"step \d+: particles 0 and 1 inside their core"):
        sim.run(200, progress=False)


def _npt_without_virial():
    st = lj_liquid(0.8, (3, 3, 3), 1.0)
    sim = Simulation(st, seed=1)
    sim.operations.integrator = md.Integrator(
        0.005, methods=[md.methods.NPT(kT=1.0, pressure=0.1, tau=1.0, tau_p=1.0)],
        forces=[_lj()])
    sim.run(0)


@pytest.mark.parametrize("make,message", [
    (lambda: md.methods.Langevin(kT=0.0, damp=1.0), "langevin.kT = 0.0: must be > 0"),
    (lambda: md.methods.BAOAB(kT=1.0, damp=-1.0), "baoab.damp = -1.0: must be > 0"),
    (lambda: md.methods.NoseHoover(kT=1.0, tau=0.0), "nose_hoover.tau = 0.0: must be > 0"),
    (lambda: md.methods.NoseHoover(kT=1.0, tau=1.0, chain=0), "nose_hoover.chain = 0"),
    (lambda: md.methods.NPT(kT=1.0, pressure=0.1, tau=1.0, tau_p=0.0), "npt.tau_p = 0.0"),
    (lambda: _npt_without_virial(), r"needs md.Integrator\(virial_tensor=True\)"),
    (lambda: force.Colloid(nlist.Cell(), tail=True), "colloid.tail = True: is available for"),
])
def test_method_and_force_input_errors(make, message):
    with pytest.raises(ConfigError, match=message):
        make()
