"""Lees–Edwards boundaries of the SRD fluid: kernels against hand and naive results, momentum
in the sheared frame, the imposed profile and the viscosity of a short run."""

import math

import naive
import numpy as np
import pytest
from test_srd_kernels import NO_WALLS, Work

from nanorheo import Box, Species, State
from nanorheo.core import rng
from nanorheo.core.cells import CellGrid
from nanorheo.io import config as cfg
from nanorheo.run import srd_shear
from nanorheo.srd import _kernels as K
from nanorheo.validate.srd import restart_identical, threads_identical


def test_offset_wraps_into_the_box():
    box = Box(10.0, 10.0, 20.0, shear_rate=0.05)
    assert box.shear_velocity == 1.0 and box.sheared
    assert box.offset_at(25.0) == pytest.approx(5.0)
    assert box.set_time(25.0) == box.shear_offset == box.offset_at(25.0)
    assert 0.0 <= Box(10.0, 10.0, 20.0, shear_rate=-0.05).offset_at(25.0) < 10.0
    assert Box(10.0, 10.0, 20.0).set_time(25.0) == 0.0
    with pytest.raises(Exception, match="shear.rate = inf: must be finite"):
        Box(1.0, 1.0, 1.0, shear_rate=float("inf"))


def _stream_one(x, v, delta, U, L=(6.0, 6.0, 6.0)):
    x, v = np.array([x], float), np.array([v], float)
    img = np.zeros((1, 3), dtype=np.int32)
    cell = np.zeros(1, dtype=np.int32)
    data = np.zeros((1, K.CELL_DATA_COLS))
    data[0, [3, 7, 11]] = 1.0  # identity collision
    le = np.zeros(1, dtype=np.int8)
    g = CellGrid(Box(*L), 1.0)
    K.rotate_stream_bin(x, v, img, cell, data, 0.1, *L, 1.0, *g.offsets(None), g.tables,
                        False, 0.0, 0.0, np.zeros(0), le, U, delta)
    return x[0], v[0], img[0], le[0]


def test_crossing_the_sheared_boundary_by_hand():
    # up through z = Lz: z - Lz, x - delta (wrapped), v_x - U; image count +1
    x, v, img, _ = _stream_one((1.0, 2.0, 5.95), (0.5, 0.0, 1.0), delta=2.5, U=0.3)
    np.testing.assert_allclose(x, ((1.05 - 2.5) % 6.0, 2.0, 0.05), atol=1e-12)
    np.testing.assert_allclose(v, (0.2, 0.0, 1.0), atol=1e-15)
    assert list(img) == [-1, 0, 1]
    # down through z = 0: + delta, + U
    x, v, img, _ = _stream_one((1.0, 2.0, 0.05), (0.5, 0.0, -1.0), delta=2.5, U=0.3)
    np.testing.assert_allclose(x, (3.55, 2.0, 5.95), atol=1e-12)
    np.testing.assert_allclose(v, (0.8, 0.0, -1.0), atol=1e-15)
    assert list(img) == [0, 0, -1]


def _fluid(n=4000, L=(6.0, 5.0, 8.0), seed=3):
    rg = np.random.default_rng(seed)
    box = Box(*L)
    return State(box, rg.random((n, 3)) * box.lengths, rg.normal(0, 1, (n, 3)),
                 species=[Species("srd")])


def test_sheared_binning_matches_naive():
    st = _fluid()
    g = CellGrid(st.box, 1.0)
    shift, delta = np.array([0.3, -0.2, 0.4]), 2.37
    cell = np.empty(st.N, dtype=np.int32)
    le = np.empty(st.N, dtype=np.int8)
    K.le_bin_cells(st.positions, 1.0, *g.offsets(shift), g.tables, st.box.Lx, g.shape[2],
                   delta, cell, le)
    j = np.floor((st.positions[:, 2] - shift[2]) / 1.0).astype(int) + 1
    flag = np.where(j == 0, 1, np.where(j == g.shape[2] + 1, -1, 0))
    np.testing.assert_array_equal(le, flag)
    assert (flag == 1).sum() > 100  # the bottom layer below the shifted grid is populated
    moved = st.positions.copy()
    moved[:, 0] = (moved[:, 0] + flag * delta) % st.box.Lx
    np.testing.assert_array_equal(cell, naive.bin_cells(moved, shift, 1.0, g.shape))


