"""No-slip walls: bounce-back kinematics, conservation, Couette flow, determinism."""

import numpy as np
import pytest
from numba import njit

from nanorheo import Box, Simulation
from nanorheo.io import config as cfg
from nanorheo.run import srd_shear
from nanorheo.srd import SRDIntegrator, _kernels
from nanorheo.srd.build import random_fluid
from nanorheo.srd.walls import Walls


@njit
def _bounce(x0, y0, z0, vx, vy, vz, dt, lz, ub, ut):
    return _kernels._bounce_back(x0, y0, z0, vx, vy, vz, dt, lz, ub, ut)


def test_bounce_back_by_hand():
    # hits z = 0 after 0.05 of a 0.1 step; v -> 2 u_wall - v with u_wall = (0.3, 0, 0)
    px, py, pz, vx, vy, vz, dp = _bounce(1.0, 2.0, 0.05, 0.2, -0.4, -1.0, 0.1, 5.0, 0.3, -7.0)
    assert (vx, vy, vz) == pytest.approx((0.4, 0.4, 1.0), abs=1e-15)
    assert (px, py, pz) == pytest.approx((1.0 + 0.2 * 0.05 + 0.4 * 0.05, 2.0, 0.05), abs=1e-15)
    assert dp == pytest.approx(-(0.4 - 0.2))  # bottom wall counted negative
    # top wall at lz = 5: from 4.9 with vz = 3 -> impact after 1/30, then back down
    px, py, pz, vx, vy, vz, dp = _bounce(0.0, 0.0, 4.9, 1.0, 0.0, 3.0, 0.1, 5.0, 0.0, 0.5)
    assert (vx, vz) == pytest.approx((0.0, -3.0))
    assert pz == pytest.approx(5.0 - 3.0 * (0.1 - 0.1 / 3.0))
    assert dp == pytest.approx(0.0 - 1.0)
    # no wall crossed: plain streaming
    assert _bounce(0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.1, 5.0, 9.0, 9.0)[:3] == \
        pytest.approx((0.1, 0.1, 1.1))


def test_resting_walls_conserve_energy_and_keep_particles_inside():
    st = random_fluid(Box(6, 5, 8), 5, seed=2)
    sim = Simulation(st, seed=2)
    sim.operations.integrator = SRDIntegrator(dt=0.3, walls=Walls(0.0, 0.0, virtual_density=0))
    e0 = st.kinetic_energy()
    sim.run(300, progress=False)
    assert st.kinetic_energy() == pytest.approx(e0, rel=1e-12)
    z = st.positions[:, 2]
    assert z.min() >= 0.0 and z.max() <= 8.0
    assert (st.images[:, 2] == 0).all()
    assert sim.operations.integrator.wall_momentum() != 0.0  # walls did exchange momentum


def test_walls_moving_together_drag_the_fluid_along():
    st = random_fluid(Box(4, 4, 6), 5, seed=5)
    sim = Simulation(st, seed=5)
    sim.operations.integrator = SRDIntegrator(dt=0.5, walls=Walls(0.7, 0.7))
    sim.run(1500, progress=False)
    # momentum relaxation time ~ Lz^2 / nu ~ 36 / 0.5 tau, the run is 750 tau
    vx = st.velocities[:, 0].mean()
    assert vx == pytest.approx(0.7, abs=5 * np.sqrt(1.0 / st.N) + 0.02)


COUETTE = {"system": {"cells": [6, 6, 12]},
           "shear": {"method": "couette", "wall_velocity": 1.2, "slabs": 12},
           "run": {"equilibration_steps": 2000, "production_steps": 8000, "blocks": 8,
                   "trajectory_every": 0, "checkpoint_every": 0}}


def test_short_couette_run_is_no_slip_and_near_theory():
    res = srd_shear.run(cfg.parse(COUETTE), None, progress=False)
    m = res["measured"]
    for side in ("slip_bottom", "slip_top"):
        assert abs(m[side]["value"]) < 5 * m[side]["stderr"] + 0.01, m[side]
    r = m["viscosity_over_theory"]
    assert abs(r["value"] - 1) < 5 * r["stderr"] + 0.05, r
    assert m["shear_rate"]["value"] == pytest.approx(1.2 / 12, rel=0.1)


def test_couette_restart_and_threads_bit_identical(tmp_path):
    config = cfg.parse({**COUETTE, "run": {**COUETTE["run"], "production_steps": 800,
                                           "equilibration_steps": 100}})
    finals = []
    for threads in (1, 2):
        job = srd_shear.build(config, threads=threads)
        job.sim.run(job.total_steps, progress=False)
        finals.append((job.sim.state.velocities[np.argsort(job.sim.state.ids)].copy(),
                       job.integrator.wall_momentum(), list(job.viscosity.flux)))
    first = srd_shear.build(config)
    first.sim.run(333, progress=False)
    from nanorheo.io import checkpoint

    checkpoint.save(tmp_path / "c.npz", first.sim)
    second = srd_shear.build(config)
    checkpoint.load(tmp_path / "c.npz", second.sim)
    second.sim.run(second.total_steps - 333, progress=False)
    st = second.sim.state
    finals.append((st.velocities[np.argsort(st.ids)].copy(), second.integrator.wall_momentum(),
                   list(second.viscosity.flux)))
    for other in finals[1:]:
        assert np.array_equal(finals[0][0], other[0])
        assert finals[0][1] == other[1] and finals[0][2] == other[2]


def test_walls_need_collision_period_one():
    with pytest.raises(ValueError, match="srd.collision_period = 2: must be 1 with walls"):
        SRDIntegrator(dt=0.1, collision_period=2, walls=Walls())
