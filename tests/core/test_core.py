"""Core objects: box, state, triggers, counter-based RNG, simulation plumbing."""

import math

import numba
import numpy as np
import pytest
from scipy import stats

import nanorheo
from nanorheo import After, Box, On, Periodic, Simulation, Species, State
from nanorheo.core import rng, units
from nanorheo.core.errors import ConfigError


def test_box_wrap_counts_images_and_unwraps():
    box = Box(2.0, 3.0, 4.0)
    x = np.array([[2.5, -0.5, 9.0], [-4.1, 3.0, 0.0], [1.0, 1.0, -1e-17]])
    orig = x.copy()
    img = np.zeros((3, 3), dtype=np.int32)
    box.wrap(x, img)
    assert ((x >= 0) & (x < box.lengths)).all()
    np.testing.assert_allclose(box.unwrap(x, img), orig, atol=1e-15)
    assert img.tolist() == [[1, -1, 2], [-3, 1, 0], [0, 0, 0]]  # -1e-17 rounds onto 0


def test_box_rejects_bad_lengths():
    with pytest.raises(ConfigError, match=r"box.Ly = -1.0: must be > 0"):
        Box(1.0, -1.0, 1.0)


def test_state_validation_and_permutation():
    box = Box(5, 5, 5)
    with pytest.raises(ConfigError, match="velocities.shape"):
        State(box, np.zeros((4, 3)), np.zeros((3, 3)))
    v = np.zeros((2, 3))
    v[1, 0] = np.nan
    with pytest.raises(ConfigError, match="particle id 1.: must be finite"):
        State(box, np.zeros((2, 3)), v)
    with pytest.raises(ConfigError, match=r"species\[x\].mass = 0"):
        Species("x", mass=0)
    rg = np.random.default_rng(0)
    st = State(box, rg.random((10, 3)) * 5, rg.normal(size=(10, 3)),
               species=[Species("a", 1.0), Species("b", 3.0)],
               typeid=np.array([0, 1] * 5))
    p, e = st.momentum(), st.kinetic_energy()
    order = rg.permutation(10)
    st.permute(order)
    assert st.ids.tolist() == order.tolist()
    np.testing.assert_allclose(st.momentum(), p, rtol=1e-14)
    assert st.kinetic_energy() == pytest.approx(e, rel=1e-14)
    assert st.ids[st.order_by_id()].tolist() == list(range(10))


def test_triggers():
    assert [t for t in range(12) if Periodic(4, phase=2)(t)] == [2, 6, 10]
    assert [t for t in range(5) if After(2)(t)] == [3, 4]
    assert [t for t in range(5) if On(3)(t)] == [3]
    assert [t for t in range(10) if (Periodic(2) & After(4))(t)] == [6, 8]
    with pytest.raises(ConfigError, match="trigger.period = 0"):
        Periodic(0)


def test_rng_is_a_pure_function_of_its_counters():
    a, b = np.empty(1000), np.empty(1000)
    rng.fill_uniform(5, 10, 2, a)
    rng.fill_uniform(5, 10, 2, b)
    assert np.array_equal(a, b)
    for args in ((6, 10, 2), (5, 11, 2), (5, 10, 3)):
        rng.fill_uniform(*args, b)
        assert not np.allclose(a, b)
        assert abs(np.corrcoef(a, b)[0, 1]) < 0.15  # 1000 samples: |r| < ~5 sigma


def test_rng_uniform_and_normal_distributions():
    n = 200_000
    u = np.empty(n)
    rng.fill_uniform(1, 0, 1, u)
    assert ((u >= 0) & (u < 1)).all()
    counts, _ = np.histogram(u, bins=50, range=(0, 1))
    assert stats.chisquare(counts).pvalue > 1e-4
    z = np.empty(n)
    rng.fill_normal(1, 0, 1, z)
    assert stats.kstest(z, "norm").pvalue > 1e-4
    # serial correlation between neighbouring indices
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 5 / math.sqrt(n)


def test_rng_gamma_moments():
    @numba.njit
    def draws(shape, n):
        key = rng.make_key(9, 3, rng.STREAM_THERMOSTAT)
        out = np.empty(n)
        for i in range(n):
            out[i] = rng.gamma(key, i, 0, shape)
        return out

    for shape in (0.5, 1.5, 6.0, 30.0):  # 0.5: the SRD+a pair cell
        x = draws(shape, 100_000)
        assert stats.kstest(x, "gamma", args=(shape,)).pvalue > 1e-4


def test_units():
    assert units.to_si("195 nm", "m") == pytest.approx(1.95e-7)
    assert units.to_si(units.quantity(298, "K"), "K") == 298


def test_simulation_needs_integrator_and_warns_without_seed():
    st = State(Box(2, 2, 2), np.zeros((2, 3)), np.zeros((2, 3)))
    with pytest.warns(UserWarning, match="no seed given"):
        sim = Simulation(st)
    with pytest.raises(ConfigError, match="operations.integrator"):
        sim.run(1)
    with pytest.raises(ConfigError, match="threads = 0"):
        Simulation(st, seed=1, threads=0)


def test_version():
    assert nanorheo.__version__
