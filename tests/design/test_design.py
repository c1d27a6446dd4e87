"""Parameter design: SRD time step from matched diffusion, DLVO forces, input parsing."""

import json
import math

import pytest
from scipy.optimize import brentq

from nanorheo import cli
from nanorheo.core.errors import ConfigError
from nanorheo.design.physical import Suspension, parse_suspension
from nanorheo.design.srd import design, time_step
from nanorheo.srd import theory

PS = dict(diameter="390 nm", solvent="water", temperature="298 K", phi=0.35, zeta="33 mV",
          debye_length="4.4 nm", hamaker="1.0e-20 J")


def test_time_step_matches_diffusion_by_root_finding():
    """Independent route: find dt where kT_model / (6 pi eta_model R) = D with the theory module."""
    s = parse_suspension(PS)
    R, D, M, lam = s.radius, s.stokes_einstein(), 5.0, 0.6
    a0 = R / 2
    m_f = s.solvent_density * a0**3 / M

    def mismatch(dt):
        kT = m_f * (lam * a0 / dt) ** 2
        tau = dt / lam
        eta = theory.transport(M, lam).eta * m_f / (a0 * tau)
        return kT / (6 * math.pi * eta * R) - D

    dt = brentq(mismatch, 1e-9, 1.0, xtol=1e-20, rtol=1e-14)
    assert time_step(R, D, M, lam) == pytest.approx(dt, rel=1e-10)
    d = design(s)
    assert d.dt == pytest.approx(dt, rel=1e-10)
    # the report's constant: not what full theory gives at M = 5 ...
    assert d.dt_over_R2_D == pytest.approx(0.0019987, rel=1e-4)
    # ... and what it gives at M = 2 (within 0.6 %), or with slip at M = 5 (within 4 %)
    assert time_step(R, D, 2.0, lam) * D / R**2 == pytest.approx(0.003125, rel=6e-3)
    slip = time_step(R, s.stokes_einstein(False), 5.0, lam, no_slip=False)
    assert slip * s.stokes_einstein(False) / R**2 == pytest.approx(0.003125, rel=0.05)


def test_design_reduced_units_and_numbers():
    d = design(parse_suspension(PS), shear_rates=[10.0, 100.0])
    r = d.reduced()
    assert r["colloid_radius"] == pytest.approx(2.0) and r["dt"] == pytest.approx(0.6)
    # Peclet number is preserved exactly; the model's Reynolds number is much larger
    pe = d.numbers["Pe"]
    assert pe["model"] == pytest.approx(pe["real"]) == pytest.approx(100 * d.suspension.radius**2
                                                                      / d.D_colloid)
    assert d.numbers["Re"]["model"] > 1e3 * d.numbers["Re"]["real"]
    # relative viscosity carries over: the solvent itself maps onto the real solvent
    si = d.viscosity_to_si(d.transport.eta)
    assert si["relative"] == pytest.approx(1.0)
    assert si["real_Pa_s"] == pytest.approx(0.890e-3)
    assert si["model_Pa_s"] == pytest.approx(d.eta_model)
    # energies keep their ratio to kT
    assert r["hamaker"] == pytest.approx(1e-20 / d.suspension.kT)
    assert any("Sc" in w for w in d.warnings)  # lambda = 0.6 a0 is a gas-like solvent


def test_design_rule_warnings():
    s = parse_suspension(PS)
    assert any(w.startswith("M = 8") for w in design(s, M=8).warnings)
    assert any(w.startswith("lambda = 0.3") for w in design(s, mean_free_path=0.3).warnings)
    assert any(w.startswith("Ma =") for w in design(s, shear_rates=[3e4]).warnings)
    slip = [w for w in design(s, no_slip=False).warnings if w.startswith("slip colloids")]
    assert len(slip) == 1 and "srd.angular_momentum = true" in slip[0]
    assert not any(w.startswith("slip colloids") for w in design(s).warnings)


def test_dlvo_forms():
    s = parse_suspension(PS)
    R, k = s.radius, 1 / s.debye_length
    # contact value of the Derjaguin constant-potential repulsion
    expected = 2 * math.pi * 78.4 * 8.8541878128e-12 * R * 0.033**2
    assert s.electrostatic(0.0) == pytest.approx(expected)
    assert s.electrostatic(2 / k) == pytest.approx(expected * math.exp(-2))
    # van der Waals tends to the Derjaguin limit -A R / (12 h) at small gaps
    h = 1e-3 * R
    assert s.van_der_waals(h) == pytest.approx(-1e-20 * R / (12 * h), rel=5e-3)
    barrier, gap = s.dlvo_barrier()
    assert barrier / s.kT > 50 and 0 < gap < 3 * s.debye_length  # a stable dispersion


def test_parse_suspension_errors():
    with pytest.raises(ConfigError, match=r"suspension.radius = '1 kg': must be a quantity"):
        parse_suspension({"radius": "1 kg", "temperature": "298 K"})
    with pytest.raises(ConfigError, match=r"suspension.color = 'red': unknown key"):
        parse_suspension({**PS, "color": "red"})
    with pytest.raises(ConfigError, match="give exactly one of radius and diameter"):
        parse_suspension({**PS, "radius": "195 nm"})
    with pytest.raises(ConfigError, match=r"phi = 0.7: must be in \[0, 0.64\)"):
        parse_suspension({**PS, "phi": 0.7})
    with pytest.raises(ConfigError, match="solvent = 'oil'"):
        Suspension.in_solvent("oil", 1e-7, 298.0)


def test_design_cli(capsys, tmp_path):
    assert cli.main(["design", "srd", "--radius", "195nm", "--solvent", "water",
                     "--temperature", "298K", "--phi", "0.35", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["a0_m"] == pytest.approx(97.5e-9) and out["reduced"]["colloid_radius"] == 2.0
    assert cli.main(["design", "srd", "--radius", "195nm", "--temperature=-3K",
                     "--solvent", "water"]) == 2
    assert "temperature = -3.0: must be > 0 K" in capsys.readouterr().err


def test_design_resolution():
    """Finer cells (R = 4 a0): a0 = R/4, the model colloid still diffuses at the real D, and the
    resolution warning (eta(phi) short of Krieger–Dougherty at R < 3 a0) goes away, from
    R = 3 a0 on; bad resolutions are refused."""
    s = parse_suspension(PS)
    coarse, fine = design(s), design(s, resolution=4.0)
    assert not any(w.startswith("R = ") for w in design(s, resolution=3.0).warnings)
    assert fine.a0 == pytest.approx(s.radius / 4) and fine.reduced()["colloid_radius"] == 4.0
    for d in (coarse, fine):  # kT_model / (6 pi eta_model R) = D, whatever a0
        assert d.kT_model / (6 * math.pi * d.eta_model * s.radius) == pytest.approx(
            s.stokes_einstein(), rel=1e-10)
    assert any(w.startswith("R = 2 a0") for w in coarse.warnings)
    assert not any(w.startswith("R = ") for w in fine.warnings)
    with pytest.raises(ConfigError, match=r"resolution = 0.5: must be in \[1, 20\]"):
        design(s, resolution=0.5)
