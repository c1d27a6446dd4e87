"""Analysis: slab profiles, gradient fits, block errors, Müller-Plathe swaps (vs naive twins)."""

import numpy as np
import pytest
from inputs import compute_one_type, one_type_pair

from nanorheo import Box, Simulation, force
from nanorheo.analysis import _kernels
from nanorheo.analysis.blocks import block_mean, blocked_jackknife_ratio, jackknife_ratio
from nanorheo.analysis.viscosity import branch_gradients, branch_windows
from nanorheo.core.errors import ConfigError
from nanorheo.srd import SRDIntegrator
from nanorheo.srd.build import random_fluid
from nanorheo.srd.shear import MullerPlathe


def test_slab_sums_match_naive():
    rg = np.random.default_rng(1)
    x = rg.random((5000, 3)) * [3, 4, 10]
    v = rg.normal(size=(5000, 3))
    sums, counts = np.zeros(7), np.zeros(7, dtype=np.int64)
    _kernels.slab_sums(x, v, 0, 2, 10.0, 7, 64, sums, counts)
    k = np.floor(x[:, 2] / 10 * 7).astype(int)
    np.testing.assert_allclose(sums, np.bincount(k, v[:, 0], 7), rtol=1e-12, atol=1e-12)
    assert counts.tolist() == np.bincount(k, minlength=7).tolist()


def test_branch_gradients_of_exact_profile():
    n = 20
    z = (np.arange(n) + 0.5) * 1.0
    g = 0.37
    # triangular profile, minimum at slab 0 centre, maximum at slab n/2 centre
    prof = np.where(np.arange(n) <= n // 2, -2 + g * (z - z[0]), -2 + g * (z[-1] + 1 - z + z[0]))
    assert branch_gradients(prof, z, exclude=1) == pytest.approx(g, rel=1e-12)
    assert branch_gradients(prof, z, exclude=0) == pytest.approx(g, rel=1e-12)


def test_branch_windows_weigh_a_pair_by_its_branch():
    """A pair inside the lower fitted branch adds z F_x / (2 V_lower) to the windowed virial,
    one inside the upper branch minus that over V_upper, one whose segment is half inside a
    branch half of it; the windows' edges are the fitted slabs' (``branch_gradients``)."""
    box = Box(10.0, 10.0, 24.0)
    windows = branch_windows(12, 1, box.lengths)
    np.testing.assert_allclose(windows[:, :2], [[4.0, 10.0], [16.0, 22.0]])
    def virial(z_low, windowed):
        x = np.array([[5.0, 5.0, z_low], [5.6, 5.0, z_low + 0.6]])
        pot = one_type_pair(force.WCA, 1.2, 0.1, epsilon=1.0, sigma_add=0.0)
        return compute_one_type(pot, x, 0.5, box, windows if windowed else None)[2].sum()

    plain = virial(6.0, False)
    assert plain > 0  # a repelling pair along (1, 0, 1): z_ij F_x,ij > 0
    v_lower, v_upper = 100.0 * 6.0, 100.0 * 6.0
    assert virial(6.0, True) == pytest.approx(plain / (2 * v_lower), rel=1e-12)
    assert virial(18.0, True) == pytest.approx(-plain / (2 * v_upper), rel=1e-12)
    assert virial(3.7, True) == pytest.approx(0.5 * plain / (2 * v_lower), rel=1e-12)
    assert virial(12.5, True) == 0.0  # between the branches (the middle swap slab)


def test_jackknife_ratio_matches_naive_and_blocking_is_conservative():
    rg = np.random.default_rng(2)
    a = 3 + rg.normal(size=40)
    b = 1.5 + 0.1 * rg.normal(size=40)
    est, err = jackknife_ratio(a, b)
    loo = np.array([np.delete(a, i).mean() / np.delete(b, i).mean() for i in range(40)])
    assert est == pytest.approx(a.mean() / b.mean())
    assert err == pytest.approx(np.sqrt(39 / 40 * ((loo - loo.mean()) ** 2).sum()))
    assert blocked_jackknife_ratio(a, b)[1] >= err
    # strongly correlated blocks (a slow drift): blocking must raise the error
    drift = np.repeat(rg.normal(size=5), 8)
    est2, err2 = blocked_jackknife_ratio(a * 0 + 3 + drift, b * 0 + 1.5)
    assert err2 > 1.5 * jackknife_ratio(a * 0 + 3 + drift, b * 0 + 1.5)[1]
    m, e = block_mean([1.0, 2.0, 3.0])
    assert (m, e) == (2.0, pytest.approx(np.std([1, 2, 3], ddof=1) / np.sqrt(3)))


def test_muller_plathe_swaps_extremes_and_conserves():
    st = random_fluid(Box(6, 6, 12), 5, seed=4)
    sim = Simulation(st, seed=4)
    sim.operations.integrator = SRDIntegrator(dt=0.1)
    mp = MullerPlathe(period=1, swaps=3, slabs=12)
    sim.operations.updaters.append(mp)
    sim._attach()
    v0 = st.velocities.copy()
    z = st.positions[:, 2]
    slab_a = np.flatnonzero(z < 1.0)
    slab_b = np.flatnonzero((z >= 6.0) & (z < 7.0))
    top_a = slab_a[np.argsort(-v0[slab_a, 0], kind="stable")[:3]]
    top_b = slab_b[np.argsort(v0[slab_b, 0], kind="stable")[:3]]
    p0, e0 = st.momentum(), st.kinetic_energy()
    mp.act(sim, 1)
    assert np.array_equal(st.velocities[top_a, 0], v0[top_b, 0])
    assert np.array_equal(st.velocities[top_b, 0], v0[top_a, 0])
    changed = np.flatnonzero((st.velocities != v0).any(axis=1))
    assert sorted(changed) == sorted([*top_a, *top_b])
    np.testing.assert_allclose(st.momentum(), p0, atol=1e-12)
    assert st.kinetic_energy() == pytest.approx(e0, rel=1e-15)
    assert mp.transferred == pytest.approx((v0[top_a, 0] - v0[top_b, 0]).sum())


def test_muller_plathe_bad_input():
    with pytest.raises(ConfigError, match="shear.slabs = 7: must be an even integer"):
        MullerPlathe(1, slabs=7)
    with pytest.raises(ConfigError, match="shear.axes"):
        MullerPlathe(1, flow_axis="z", gradient_axis="z")
