"""The MD studies (Figs. 11, 12) end to end on a tiny base: every output, the implicit twin at
the explicit run's volume fraction, resumable points."""

from __future__ import annotations

import copy
import json

import pytest

from nanorheo.studies import md as md_studies

TINY = copy.deepcopy(md_studies.STUDY_BASE)
TINY["md"]["nanoparticles"].update({"r_cut_nn": 6.0})
TINY["md"]["prepare"] = {"relax_steps": 50, "npt_steps": 150}
TINY["md"]["measure"] = {"msd_every": 10, "rdf_every": 50}
TINY["run"] = {"equilibration_steps": 50, "production_steps": 400, "blocks": 2,
               "sample_every": 10, "log_every": 100, "trajectory_every": 0,
               "checkpoint_every": 200}


def test_structure_study_writes_tables_and_plots(tmp_path):
    res = md_studies.structure([0.2], TINY, tmp_path, edge=16.0)
    row = res["points"][0]
    assert row["nanoparticles"] == round(0.2 * 16.0**3 / (4.0 / 3.0 * 3.14159265 * 2.5**3))
    twin = json.loads((tmp_path / "phi_0.200" / "implicit" / "results.json").read_text())
    assert twin["suspension"]["volume_fraction"] == pytest.approx(row["phi"], rel=1e-12)
    assert twin["particles"] == row["nanoparticles"]  # no solvent
    for name in ("structure.json", "structure.csv", "g_nn.png", "g_ns.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert row["explicit_g_nn_r"] > 5.0 and row["g_ns_r"] == pytest.approx(3.5, abs=0.5)
    assert row["layer_r"] > row["explicit_g_nn_r"] + 0.5  # the solvent-separated peak's bin
    again = md_studies.structure([0.2], TINY, tmp_path, edge=16.0)  # resumes: nothing to run
    assert again["points"][0]["explicit_g_nn_h"] == row["explicit_g_nn_h"]


def test_diffusion_study_fits_each_pair(tmp_path):
    res = md_studies.diffusion([0.1, 0.2], ["hard-sphere-like"], TINY, tmp_path, edge=16.0)
    fit = res["fits"]["hard-sphere-like"]
    assert fit["cichocki_felderhof"] == -2.1 and fit["slope_err"] > 0
    assert all(r["D"] > 0 for r in res["points"])
    assert (tmp_path / "diffusion.png").stat().st_size > 0
    with pytest.raises(Exception, match="--pairs"):
        md_studies.diffusion([0.1], ["glue"], TINY, None, edge=16.0)
