"""Run health: the check framework, and every SRD run reporting (and stopping on) its health."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
from inputs import small_fluid

from nanorheo import cli
from nanorheo.core.errors import SimulationError
from nanorheo.health import (
    FAIL,
    OK,
    WARN,
    Conserved,
    Drift,
    Gauge,
    HealthMonitor,
    HealthStop,
    MeanNear,
)
from nanorheo.io import checkpoint
from nanorheo.io import config as cfg
from nanorheo.io.files import jsonable
from nanorheo.operation import Operation
from nanorheo.run import srd_shear
from nanorheo.srd.lees_edwards import ProfileThermostat


class _Series:
    """A quantity that returns the next value of a list each time it is sampled."""

    def __init__(self, values):
        self.values, self.k = list(values), 0

    def __call__(self, sim):
        self.k += 1
        return self.values[self.k - 1]


def _run(monitor, n, start=0):
    sim = SimpleNamespace(timestep=start, wall_time=1.0)
    for t in range(start + 1, start + n + 1):
        sim.timestep = t
        monitor.act(sim, t)
    return sim


def test_mean_near_ok_within_noise_warns_beyond_and_stops_far_off():
    rng = np.random.default_rng(1)
    noisy = 1.0 + 0.01 * rng.standard_normal(200)
    ok = MeanNear("t", "", _Series(noisy), 1.0, 0.02, 0.5)
    warm = MeanNear("t", "", _Series(noisy + 0.05), 1.0, 0.02, 0.5)
    lines = []
    _run(HealthMonitor([ok], on_warning=lines.append), 200)
    _run(HealthMonitor([warm], on_warning=lines.append), 200)
    assert ok.status == OK and ok.measured < 0.01
    assert warm.status == WARN and warm.measured == pytest.approx(0.05, abs=0.005)
    # the bound carries 4 standard errors of the mean: 0.01 / sqrt(200) each
    assert warm.bounds()[0] == pytest.approx(0.02 + 4 * 0.01 / math.sqrt(200), rel=0.2)
    assert len(lines) == 1 and lines[0].startswith("WARNING: t 0.05")  # once, not per sample
    runaway = MeanNear("kT", "temperature", _Series(np.linspace(1.0, 3.0, 200)), 1.0, 0.02,
                       0.5)
    with pytest.raises(HealthStop, match=r"health check 'kT' failed at step \d+: "):
        _run(HealthMonitor([runaway]), 200)
    assert runaway.status == FAIL


def test_mean_near_counts_only_the_production():
    """Samples up to ``start`` (equilibration) do not enter the mean."""
    values = [5.0] * 10 + [1.0] * 50
    check = MeanNear("t", "", _Series(values), 1.0, 0.02, 10.0, start=10)
    _run(HealthMonitor([check]), 60)
    assert check.measured == 0.0 and check.status == OK


def test_drift_sees_a_slow_ramp_inside_the_mean_bound():
    """A 3 % ramp over the run: its mean is within 2 % of the target, its drift is not."""
    ramp = 0.985 + 0.03 * np.linspace(0, 1, 400)
    mean = MeanNear("t", "", _Series(ramp), 1.0, 0.02, 0.5)
    drift = Drift(mean, 0.02, 0.5)
    _run(HealthMonitor([mean, drift]), 400)
    assert mean.status == OK
    assert drift.status == WARN and drift.measured == pytest.approx(0.03, rel=0.02)


def test_conserved_and_gauge():
    p = Conserved("p", "", _Series([1.0, 1.0 + 1e-12] + [1.0 + 1e-3] * 2), lambda sim: 1.0, 1e-8,
                  1e-2)
    g = Gauge("g", "", _Series([(0.0, ""), (2.0, "two")] + [(1.0, "one")] * 2), 1.5, 3.0)
    m = HealthMonitor([p, g])
    _run(m, 2)
    assert p.status == OK and g.status == WARN
    _run(m, 2, start=2)
    assert p.status == WARN and p.measured == pytest.approx(1e-3)
    assert g.measured == 1.0 and g.worst == 2.0 and g.status == OK
    assert m.status == WARN


def test_monitor_state_round_trip():
    """A monitor restored from its state_dict reports what the original reports."""
    values = list(1.0 + 0.01 * np.sin(np.arange(100)))

    def build():
        mean = MeanNear("t", "", _Series(values), 1.0, 0.02, 0.5, start=5)
        return HealthMonitor([mean, Drift(mean, 0.02, 0.5)])

    straight, first = build(), build()
    _run(straight, 100)
    _run(first, 40)
    second = build()
    second.load_state_dict(first.state_dict())
    second.checks[0].quantity.k = 40
    _run(second, 60, start=40)
    assert [c.to_dict() for c in second.checks] == [c.to_dict() for c in straight.checks]


TINY = small_fluid(seed=3, equilibration_steps=200, production_steps=800, blocks=4,
                   log_every=100, trajectory_every=0)


def test_healthy_srd_run_reports_every_check_ok(tmp_path):
    res = srd_shear.run(cfg.parse(TINY), tmp_path, progress=False)
    h = res["health"]
    assert res["status"] == "complete" and h["status"] == OK
    names = {c["name"] for c in h["checks"]}
    assert names == {"finite", "solvent-temperature", "solvent-temperature-drift",
                     "lost-particles", "momentum", "energy"}
    for c in h["checks"]:
        assert set(c) >= {"name", "measured", "warn", "stop", "status"} and c["status"] == OK
    energy = next(c for c in h["checks"] if c["name"] == "energy")
    assert energy["measured"] < 1e-12  # SRD collisions and swaps keep the energy to rounding
    on_disk = json.loads((tmp_path / "results.json").read_text())
    assert on_disk["health"]["checks"] == jsonable(h["checks"])  # no stop bound: null
    assert "started" in (tmp_path / "run.log").read_text()


def _lees_edwards(rate, steps, **run):
    return cfg.parse({"seed": 2, "system": {"cells": [6, 6, 12]},
                      "srd": {"mean_free_path": 1.0, "alpha": 130.0},
                      "shear": {"method": "lees-edwards", "shear_rate": rate, "slabs": 12},
                      "run": {"equilibration_steps": 200, "production_steps": steps,
                              "blocks": 4, "log_every": 100, "trajectory_every": 0, **run}})


def _without_thermostat(monkeypatch):
    build = srd_shear.build

    def build_without(*args, **kwargs):
        job = build(*args, **kwargs)
        ops = job.sim.operations
        ops.updaters = [u for u in ops.updaters if not isinstance(u, ProfileThermostat)]
        return job

    monkeypatch.setattr(srd_shear, "build", build_without)


def test_lees_edwards_run_holds_its_temperature_and_energy_budget():
    """The thermostat left out of the input: the profile thermostat; kT held, and the heat it
    takes out equals the shear's work eta gamma_dot^2 V t within eta's error."""
    config = _lees_edwards(0.05, 2000)
    assert config.srd.thermostat == "profile"
    res = srd_shear.run(config, None, progress=False)
    checks = {c["name"]: c for c in res["health"]["checks"]}
    assert res["health"]["status"] == OK, res["health"]
    assert checks["solvent-temperature"]["measured"] < 0.002
    assert checks["energy-budget"]["measured"] < checks["energy-budget"]["warn"]


def test_forced_drift_is_flagged_in_results_and_summary(monkeypatch, capsys):
    """Lees–Edwards shear with the thermostat taken away (the input refuses it, Python can
    force it): the fluid heats, and results.json and the printed summary say so. (The energy
    budget, which counts the kinetic energy's rise, still closes.)"""
    _without_thermostat(monkeypatch)
    res = srd_shear.run(_lees_edwards(0.02, 1000), None, progress=False)
    checks = {c["name"]: c for c in res["health"]["checks"]}
    assert res["status"] == "warning" and res["health"]["status"] == WARN
    for name in ("solvent-temperature", "solvent-temperature-drift"):
        assert checks[name]["status"] == WARN, checks[name]
    from nanorheo.cli.run import summary

    summary(res)
    out = capsys.readouterr()
    assert "status warning;" in out.out and "health warn: " in out.out
    assert "WARNING: solvent-temperature " in out.out
    assert "WARNING: solvent-temperature " in out.err  # as it happened, on the progress line


def test_runaway_temperature_stops_the_run_and_keeps_the_checkpoint(monkeypatch, tmp_path):
    _without_thermostat(monkeypatch)
    with pytest.raises(SimulationError, match=r"health check 'solvent-temperature-drift' "
                       r"failed at step 700: .*; the last checkpoint \(step 500\) is kept"):
        srd_shear.run(_lees_edwards(0.05, 2000, checkpoint_every=500), tmp_path,
                      progress=False)
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["status"] == "stopped" and res["health"]["status"] == FAIL
    with np.load(tmp_path / "checkpoint.npz") as ck:
        assert int(ck["timestep"]) == 500
    assert "stopped" in (tmp_path / "run.log").read_text()


class _Poison(Operation):
    """At step ``at``: NaN into one SRD velocity, or a kick to one colloid."""

    name = "poison"

    def __init__(self, at, colloid=None):
        super().__init__(1)
        self.at, self.colloid = at, colloid

    def act(self, sim, timestep):
        if timestep != self.at:
            return
        if self.colloid is None:
            i = int(np.flatnonzero(sim.state.ids == 0)[0])
            sim.state.velocities[i, 2] = np.nan
        else:
            sim.operations.integrator.colloids.velocities[self.colloid] = 1e3


def _poisoned(monkeypatch, **kw):
    build = srd_shear.build

    def build_poisoned(*args, **kwargs):
        job = build(*args, **kwargs)
        job.sim.operations.updaters.append(_Poison(**kw))
        return job

    monkeypatch.setattr(srd_shear, "build", build_poisoned)
    return build


def test_nan_stops_with_step_and_particle_id(monkeypatch, tmp_path):
    _poisoned(monkeypatch, at=130)  # spreads to its cell's particles at the next collision
    config = cfg.parse({**TINY, "run": {**TINY["run"], "health_every": 20,
                                        "checkpoint_every": 100}})
    with pytest.raises(SimulationError) as err:
        srd_shear.run(config, tmp_path, progress=False)
    msg = str(err.value)
    assert msg.startswith("health check 'finite' failed at step 140: ")
    assert "velocity of SRD particle id 0 (the lowest id)" in msg and "\n" not in msg
    with np.load(tmp_path / "checkpoint.npz") as ck:
        assert int(ck["timestep"]) == 100


SUSPENSION = {"seed": 5, "system": {"cells": [12, 12, 12]},
              "colloids": {"volume_fraction": 0.1}, "shear": {"method": "none"},
              "run": {"equilibration_steps": 0, "production_steps": 400, "blocks": 2,
                      "health_every": 20, "checkpoint_every": 100, "trajectory_every": 0}}


def test_blown_up_colloid_stops_with_its_id_and_a_usable_checkpoint(monkeypatch, tmp_path):
    """A colloid kicked across its radius in one step stops the run before the solvent meets
    it; the last checkpoint resumes to the state of a run that was never kicked."""
    build = _poisoned(monkeypatch, at=119, colloid=3)
    config = cfg.parse(SUSPENSION)
    with pytest.raises(SimulationError, match=r"^step 119: colloid \d+ moved \S+ in one SRD "
                       r"step, more than its radius 2 .*the last checkpoint \(step 100\)"):
        srd_shear.run(config, tmp_path, progress=False)
    monkeypatch.setattr(srd_shear, "build", build)
    straight = build(config)
    straight.sim.run(150, progress=False)  # kicked at 119
    resumed = build(config)
    checkpoint.load(tmp_path / "checkpoint.npz", resumed.sim, srd_shear.fingerprint(config))
    resumed.sim.run(50, progress=False)
    assert srd_shear.state_hash(resumed) == srd_shear.state_hash(straight)


def test_suspension_run_reports_colloid_checks():
    res = srd_shear.run(cfg.parse(SUSPENSION), None, progress=False)
    checks = {c["name"]: c for c in res["health"]["checks"]}
    assert {"colloid-temperature", "colloid-rotational-temperature", "push-outs",
            "colloid-pair-energy", "momentum"} <= set(checks)
    assert checks["momentum"]["measured"] < 1e-10  # colloids + solvent: exact to rounding
    assert res["health"]["status"] == OK, [c for c in checks.values() if c["status"] != OK]


def test_cli_exit_code_of_a_stopped_run(tmp_path, capsys):
    """An MD blow-up at the first step: one line on stderr, exit code 3."""
    import tomli_w

    d = {**SUSPENSION, "colloids": {"volume_fraction": 0.3, "epsilon": 1e4, "md_steps": 1,
                                    "range": 2.0}, "srd": {"mean_free_path": 2.0}}
    path = tmp_path / "blowup.toml"
    path.write_text(tomli_w.dumps(d))
    assert cli.main(["run", str(path), "--out", str(tmp_path / "out"), "--quiet"]) == 3
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("nanorheo: stopped: step 0: colloid ")
    assert "moved" in err[-1] and "more than its radius" in err[-1]


@pytest.mark.parametrize("broken", [False, True])
def test_particle_summary_matches_its_naive_twin(broken):
    import naive

    from nanorheo.analysis._kernels import particle_summary

    rng = np.random.default_rng(3)
    n, L = 2000, np.array([4.0, 5.0, 6.0])
    x, v = rng.random((n, 3)) * L, rng.normal(size=(n, 3))
    ids = rng.permutation(n).astype(np.int64)
    x[5, 0], x[7, 2] = -0.1, 6.5
    if broken:
        v[9, 1], x[11, 2], v[13] = np.nan, np.inf, np.nan
    means = np.zeros((6, 3))
    got = particle_summary(x, v, ids, L, 6, means)
    want = naive.particle_summary(x, v, ids, L, 6)
    assert got[0] == pytest.approx(want[0], rel=1e-12) and got[1] == want[1]
    np.testing.assert_allclose(got[2], want[2], rtol=1e-12, atol=1e-12)
    assert got[3] == pytest.approx(want[3], rel=1e-12)
    assert got[4:] == want[4:8]
    np.testing.assert_allclose(means, want[8], rtol=1e-12, atol=1e-14)
