"""eta(k) from transverse current autocorrelations: the kernel against its numpy twin, the
estimator on a synthetic exponential, the SRD fluid against kinetic theory, the periodic
sphere mobility against Hasimoto."""

import math

import numba
import numpy as np
import pytest

from nanorheo.analysis.current import (
    TransverseCurrents,
    current_modes,
    relaxation_time,
    wavevector_viscosity,
)
from nanorheo.core.errors import ConfigError
from nanorheo.studies.wavevector_viscosity import (
    measured_eta_of_k,
    small_k_fit,
    sphere_mobility,
    srd_fluid,
)


def test_current_modes_match_the_textbook_sum():
    rg = np.random.default_rng(3)
    lengths = np.array([4.0, 5.0, 6.5])
    x = rg.random((3000, 3)) * lengths
    v = rg.normal(size=(3000, 3))
    got = current_modes(x, v, lengths, 5)
    for d in range(3):
        for c in range(2):
            for n in range(1, 6):
                k = 2 * math.pi * n / lengths[d]
                want = np.sum(v[:, (d + 1 + c) % 3] * np.exp(-1j * k * x[:, d]))
                assert abs(got[d, c, n - 1] - want) <= 1e-10 * (1 + abs(want))


@pytest.mark.skipif(numba.config.NUMBA_NUM_THREADS < 2, reason="needs NUMBA_NUM_THREADS >= 2")
def test_current_modes_are_bit_identical_for_one_and_two_threads():
    rg = np.random.default_rng(4)
    x, v = rg.random((20_000, 3)) * 7.0, rg.normal(size=(20_000, 3))
    out = []
    for threads in (1, 2):
        numba.set_num_threads(threads)
        try:
            out.append(current_modes(x, v, [7.0, 7.0, 7.0], 4))
        finally:
            numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.array_equal(out[0], out[1])


def test_relaxation_time_of_an_exponential():
    dt, tau = 0.1, 3.0
    c = np.exp(-np.arange(2000) * dt / tau)
    # trapezoid on exp(-t/tau): relative error (dt/tau)^2 / 12
    assert relaxation_time(c, dt) == pytest.approx(tau, rel=2 * (dt / tau) ** 2 / 12 + 1e-12)
    assert math.isnan(relaxation_time(c[:10], dt))


def _ornstein_uhlenbeck(rates, steps, dt, seed):
    """(steps, 3, 2, n) complex currents, each an exact OU process of decay rate rates[n]."""
    rg = np.random.default_rng(seed)
    n = len(rates)
    r = np.exp(-np.asarray(rates) * dt)
    out = np.empty((steps, 3, 2, n), complex)
    z = (rg.normal(size=(3, 2, n)) + 1j * rg.normal(size=(3, 2, n))) / math.sqrt(2)
    for s in range(steps):
        noise = (rg.normal(size=(3, 2, n)) + 1j * rg.normal(size=(3, 2, n))) / math.sqrt(2)
        z = r * z + np.sqrt(1 - r**2) * noise
        out[s] = z
    return out


def test_wavevector_viscosity_recovers_a_known_viscosity_with_an_honest_error():
    L, rho, nu, dt = 10.0, 5.0, 0.5, 0.1
    k = 2 * math.pi * np.arange(1, 4) / L
    samples = _ornstein_uhlenbeck(nu * k**2, 40_000, dt, seed=7)
    res = wavevector_viscosity(samples, dt, [L, L, L], rho, blocks=8)
    eta = np.array(res["eta"])
    err = np.array(res["eta_err"])
    np.testing.assert_allclose(res["k"], k)
    assert np.all(err > 0) and np.all(err < 0.05 * rho * nu)
    assert np.all(np.abs(eta - rho * nu) < 3.5 * err)


def test_wavevector_viscosity_bad_input():
    s = np.zeros((100, 3, 2, 2), complex)
    with pytest.raises(ConfigError, match="lengths"):
        wavevector_viscosity(s, 0.1, [10, 10, 12], 5.0)
    with pytest.raises(ConfigError, match="samples.shape"):
        wavevector_viscosity(s[:, :2], 0.1, [10, 10, 10], 5.0)
    with pytest.raises(ConfigError, match="n_max"):
        TransverseCurrents(0)


def test_srd_eta_of_k_matches_kinetic_theory():
    """Standard collision, lambda = 0.1, M = 5, 10^3 cells: eta at k = 2 pi/L and 4 pi/L
    against the kinetic theory's 2.496 (which the Müller-Plathe runs match to 1 %,
    docs/srd.md)."""
    res = srd_fluid(cells=10, steps=30_000, n_max=2, seed=2, blocks=6)
    for eta, err in zip(res["eta"], res["eta_err"], strict=True):
        assert abs(eta - res["eta_theory"]) < max(3.0 * err, 0.03 * res["eta_theory"])
        assert err < 0.06 * res["eta_theory"]


def test_small_k_fit_recovers_an_exact_quadratic_and_drops_nan_modes():
    k = np.array([0.2, 0.4, 0.6, 0.8, 1.0])
    eta = 1.47 - 0.04 * k**2
    eta[0] = math.nan
    f = small_k_fit(k, eta, np.full(5, 0.01))
    assert f["a"] == pytest.approx(1.47, abs=1e-12) and f["b"] == pytest.approx(-0.04, abs=1e-12)
    assert f["chi2_per_dof"] < 1e-20
    with pytest.raises(ConfigError, match="needs >= 3 finite points"):
        small_k_fit(k[:3], eta[:3], np.full(3, 0.01))


def test_sphere_mobility_matches_hasimoto_for_a_constant_viscosity():
    for L, R in ((16.0, 2.0), (24.0, 2.0), (40.0, 2.0)):
        x = R / L
        hasimoto = 1 - 2.8373 * x + 4.19 * x**3 - 27.4 * x**6
        mu = sphere_mobility(L, R, lambda k: np.full_like(k, 1.3))
        assert mu * 6 * math.pi * 1.3 * R == pytest.approx(hasimoto, rel=0.012)
    # a viscosity 10 % lower at large k raises the mobility, by less than 10 %
    ramp = measured_eta_of_k([0.0, 0.5, 1.5], [1.3, 1.3, 1.17])
    ratio = sphere_mobility(16.0, 2.0, ramp) / sphere_mobility(16.0, 2.0, lambda k: k * 0 + 1.3)
    assert 1.0 < ratio < 1.0 / 0.9
    with pytest.raises(ConfigError, match="R"):
        sphere_mobility(4.0, 2.0, lambda k: k)


def test_cli_viscosity_k_prints_eta_of_k_and_refuses_a_tiny_box(capsys):
    from nanorheo.cli import main

    assert main(["study", "viscosity-k", "--cells", "8", "--steps", "3000", "--n-max", "3",
                 "--threads", "1"]) == 0
    out = capsys.readouterr().out
    rows = [line.split() for line in out.splitlines()[1:4]]
    assert [float(r[0]) for r in rows] == pytest.approx([2 * math.pi * n / 8 for n in (1, 2, 3)],
                                                       abs=1e-3)
    assert "k -> 0" in out and "kinetic theory eta = 2.4959" in out
    assert main(["study", "viscosity-k", "--cells", "2"]) == 2
    assert "cells = 2: must be an integer >= 4" in capsys.readouterr().err
