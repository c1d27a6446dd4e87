"""Free spheres in Stokes flow (nanorheo.fem.mobility): rotation in shear, reciprocity of the
resistance matrix, fore–aft symmetry of a passing pair, input errors."""

from __future__ import annotations

import numpy as np
import pytest

from nanorheo.core.errors import ConfigError
from nanorheo.fem.mesh import channel
from nanorheo.fem.mobility import free_sphere_motion
from nanorheo.studies.sphere_pair_shear import pair_positions

BOX = (6.0, 6.0, 6.0)
COARSE = {"maxh": 1.5, "sphere_maxh": 0.4}


def _couette(box=BOX):
    wall = 0.5 * box[2]  # shear rate 1
    return {"bottom": (-wall, 0.0, 0.0), "top": (wall, 0.0, 0.0)}


@pytest.fixture(scope="module")
def centred():
    dom = channel(*BOX, centers=[(3.0, 3.0, 3.0)], radius=1.0, **COARSE)
    return free_sphere_motion(dom, boundary_velocity=_couette(), threads=2)


def test_free_sphere_in_shear_rotates_at_half_the_vorticity(centred):
    """u = gamma z e_x has vorticity gamma e_y: a free sphere on the centre plane spins at
    gamma/2 about y and does not translate (walls 2a from its surface, periodic images 4a
    apart: a few per cent)."""
    assert centred.angular_velocity[0, 1] == pytest.approx(0.5, rel=0.03)
    assert np.abs(centred.velocity).max() < 5e-3
    assert np.abs(centred.angular_velocity[0, [0, 2]]).max() < 5e-3


def test_resistance_matrix_is_symmetric_and_dissipative(centred):
    """Lorentz reciprocity: the discrete resistance matrix of the Galerkin system is
    symmetric to solver rounding, and negative definite (the fluid resists every motion)."""
    R = centred.resistance
    assert np.abs(R - R.T).max() < 1e-8 * np.abs(R).max()
    assert np.linalg.eigvalsh(0.5 * (R + R.T)).max() < 0


def test_passing_pair_is_fore_aft_symmetric():
    """Stokes reversibility: the mirror configuration x -> -x has the same relative x-velocity
    and the opposite relative z-velocity (the meshes differ: to discretization error)."""
    box = (10.0, 6.0, 6.0)
    rel = []
    for sep in (-2.5, 2.5):
        dom = channel(*box, centers=pair_positions(sep, 1.5, box), radius=1.0, **COARSE)
        m = free_sphere_motion(dom, boundary_velocity=_couette(box), threads=2)
        rel.append(m.velocity[1] - m.velocity[0])
    (ux_a, _, uz_a), (ux_b, _, uz_b) = rel
    assert ux_a == pytest.approx(ux_b, rel=0.02)
    assert abs(uz_a) > 0.01  # the spheres do deflect each other
    assert uz_a == pytest.approx(-uz_b, rel=0.05)


def test_bad_input_is_rejected():
    with pytest.raises(ConfigError, match=r"centers\[1\]"):
        channel(*BOX, centers=[(3, 3, 3), (4.5, 3, 3)], radius=1.0, **COARSE)
    with pytest.raises(ConfigError, match=r"centers\[0\]"):
        channel(*BOX, centers=[(3, 3, 0.8)], radius=1.0, **COARSE)
    dom = channel(*BOX, centers=[(3.0, 3.0, 3.0)], radius=1.0, **COARSE)
    with pytest.raises(ConfigError, match="boundary_velocity"):
        free_sphere_motion(dom, boundary_velocity={"sphere0": (1.0, 0.0, 0.0)})
    with pytest.raises(ConfigError, match="external_force"):
        free_sphere_motion(dom, external_force=np.zeros((2, 3)))


def test_pair_in_shear_checks_its_health_after_every_solve():
    """Each mobility solve of the NS/DEM pair is checked: finite, R symmetric and negative
    definite, spheres apart and inside the channel; a broken solve stops the run."""
    from nanorheo.health import HealthStop
    from nanorheo.studies.sphere_pair_shear import PairInShear

    box = (10.0, 6.0, 6.0)
    pair = PairInShear(pair_positions(-3.0, 1.5, box), box=box, **COARSE, threads=2)
    pair.velocities(pair.centers)
    report = pair.health.report(pair)
    assert report["status"] == "ok", report
    checks = {c["name"]: c for c in report["checks"]}
    assert checks["resistance-symmetry"]["measured"] < 1e-8
    assert checks["sphere-overlap"]["measured"] == 0.0
    broken = pair.motion.resistance.copy()
    broken[0, 1] += 0.1 * np.abs(broken).max()
    pair.motion.resistance = broken
    with pytest.raises(HealthStop, match="health check 'resistance-symmetry' failed at step 2"):
        pair.health.act(pair, 2)
    pair.motion.velocity[1, 0] = np.nan
    with pytest.raises(HealthStop, match="'finite' failed at step 3: 1 > stop bound 0 .*"
                       "velocity of sphere 1"):
        pair.health.act(pair, 3)
