"""The multiple-tau correlator against a direct correlation and an Ornstein–Uhlenbeck process
of known correlation time."""

import numpy as np
import pytest

from nanorheo.analysis.correlator import MultipleTau, green_kubo_viscosity, integral
from nanorheo.core.errors import ConfigError


def _ou(n, tau, dt, sigma, seed, components=1):
    """An Ornstein–Uhlenbeck signal: <x(0) x(t)> = sigma^2 exp(-t / tau), exact updates."""
    rg = np.random.default_rng(seed)
    a = np.exp(-dt / tau)
    x = np.empty((n, components))
    x[0] = rg.normal(0, sigma, components)
    noise = rg.normal(0, sigma * np.sqrt(1 - a * a), (n, components))
    for i in range(1, n):
        x[i] = a * x[i - 1] + noise[i]
    return x


def test_level_zero_lags_equal_the_direct_correlation():
    x = np.random.default_rng(0).normal(size=(500, 2))
    c = MultipleTau(dt=0.5, components=2, p=16, m=2, levels=3)
    for v in x:
        c.add(v)
    lags, corr = c.result()
    for j in range(16):
        direct = (x[j:] * x[:len(x) - j]).mean(axis=0)
        assert lags[j] == pytest.approx(0.5 * j)
        np.testing.assert_allclose(corr[j], direct, rtol=1e-12)
    assert np.all(np.diff(lags) > 0)


def test_ou_correlation_and_its_integral():
    """OU with tau = 2, sigma^2 = 3 sampled at dt = 0.05 over 40 000 tau: C(t) = 3 exp(-t/2)
    at coarse lags within 5 % (+ 0.03 absolute), integral to 10 tau within 3 % of
    sigma^2 tau = 6 (the statistical error is ~1 %); green_kubo_viscosity scales it by V/kT."""
    x = _ou(200_000, 2.0, 0.05, np.sqrt(3.0), seed=1, components=3)
    c = MultipleTau(dt=0.05, components=3)
    for v in x:
        c.add(v)
    lags, corr = c.result()
    mean = corr.mean(axis=1)
    for t in (0.0, 0.4, 1.6, 3.2, 6.4):
        k = int(np.argmin(abs(lags - t)))
        assert mean[k] == pytest.approx(3.0 * np.exp(-lags[k] / 2.0), rel=0.05, abs=0.03)
    assert integral(lags, mean, 20.0) == pytest.approx(6.0, rel=0.03)
    assert green_kubo_viscosity(lags, corr, 10.0, 2.0, 20.0) == pytest.approx(30.0, rel=0.03)


def test_correlator_input_errors():
    with pytest.raises(ConfigError, match="correlator.p = 5: must be a multiple of m = 2"):
        MultipleTau(dt=1.0, p=5)
    with pytest.raises(ConfigError, match="correlator.dt = 0.0: must be > 0"):
        MultipleTau(dt=0.0)
    with pytest.raises(ConfigError, match="green_kubo.t_max = 0.1: must cover at least two"):
        integral(np.array([0.0, 1.0]), np.array([1.0, 0.5]), 0.1)
