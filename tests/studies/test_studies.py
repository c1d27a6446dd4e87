"""Suspension studies over volume fraction and shear rate: fits, outputs, argument checks
(tiny runs)."""

import json

import numpy as np
import pytest

from nanorheo import cli
from nanorheo.studies import suspension

TINY = {"system": {"cells": [10, 10, 12]}, "shear": {"slabs": 12, "swap_period": 2},
        "colloids": {}, "run": {"equilibration_steps": 100, "production_steps": 400,
                                "blocks": 2, "trajectory_every": 0, "checkpoint_every": 0}}


def test_krieger_dougherty_fit_recovers_phi_c():
    phi = np.array([0.05, 0.1, 0.2, 0.3, 0.4])
    err = 0.01 * suspension.krieger_dougherty(phi, 0.61)
    rg = np.random.default_rng(4)
    y = suspension.krieger_dougherty(phi, 0.61) + rg.normal(0, 1, phi.size) * err
    fit = suspension.fit_phi_c(phi, y, err)
    half = 0.5 * (fit["phi_c_high"] - fit["phi_c_low"])  # one standard error
    assert 0 < half < 0.01 and abs(fit["phi_c"] - 0.61) < 3 * half
    assert fit["chi2_per_dof"] < 4 and fit["p_value"] > 1e-3
    # the same data against the wrong phi_c's form ([eta] = 2.5 on data made with 1.7): the
    # p-value says so
    y_slip = suspension.krieger_dougherty(phi, 0.5, 1.7) * (1 + 0.01 * rg.normal(0, 1, phi.size))
    assert suspension.fit_phi_c(phi, y_slip, 0.01 * y_slip)["p_value"] < 1e-6


def test_krieger_dougherty_free_fit_recovers_phi_c_and_intrinsic_viscosity():
    """Synthetic slip-like data ([eta] = 1.7, phi_c = 0.5) with 2 % errors: both parameters
    back within 3 standard errors, which are small; chi^2/dof near 1."""
    phi = np.linspace(0.05, 0.4, 8)
    truth = suspension.krieger_dougherty(phi, 0.5, 1.7)
    err = 0.02 * truth
    y = truth + np.random.default_rng(7).normal(0, 1, phi.size) * err
    fit = suspension.fit_krieger_dougherty(phi, y, err)
    assert abs(fit["phi_c"] - 0.5) < 3 * fit["phi_c_err"] and fit["phi_c_err"] < 0.03
    assert abs(fit["intrinsic_viscosity"] - 1.7) < 3 * fit["intrinsic_viscosity_err"]
    assert fit["intrinsic_viscosity_err"] < 0.2 and fit["chi2_per_dof"] < 3


def test_viscosity_vs_phi_writes_table_plot_json(tmp_path):
    res = suspension.viscosity_vs_phi([0.1, 0.2], TINY, out=tmp_path)
    assert [p["colloids"] for p in res["points"]] == [4, 7]
    table = np.loadtxt(tmp_path / "viscosity_phi.csv", delimiter=",", skiprows=1)
    assert table.shape == (2, 7)  # phi, eta_r, its error, the pair part and its error, E-B, rate
    np.testing.assert_allclose(table[:, 1], [p["eta_r"] for p in res["points"]])
    np.testing.assert_allclose(table[:, 3], [p["eta_r_pair"] for p in res["points"]])
    assert (tmp_path / "viscosity_phi.png").stat().st_size > 1000
    assert json.loads((tmp_path / "viscosity_phi.json").read_text())["points"][1]["phi"] > 0.15
    assert (tmp_path / "phi_0.100" / "results.json").exists()  # each point resumable


def test_diffusion_rejects_too_short_runs():
    with pytest.raises(Exception, match=r"steps = 1000: must be >= 10200 \(10 blocks"):
        suspension.diffusion_vs_phi([0.1, 0.2], TINY, steps=1000)


@pytest.mark.parametrize("argv,message", [
    (["--phi", "0.1"], "--phi = '0.1': needs at least 2 volume fractions"),
    (["--phi", "0.1,x"], "--phi = '0.1,x': must be comma-separated numbers"),
    (["--phi", "0.1,0.6"], "colloids.volume_fraction = 0.6: must be <= 0.55"),
    (["--steps", "10"], "--steps = 10: must be >= 1000"),
])
def test_study_cli_rejects_bad_arguments(argv, message, capsys):
    assert cli.main(["study", "viscosity-phi", *argv]) == 2
    assert message in capsys.readouterr().err


def test_initial_slope_fits_recover_a_known_curve():
    phi = np.array([0.05, 0.1, 0.15, 0.2, 0.25, 0.3])
    y = 1 - 1.83 * phi + 0.9 * phi**2
    fit = suspension._slope_fits(phi, y, np.full(phi.size, 0.01))
    assert fit["initial_slope"] == pytest.approx(-1.83, abs=1e-9)
    assert fit["quadratic"] == pytest.approx(0.9, abs=1e-8)
    # the line over phi <= 0.2 absorbs part of the curvature
    assert -1.83 < fit["linear_slope_phi_le_0.2"] < -1.6