def test_collision_conserves_momentum_and_energy_in_the_sheared_frame():
    """Each cell conserves the momentum and energy of its members' image-frame velocities
    v + s U e_x; the lab-frame total momentum is therefore conserved too."""
    st = _fluid(L=(6.0, 6.0, 6.0), n=5000)
    g = CellGrid(st.box, 1.0)
    shift, delta, U = np.array([0.1, 0.25, 0.45]), 1.7, 0.4
    w = Work(g.ncells, st.N)
    le = np.empty(st.N, dtype=np.int8)
    K.le_bin_cells(st.positions, 1.0, *g.offsets(shift), g.tables, 6.0, 6, delta, w.cell, le)
    cell = w.cell.copy()
    v0 = st.velocities + np.outer(le, (U, 0, 0))
    K.collide_cells(st.velocities, w.cell, w.partial, w.touched, w.counts, w.data, w.block_max,
                    rng.key(1, 0, rng.STREAM_ROTATION), rng.key(1, 0, rng.STREAM_THERMOSTAT),
                    K.RULE_RANDOM_AXIS, 0.0, 1.0, K.THERMO_NONE, 1.0, *NO_WALLS, le, U)
    p_lab = st.velocities.sum(0)
    K.rotate_stream_bin(st.positions, st.velocities, st.images, w.cell, w.data, 0.0, 6.0, 6.0,
                        6.0, 1.0, *g.offsets(shift), g.tables, False, 0.0, 0.0, np.zeros(0),
                        le.copy(), U, delta)
    v1 = st.velocities + np.outer(le, (U, 0, 0))
    n = g.ncells
    for d in range(3):
        np.testing.assert_allclose(np.bincount(cell, v1[:, d], n), np.bincount(cell, v0[:, d], n),
                                   rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.bincount(cell, (v1**2).sum(1), n),
                               np.bincount(cell, (v0**2).sum(1), n), rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(st.velocities.sum(0), p_lab, atol=1e-10)
    assert np.abs(v1 - v0).max() > 0.1  # the collision did something


LE = {"system": {"cells": [8, 8, 16]}, "srd": {"thermostat": "profile"},
      "shear": {"method": "lees-edwards", "shear_rate": 0.05, "slabs": 16},
      "run": {"equilibration_steps": 500, "production_steps": 4000, "blocks": 4,
              "trajectory_every": 0, "checkpoint_every": 0}}


def test_short_run_has_the_imposed_profile_and_a_sound_viscosity():
    res = srd_shear.run(cfg.parse(LE), None, progress=False)
    m = res["measured"]
    g = m["profile_shear_rate"]
    assert abs(g["value"] - 0.05) < 5 * g["stderr"] + 0.002
    eta, theory = m["viscosity"], res["theory"]["eta"]
    assert abs(eta["value"] - theory) < 4 * eta["stderr"] + 0.1 * theory
    assert m["kinetic"]["value"] + m["collisional"]["value"] == pytest.approx(eta["value"])
    assert abs(res["final_state"]["kT"] - (1 + 0.05**2 * 16**2 / 36)) < 0.01  # + flow energy
    assert math.isfinite(m["collisional"]["stderr"])


SHORT_LE = {"system": {"cells": [6, 6, 12]}, "srd": {"thermostat": "profile"},
            "shear": {"method": "lees-edwards", "shear_rate": 0.05, "slabs": 12},
            "run": {"equilibration_steps": 100, "production_steps": 400, "blocks": 4}}


def test_lees_edwards_bit_identical_for_threads_and_restart(tmp_path):
    config = cfg.parse(SHORT_LE)
    assert threads_identical(config).passed
    assert restart_identical(tmp_path, config).passed


def test_profile_thermostat_kernel_matches_numpy():
    """The profile thermostat's kernel against the plain numpy form: velocities relative to
    u_x = rate (z - Lz/2), less their mean, rescaled to 3/2 (N - 1) kT; momentum unchanged."""
    from nanorheo.srd._kernels import SUM_CHUNKS, profile_rescale

    rg = np.random.default_rng(7)
    x = rg.random((5001, 3)) * np.array([8.0, 8.0, 12.0])
    v = rg.normal(0.1, 1.3, (5001, 3))
    rate, lz, kT = 0.07, 12.0, 0.8
    c = v.copy()
    c[:, 0] -= rate * (x[:, 2] - 0.5 * lz)
    mean = c.mean(0)
    f = np.sqrt(1.5 * (len(v) - 1) * kT / (0.5 * ((c - mean) ** 2).sum()))
    want = mean + f * (c - mean)
    want[:, 0] += rate * (x[:, 2] - 0.5 * lz)
    got = v.copy()
    assert profile_rescale(x, got, rate, lz, kT, SUM_CHUNKS) == pytest.approx(f, rel=1e-13)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(got.sum(0), v.sum(0), rtol=1e-10)


def test_sheared_kinetic_flux_matches_numpy():
    from nanorheo.analysis._kernels import sheared_kinetic_flux

    rg = np.random.default_rng(8)
    x = rg.random((3001, 3)) * 10.0
    v = rg.normal(0, 1, (3001, 3))
    rate, lz, dt = 0.05, 10.0, 0.1
    mid = x[:, 2] - 0.5 * dt * v[:, 2]
    want = float((v[:, 0] - rate * (mid - 0.5 * lz)) @ v[:, 2])
    assert sheared_kinetic_flux(x, v, rate, lz, dt, 16) == pytest.approx(want, rel=1e-12)
