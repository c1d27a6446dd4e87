"""End-to-end: `nanorheo run` outputs, resume after interruption, CLI errors."""

import csv
import json

import gsd.hoomd
import numpy as np
import pytest
from inputs import small_fluid_toml

from nanorheo import cli
from nanorheo.io import checkpoint
from nanorheo.io import config as cfg
from nanorheo.operation import Operation
from nanorheo.run import srd_shear

TINY = small_fluid_toml(seed=3, equilibration_steps=200, production_steps=800, blocks=4,
                        log_every=100, trajectory_every=250, trajectory_max_particles=100)


@pytest.fixture
def tiny(tmp_path):
    p = tmp_path / "tiny.toml"
    p.write_text(TINY)
    return p


def test_run_writes_all_outputs(tiny, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", str(tiny), "--out", str(out), "--quiet"]) == 0
    res = json.loads((out / "results.json").read_text())
    assert res["status"] == "complete"
    assert res["steps"] == 1000 and res["seed"] == 3 and res["threads"] >= 1
    assert res["inputs"]["system"]["cells"] == [6, 6, 12]
    assert res["nanorheo_version"] and res["wall_s"] > 0
    for key in ("viscosity", "shear_rate", "momentum_flux", "viscosity_over_theory"):
        q = res["measured"][key]
        assert set(q) == {"value", "stderr", "units"} and q["stderr"] > 0
    # the tiny run is short but must still be within 5 sigma + 10 % of theory
    r = res["measured"]["viscosity_over_theory"]
    assert abs(r["value"] - 1) < 5 * r["stderr"] + 0.1
    rows = list(csv.DictReader((out / "log.csv").open()))
    assert [int(r["step"]) for r in rows] == list(range(100, 1001, 100))
    assert all(abs(float(r["px"])) < 1e-9 for r in rows)  # swaps and collisions conserve P
    prof = np.loadtxt(out / "profile.csv", delimiter=",", skiprows=1)
    assert prof.shape == (12, 3)
    assert (out / "profile.png").stat().st_size > 1000
    with gsd.hoomd.open(out / "trajectory.gsd") as traj:
        assert [f.configuration.step for f in traj] == [250, 500, 750, 1000]
        assert traj[0].particles.N == 100
    assert "viscosity eta =" in capsys.readouterr().out


class _Interrupt(Operation):
    name = "interrupt"

    def __init__(self, at):
        super().__init__(at)
        self.at = at

    def act(self, sim, timestep):
        raise KeyboardInterrupt


def test_interrupt_then_resume_is_bit_identical(tiny, tmp_path, monkeypatch):
    config = cfg.load(tiny)
    straight = srd_shear.run(config, tmp_path / "straight", progress=False)

    build = srd_shear.build

    def build_with_interrupt(*args, **kwargs):
        job = build(*args, **kwargs)
        job.sim.operations.writers.append(_Interrupt(610))
        return job

    monkeypatch.setattr(srd_shear, "build", build_with_interrupt)
    out = tmp_path / "resumed"
    with pytest.raises(KeyboardInterrupt):
        srd_shear.run(config, out, progress=False)
    partial = json.loads((out / "results.json").read_text())
    assert partial["status"] == "interrupted" and partial["steps"] == 610
    with np.load(out / "checkpoint.npz") as ck:
        assert int(ck["timestep"]) == 610
    monkeypatch.setattr(srd_shear, "build", build)
    resumed = srd_shear.run(config, out, progress=False)
    assert resumed["steps"] == 1000
    assert resumed["measured"]["viscosity"] == straight["measured"]["viscosity"]
    assert resumed["final_state"]["hash"] == straight["final_state"]["hash"]
    assert [c["measured"] for c in resumed["health"]["checks"]] == \
        [c["measured"] for c in straight["health"]["checks"]]
    rows = list(csv.DictReader((out / "log.csv").open()))
    assert [int(r["step"]) for r in rows] == list(range(100, 1001, 100))  # no duplicates
    assert [r["kinetic_energy"] for r in rows] == [
        r["kinetic_energy"] for r in csv.DictReader((tmp_path / "straight" / "log.csv").open())]
    with gsd.hoomd.open(out / "trajectory.gsd") as traj:
        assert [f.configuration.step for f in traj] == [250, 500, 750, 1000]


def test_checkpoint_of_other_config_is_refused(tiny, tmp_path):
    config = cfg.load(tiny)
    srd_shear.run(config, tmp_path, progress=False)
    other = cfg.parse({**config.model_dump(mode="json"), "seed": 4})
    with pytest.raises(cfg.ConfigError, match="holds a run of a different input"):
        srd_shear.run(other, tmp_path, progress=False)
    assert srd_shear.run(other, tmp_path, progress=False, fresh=True)["seed"] == 4


def test_checkpoint_write_is_atomic(tiny, tmp_path, monkeypatch):
    job = srd_shear.build(cfg.load(tiny))
    job.sim.run(10, progress=False)
    path = tmp_path / "ck.npz"
    checkpoint.save(path, job.sim)
    before = path.read_bytes()

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr("nanorheo.io.files.os.replace", boom)
    job.sim.run(10, progress=False)
    with pytest.raises(OSError):
        checkpoint.save(path, job.sim)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ck.npz", "tiny.toml"]  # no temp file


def test_cli_errors_are_one_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text("[srd]\nalpha = 500\n")
    assert cli.main(["run", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1] == "nanorheo: error: srd.alpha = 500: must be in (0, 180]"
    bad.write_text("[srd\n")
    assert cli.main(["run", str(bad)]) == 2
    assert "line 1" in capsys.readouterr().err


SUSPENSION = """
seed = 2
[system]
cells = [10, 10, 12]
[shear]
slabs = 12
swap_period = 6
[colloids]
volume_fraction = 0.15
radius = 2.0
[run]
equilibration_steps = 100
production_steps = 400
blocks = 2
log_every = 100
trajectory_every = 250
trajectory_max_particles = 50
"""


def test_suspension_run_outputs(tmp_path, capsys):
    """A colloid suspension run: relative viscosity with its references, colloids in the
    trajectory, total momentum (solvent + colloids) conserved in the log."""
    p = tmp_path / "susp.toml"
    p.write_text(SUSPENSION)
    out = tmp_path / "out"
    assert cli.main(["run", str(p), "--out", str(out), "--quiet"]) == 0
    res = json.loads((out / "results.json").read_text())
    rel, sus = res["measured"]["relative_viscosity"], res["suspension"]
    assert rel["value"] == pytest.approx(res["measured"]["viscosity"]["value"] / 2.4959,
                                         rel=1e-4)
    assert sus["colloids"] == 5 and sus["phi"] == pytest.approx(5 * 4 / 3 * np.pi * 8 / 1200)
    assert sus["einstein_batchelor"] == pytest.approx(1 + 2.5 * sus["phi"] + 6.2 * sus["phi"]**2)
    assert "viscosity_over_theory" not in res["measured"]
    # the pair forces' part of eta: the same blocks, so its ratio to eta is the share
    pair, share = res["measured"]["pair_viscosity"], res["measured"]["pair_share"]
    assert sus["pair_relative_viscosity"]["value"] == pytest.approx(pair["value"] / 2.4959,
                                                                    rel=1e-4)
    assert share["value"] == pytest.approx(pair["value"] / res["measured"]["viscosity"]["value"],
                                           rel=1e-9)
    rows = list(csv.DictReader((out / "log.csv").open()))
    assert all(abs(float(r[k])) < 1e-9 for r in rows for k in ("px", "py", "pz"))
    assert all(float(r["colloid_kT"]) > 0 for r in rows)
    with gsd.hoomd.open(out / "trajectory.gsd") as traj:
        f = traj[0]
        assert f.particles.types == ["srd", "colloid"] and f.particles.N == 5 + 50
        assert (f.particles.typeid[:5] == 1).all() and (f.particles.typeid[5:] == 0).all()
        np.testing.assert_allclose(f.particles.diameter[:5], 4.0)
        assert np.abs(f.particles.position).max() <= 6.0  # centred box [-L/2, L/2)
    printed = capsys.readouterr().out
    assert "relative viscosity eta/eta_s = " in printed
    assert "of which the colloids' pair forces: " in printed


def test_theory_cli_json(capsys):
    assert cli.main(["theory", "srd", "--M", "5", "--alpha", "90", "--dt", "0.1", "--json"]) == 0
    t = json.loads(capsys.readouterr().out)
    assert t["rule"] == "random-axis" and t["eta"] == pytest.approx(2.4959, abs=1e-4)
    assert cli.main(["theory", "srd", "--dt", "0.6", "--rule", "lammps"]) == 0
    assert "lammps" in capsys.readouterr().out
    # SRD+a: its own (Monte Carlo) theory, lower collisional viscosity than the plain rule
    assert cli.main(["theory", "srd", "--dt", "0.1", "--angular-momentum", "--json"]) == 0
    a = json.loads(capsys.readouterr().out)
    assert a["angular_momentum"] and a["eta_col"] == pytest.approx(0.40 * t["eta_col"], rel=0.03)


def test_print_config_roundtrip(tmp_path, capsys):
    assert cli.main(["run", "--print-config"]) == 0
    text = capsys.readouterr().out
    p = tmp_path / "default.toml"
    p.write_text(text)
    assert cfg.load(p) == cfg.default()


def test_bench_rejects_bad_arguments(capsys):
    assert cli.main(["bench", "srd", "--steps", "0", "--no-lammps"]) == 2
    assert "--steps = 0: must be an integer >= 1" in capsys.readouterr().err
    assert cli.main(["bench", "srd-colloid", "--repeats", "0", "--no-lammps"]) == 2
    assert "--repeats = 0: must be an integer >= 1" in capsys.readouterr().err


def test_bench_srd_small_json(capsys):
    assert cli.main(["bench", "srd", "--cells", "6", "--steps", "5", "--repeats", "1",
                     "--no-lammps", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["particles"] == 5 * 216 and res["steps"] == 5
    assert res["particle_steps_per_s"] > 0 and res["bytes_per_particle"] >= 0


def test_bench_with_fewer_threads_than_the_pool_relaunches(capfd):
    """--threads below numba's pool size runs the benchmark in a child with that pool."""
    import numba

    threads = 1
    assert cli.main(["bench", "srd", "--cells", "4", "--steps", "2", "--repeats", "1",
                     "--no-lammps", "--json", "--threads", str(threads)]) == 0
    res = json.loads(capfd.readouterr().out)
    assert res["threads"] == threads and res["particles"] == 5 * 64
    assert numba.config.NUMBA_NUM_THREADS >= threads


def test_the_old_module_name_still_works_with_a_warning():
    """``nanorheo.studies.srd_shear`` moved to ``nanorheo.run.srd_shear``."""
    import importlib
    import sys

    sys.modules.pop("nanorheo.studies.srd_shear", None)
    with pytest.warns(DeprecationWarning, match="moved to nanorheo.run.srd_shear"):
        old = importlib.import_module("nanorheo.studies.srd_shear")
    assert old.run is srd_shear.run and old.build is srd_shear.build
