"""``nanorheo run`` of an ``[md]`` input: one-line rejections of every field, phases, restart
and thread bit-identity, the hard-core and NaN stops, outputs."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path

import gsd.hoomd
import numpy as np
import pytest

from nanorheo.core.errors import ConfigError, SimulationError
from nanorheo.io import checkpoint
from nanorheo.io.config import parse
from nanorheo.io.md_config import MDConfig
from nanorheo.md.build import suspension
from nanorheo.run import md as md_run

#: a small suspension: 12 nanoparticles of a = 2.5 at phi 0.2 in ~2 500 solvent atoms
SMALL = {
    "seed": 4,
    "md": {"nanoparticles": {"count": 12, "radius": 2.5, "volume_fraction": 0.2,
                             "r_cut_nn": 5.5},
           "prepare": {"relax_steps": 100, "npt_steps": 300},
           "measure": {"msd_every": 10, "rdf_every": 50}},
    "run": {"equilibration_steps": 100, "production_steps": 400, "blocks": 2,
            "sample_every": 10, "log_every": 50, "trajectory_every": 200,
            "checkpoint_every": 0},
}


def _with(path: str, value, base=SMALL) -> dict:
    data = copy.deepcopy(base)
    node = data
    keys = path.split(".")
    for k in keys[:-1]:
        node = node.setdefault(k, {})
    node[keys[-1]] = value
    return data


@pytest.mark.parametrize("path, value, field", [
    ("md.dt", 0.0, "md.dt"),
    ("md.dt", 0.2, "md.dt"),
    ("md.kT", -1.0, "md.kT"),
    ("md.solvent.model", "vacuum", "md.solvent.model"),
    ("md.solvent.density", 2.0, "md.solvent.density"),
    ("md.solvent.cells", 1, "md.solvent.cells"),
    ("md.solvent.r_cut", 0.5, "md.solvent.r_cut"),
    ("md.solvent.tail", True, "md.solvent.tail"),
    ("md.nanoparticles.count", 0, "md.nanoparticles.count"),
    ("md.nanoparticles.radius", 0.2, "md.nanoparticles.radius"),
    ("md.nanoparticles.volume_fraction", 0.6, "md.nanoparticles.volume_fraction"),
    ("md.nanoparticles.A_nn", -1.0, "md.nanoparticles.A_nn"),
    ("md.nanoparticles.A_ns", -1.0, "md.nanoparticles.A_ns"),
    ("md.nanoparticles.r_cut_nn", 4.0, "md.nanoparticles.r_cut_nn"),
    ("md.nanoparticles.r_cut_nn", 9.0, "md.nanoparticles.r_cut_nn"),
    ("md.nanoparticles.r_cut_ns", 3.0, "md.nanoparticles.r_cut_ns"),
    ("md.nanoparticles.implicit_damp", 0.0, "md.nanoparticles.implicit_damp"),
    ("md.method.kind", "verlet", "md.method.kind"),
    ("md.method.damp", 0.0, "md.method.damp"),
    ("md.method.tau", -1.0, "md.method.tau"),
    ("md.prepare.relax_steps", -1, "md.prepare.relax_steps"),
    ("md.prepare.limit", 0.0, "md.prepare.limit"),
    ("md.prepare.npt_steps", -5, "md.prepare.npt_steps"),
    ("md.prepare.pressure", 1e3, "md.prepare.pressure"),
    ("md.measure.msd_every", 7, "md.measure.msd_every"),
    ("md.measure.rdf_every", 0, "md.measure.rdf_every"),
    ("md.measure.msd_fit", [0.5, 0.2], "md.measure.msd_fit"),
    ("md.measure.rdf_bins", 2, "md.measure.rdf_bins"),
    ("md.measure.green_kubo_t_max", 0.0, "md.measure.green_kubo_t_max"),
    ("md.friction", 1.0, "md.friction"),
])
def test_every_md_field_is_rejected_in_one_line(path, value, field):
    with pytest.raises(ConfigError) as err:
        parse(_with(path, value))
    message = str(err.value)
    assert field in message and "\n" not in message


def test_md_rules_across_sections_are_one_line():
    implicit = _with("md.prepare.npt_steps", 0, _with("md.solvent.model", "implicit"))
    for data, field in ((_with("md.prepare.npt_steps", 100, implicit), "md.prepare.npt_steps"),
                        (_with("md.method.kind", "nve", implicit), "md.method.kind"),
                        ({"md": {"solvent": {"model": "implicit"}}}, "md.solvent.model"),
                        ({"md": {"solvent": {"cells": 3, "r_cut": 2.5}}}, "md.solvent.r_cut")):
        with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
            parse(data)
    assert isinstance(parse({"md": {}}), MDConfig)  # the defaults are a valid run
    assert parse(implicit).implicit


def test_the_implicit_twin_holds_the_same_nanoparticles():
    explicit = suspension(2.5, 8, 0.2, 0.8, 1.0, seed=3)
    implicit = suspension(2.5, 8, 0.2, None, 1.0, seed=3)
    nps = explicit.typeid == 1
    assert implicit.N == 8 and nps.sum() == 8
    assert np.array_equal(explicit.positions[nps], implicit.positions)
    assert explicit.species[1].mass == pytest.approx(4.0 / 3.0 * math.pi * 2.5**3)
    d = explicit.positions[~nps][:, None, :] - explicit.positions[nps][None, :, :]
    d -= explicit.box.lengths * np.round(d / explicit.box.lengths)
    assert np.sqrt((d * d).sum(axis=2)).min() >= 2.5 + 0.7  # overlapping solvent removed


def test_md_run_writes_its_outputs_and_resumes_bit_identically(tmp_path):
    config = parse(SMALL)
    straight = md_run.run(config, tmp_path / "a", progress=False, threads=2)
    assert straight["status"] == "complete", straight["health"]
    for cut in (250, 700):  # inside the NPT phase, inside the production
        out = tmp_path / f"b{cut}"
        part = md_run.run(config, out, progress=False, max_steps=cut, threads=1)
        assert part["status"] == "partial"
        rest = md_run.run(config, out, progress=False, threads=2)
        assert rest["final_state"]["hash"] == straight["final_state"]["hash"]
        assert rest["measured"]["diffusion"] == straight["measured"]["diffusion"]
        assert rest["measured"]["g_nn_peak_height"] == straight["measured"]["g_nn_peak_height"]
    m = straight["measured"]
    assert abs(m["temperature"]["value"] - 1.0) < 0.05
    assert straight["suspension"]["closest_pair"] > 5.0  # no pair inside 2a
    assert m["g_ns_peak_position"]["value"] == pytest.approx(2.5 + 1.0, abs=0.5)
    log = (tmp_path / "a" / "log.csv").read_text().splitlines()
    assert log[0].startswith("step,time,temperature") and len(log) == 1 + 900 // 50
    rdf = (tmp_path / "a" / "rdf.csv").read_text().splitlines()
    assert rdf[0].startswith("r,g_nn,g_nn_stderr,g_ns")
    with gsd.hoomd.open(tmp_path / "a" / "trajectory.gsd") as traj:
        frame = traj[-1]
        diam = frame.particles.diameter
        types = np.array(frame.particles.types)[frame.particles.typeid]
        assert np.allclose(diam[types == "np"], 5.0) and np.allclose(diam[types == "solvent"],
                                                                     1.0)
    res = json.loads((tmp_path / "a" / "results.json").read_text())
    assert res["phases"] == {"relax": 0, "npt": 100, "run": 400}


def test_a_time_step_that_blows_up_stops_naming_step_and_particles(tmp_path):
    data = _with("md.dt", 0.05, _with("md.prepare", {"relax_steps": 0, "npt_steps": 0}))
    data["run"]["checkpoint_every"] = 2
    with pytest.raises(SimulationError) as err:
        md_run.run(parse(data), tmp_path / "x", progress=False)
    message = str(err.value)
    assert "step" in message and "\n" not in message
    assert ("particles" in message and "inside their core" in message) or "finite" in message
    assert "checkpoint" in message and (tmp_path / "x" / "checkpoint.npz").exists()


@pytest.mark.filterwarnings("ignore:invalid value encountered")
def test_a_nan_stops_the_run_naming_the_particle(tmp_path):
    config = parse(SMALL)
    out = tmp_path / "n"
    md_run.run(config, out, progress=False, max_steps=450)  # in the Langevin phase
    job = md_run.build(config)
    checkpoint.load(out / "checkpoint.npz", job.sim, md_run.fingerprint(config))
    k = int(np.flatnonzero(job.sim.state.ids == 42)[0])
    job.sim.state.velocities[k, 1] = np.nan
    checkpoint.save(out / "checkpoint.npz", job.sim, md_run.fingerprint(config))
    with pytest.raises(SimulationError, match="non-finite .*particle id 42"):
        md_run.run(config, out, progress=False)


def test_lj_liquid_run_measures_green_kubo_and_g(tmp_path):
    data = {"seed": 2, "md": {"kT": 1.0, "solvent": {"cells": 4, "r_cut": 2.5,
                                                      "density": 0.8},
                              "method": {"kind": "nose-hoover"},
                              "measure": {"green_kubo": True, "rdf_every": 100}},
            "run": {"equilibration_steps": 200, "production_steps": 1000, "blocks": 2,
                    "sample_every": 10, "log_every": 100, "trajectory_every": 0,
                    "checkpoint_every": 0}}
    res = md_run.run(parse(data), tmp_path / "lj", progress=False)
    m = res["measured"]
    assert res["status"] == "complete", res["health"]
    assert m["viscosity_green_kubo"]["value"] > 0
    assert 1.0 < m["g_peak_position"]["value"] < 1.2 and m["g_peak_height"]["value"] > 2.0
    drift = next(c for c in res["health"]["checks"] if c["name"] == "energy-drift")
    assert drift["measured"] < 1e-3  # Nosé–Hoover keeps its conserved energy


EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples" / "md").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_md_example_runs_shortened(path):
    from nanorheo.io.config import load

    config = load(path)
    assert isinstance(config, MDConfig)
    data = config.model_dump(mode="json", exclude_none=True)
    data["md"]["prepare"].update(relax_steps=5, npt_steps=5 if config.npt_steps else 0)
    data["md"]["measure"].update(msd_every=10, rdf_every=10, green_kubo_every=1)
    data["run"] = {"equilibration_steps": 0, "production_steps": 20, "blocks": 2,
                   "sample_every": 10}
    res = md_run.run(parse(data), None, progress=False)
    assert res["steps"] == res["phases"]["run"] + 20 and res["status"] in ("complete", "warning")


def test_nanoparticle_msd_is_relative_to_the_centre_of_mass():
    """A uniform drift of the whole explicit system (what a Langevin bath on every atom
    produces) does not enter the nanoparticles' MSD samples; in the implicit twin, whose
    nanoparticles are independent Brownian particles, it does."""
    for implicit in (False, True):
        data = copy.deepcopy(SMALL)
        if implicit:
            data["md"]["solvent"] = {"model": "implicit"}
            data["md"]["prepare"]["npt_steps"] = 0
        job = md_run.build(parse(data))
        job.integrator.bind(job.sim.state)
        start = job.production.start
        job.production.act(job.sim, start + 10)
        job.sim.state.positions += np.array([1.3, -0.7, 2.1])
        job.production.act(job.sim, start + 20)
        first, second = job.production.positions
        moved = np.abs(second - first).max()
        assert (moved > 1.0) if implicit else (moved < 1e-9)


def test_a_drifting_nve_run_is_flagged():
    """NVE of an LJ liquid at too long a time step (0.02 tau): the conserved energy walks away
    and the energy-drift check says so (status warning, not complete); at 0.005 it stays ok."""
    def run(dt):
        data = {"seed": 3, "md": {"dt": dt, "kT": 1.0,
                                  "solvent": {"cells": 4, "r_cut": 2.5, "density": 0.8},
                                  "method": {"kind": "nve"}, "prepare": {"relax_steps": 0},
                                  "measure": {"rdf_every": 100}},
                "run": {"equilibration_steps": 100, "production_steps": 2000, "blocks": 2,
                        "sample_every": 100, "trajectory_every": 0, "checkpoint_every": 0}}
        res = md_run.run(parse(data), None, progress=False)
        return res, next(c for c in res["health"]["checks"] if c["name"] == "energy-drift")

    bad, drift = run(0.02)
    assert drift["status"] != "ok" and bad["status"] != "complete", drift
    good, drift = run(0.005)
    assert drift["status"] == "ok" and good["status"] == "complete", drift