def test_free_intercept_slope_recovers_d0_and_slope():
    phi = np.array([0.05, 0.1, 0.15, 0.2, 0.3])
    d = 0.0113 * (1 - 2.1 * phi + 1.2 * phi**2)
    fit = suspension._free_intercept_slope(phi, d, np.full(phi.size, 1e-4))
    assert fit["free_intercept_slope"] == pytest.approx(-2.1, abs=1e-9)
    assert fit["free_intercept_D0"] == pytest.approx(0.0113, rel=1e-9)
    assert 0 < fit["free_intercept_slope_err"] < 1.0
    # three points: a line; two: no fit
    line = suspension._free_intercept_slope(phi[:3], 0.01 * (1 - 2 * phi[:3]), np.full(3, 1e-4))
    assert line["free_intercept_slope"] == pytest.approx(-2.0, abs=1e-9)
    assert np.isnan(suspension._free_intercept_slope(phi[:2], d[:2], d[:2])["free_intercept_slope"])


def test_diffusion_refit_reproduces_the_run_and_fits_other_windows(tmp_path):
    small = {**TINY, "system": {"cells": [10, 10, 10]}, "shear": {"method": "none"}}
    run = suspension.diffusion_vs_phi([0.1, 0.2, 0.3], small, steps=1200, steps_dilute=1200,
                                      out=tmp_path, t_fit=(1.0, 3.0), blocks=4,
                                      equilibrate=100)
    same = suspension.refit_diffusion(tmp_path, (1.0, 3.0), blocks=4, base=small)
    assert [r["D"] for r in same["points"]] == [r["D"] for r in run["points"]]
    assert same["D0"] == run["D0"] and same["initial_slope"] == run["initial_slope"]
    assert same["free_intercept_slope"] == run["free_intercept_slope"]
    other = suspension.refit_diffusion(tmp_path, (0.5, 2.0), blocks=4, base=small)
    assert other["D0"] != run["D0"]
    assert (tmp_path / "window_0.5-2" / "diffusion_phi.json").exists()
    with pytest.raises(Exception, match=r"window = \(3.0, 1.0\): must be two times"):
        suspension.refit_diffusion(tmp_path, (3.0, 1.0), base=small)
    with pytest.raises(Exception, match="must hold diffusion_phi.json"):
        suspension.refit_diffusion(tmp_path / "nowhere", (1.0, 3.0), base=small)


@pytest.mark.parametrize("window,message", [
    ("3,1", "--window = (3.0, 1.0): must be two times 0 <= t_min < t_max"),
    ("a,b", "--window = 'a,b': must be t_min,t_max"),
])
def test_diffusion_cli_rejects_bad_windows(window, message, capsys):
    assert cli.main(["study", "diffusion-phi", "--window", window]) == 2
    assert message in capsys.readouterr().err


def test_viscosity_vs_rate_imposes_the_rates_and_writes_table_plot_json(tmp_path):
    # 8 blocks: the profile slope's error has 7 degrees of freedom (with TINY's 2 blocks, one,
    # and a 4-sigma bound fails 16 % of seeds/platforms)
    base = {**TINY, "shear": {"slabs": 12}, "run": {**TINY["run"], "blocks": 8}}
    res = suspension.viscosity_vs_rate([0.02, 0.05], 0.15, base, steps=[800, 400], out=tmp_path)
    rows = res["points"]
    assert [r["steps"] for r in rows] == [800, 400]
    for r in rows:  # the Lees–Edwards flow follows the imposed rate (5 sigma: t_7 p ~ 0.2 %)
        assert abs(r["profile_shear_rate"] - r["shear_rate"]) < 5 * r["profile_shear_rate_err"]
        # Pe = gamma R^2 / D0 with D0 = kT / (6 pi eta_s R): R = 2, kT = 1
        assert r["peclet"] == pytest.approx(r["shear_rate"] * 4 / r["D0_stokes_einstein"])
    assert rows[1]["peclet"] / rows[0]["peclet"] == pytest.approx(2.5)
    table = np.loadtxt(tmp_path / "viscosity_rate.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(table[:, 3], [r["eta_r"] for r in rows])
    assert (tmp_path / "viscosity_rate.png").stat().st_size > 1000
    assert (tmp_path / "rate_0.02" / "results.json").exists()  # each point resumable
    saved = json.loads((tmp_path / "viscosity_rate.json").read_text())
    assert saved["shear_thinning"] == res["shear_thinning"]


def test_shear_thinning_slope_recovers_a_known_line():
    pe = np.array([0.5, 1.0, 2.0, 4.0, 8.0])
    err = np.full(pe.size, 0.02)
    fit = suspension.shear_thinning_slope(pe, 2.0 - 0.3 * np.log10(pe), err)
    assert fit["slope_per_decade"] == pytest.approx(-0.3, abs=1e-12)
    # its error: sigma / sqrt(sum (x - xbar)^2)
    x = np.log10(pe)
    assert fit["slope_per_decade_err"] == pytest.approx(0.02 / np.sqrt(((x - x.mean())**2).sum()))
    assert np.isnan(suspension.shear_thinning_slope(pe[:1], pe[:1], err[:1])["slope_per_decade"])


@pytest.mark.parametrize("argv,message", [
    (["--rates", "0.01"], "--rates = '0.01': needs at least 2 shear rates"),
    (["--rates", "0.01,x"], "--rates = '0.01,x': must be comma-separated numbers"),
    (["--rates", "0.01,-0.02"], "shear.shear_rate = -0.02: must be in (0, 10.0]"),
    (["--steps", "60000,1"], "--steps = '60000,1': must be one number or one per rate (4)"),
    (["--steps", "500"], "--steps = '500': must be >= 1000"),
    (["--phi", "0.7"], "colloids.volume_fraction = 0.7: must be in (0, 0.64)"),
])
def test_rate_cli_rejects_bad_arguments(argv, message, capsys, tmp_path):
    assert cli.main(["study", "viscosity-rate", "--out", str(tmp_path), *argv]) == 2
    assert message in capsys.readouterr().err
