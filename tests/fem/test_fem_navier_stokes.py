"""Steady Navier–Stokes by Newton (nanorheo.fem.navier_stokes): exact solutions with
convection, quadratic convergence, the isolated-sphere drag, symmetry planes, input errors."""

from __future__ import annotations

import math

import pytest

from nanorheo.core.errors import ConfigError
from nanorheo.fem import reference as ref
from nanorheo.fem.mesh import (
    channel,
    sphere_in_uniform_flow,
    spherical_shell,
    symmetric_cubic_cell,
)
from nanorheo.fem.navier_stokes import has_outflow, solve_navier_stokes
from nanorheo.fem.projection import ProjectionSolver
from nanorheo.fem.spaces import ngsolve
from nanorheo.fem.stokes import solve_stokes
from nanorheo.studies import drag_array, sphere_drag


def _profile_error(flow, exact) -> float:
    ng = ngsolve()
    mesh = flow.domain.mesh
    err = ng.Integrate((flow.velocity[0] - exact) ** 2, mesh) ** 0.5
    return err / ng.Integrate(exact ** 2, mesh) ** 0.5


def test_poiseuille_with_convection_is_exact():
    """u = (u(z), 0, 0) makes (grad u) u vanish: Newton must return the Stokes parabola in a
    periodic channel (pressure fixed by the mean-zero multiplier)."""
    ng = ngsolve()
    dom = channel(maxh=0.5)
    flow = solve_navier_stokes(dom, viscosity=0.05, body_force=(1.0, 0.0, 0.0), threads=2)
    exact = ng.z * (1.0 - ng.z) / (2 * 0.05)  # g z (H - z) / (2 mu)
    assert _profile_error(flow, exact) < 1e-9
    assert flow.info["newton_steps"] <= 3


def test_couette_between_two_moving_walls():
    """Both walls move (the boundary-velocity lift sets every named wall, not just the last):
    a linear profile, exact in P2, for Stokes and for Navier–Stokes."""
    ng = ngsolve()
    dom = channel(maxh=0.5)
    walls = {"bottom": (-1.0, 0.0, 0.0), "top": (1.0, 0.0, 0.0)}
    exact = 2.0 * ng.z - 1.0
    # one thread: with two, this solve's MinRes took 81–2383 iterations from run to run (and
    # once, under load, over 20 000); with one, 264 every time (docs/fem.md, "Threads")
    for flow in (solve_stokes(dom, body_force=(0.0, 0.0, 0.0), boundary_velocity=walls,
                              threads=1),
                 solve_navier_stokes(dom, viscosity=0.1, boundary_velocity=walls, threads=1)):
        assert _profile_error(flow, exact) < 1e-8


def test_newton_converges_quadratically_in_a_closed_shell():
    """Rotating sphere in a fixed shell at Re ~ 10 (no outflow: multiplier): the updates fall
    quadratically, and at density 0 the torque is the Stokes one of the coupled solver."""
    ng = ngsolve()
    dom = spherical_shell(0.5, 2.0, maxh=0.5, inner_maxh=0.2)
    assert not has_outflow(dom)
    spin = {"sphere0": ng.CF((-ng.y, ng.x, 0.0))}
    flow = solve_navier_stokes(dom, viscosity=0.05, boundary_velocity=spin, threads=2)
    steps = flow.info["newton_updates"]
    assert steps[-1] < 1e-10
    # quadratic: each late update at most ~ C x the square of the previous one
    assert steps[-1] < 10 * steps[-2] ** 1.7
    stokes_ns = solve_navier_stokes(dom, viscosity=1.0, density=0.0, boundary_velocity=spin,
                                    threads=2)
    stokes = solve_stokes(dom, body_force=(0.0, 0.0, 0.0), boundary_velocity=spin, threads=2)
    tz_ns, tz = stokes_ns.forces()[0].torque[2], stokes.forces()[0].torque[2]
    assert tz_ns == pytest.approx(tz, rel=1e-6)  # MinRes stops at 1e-10 (preconditioned)
    # inertia changes the torque only slightly at this Re (secondary flow), and not its sign
    assert flow.forces()[0].torque[2] / 0.05 == pytest.approx(tz, rel=0.05)


@pytest.fixture(scope="module")
def small_sphere_domain():
    return sphere_in_uniform_flow(0.5, upstream=8, downstream=16, half_width=8,
                                  sphere_maxh=0.15, wake_maxh=0.5, maxh=3.0, wake_length=4.0)


def test_isolated_sphere_drag_at_re_10(small_sphere_domain):
    """Coarse, small box (the study uses a larger one): C_D(Re = 10) within 4 % of the
    Clift–Grace–Weber curve (confinement raises it), above Schiller–Naumann, and the quarter
    domain's residual force matches its traction integral within 2 %."""
    flow = solve_navier_stokes(small_sphere_domain, viscosity=0.1,
                               boundary_velocity={"inlet": (1.0, 0.0, 0.0)}, threads=2)
    cd = sphere_drag.drag_coefficient(flow)
    assert cd == pytest.approx(ref.clift_grace_weber_cd(10.0), rel=0.04)
    assert cd > ref.schiller_naumann_cd(10.0)
    traction = 4 * flow.traction_forces()[0].force[0] / (0.5 * math.pi * 0.25)
    assert traction == pytest.approx(cd, rel=0.02)


def test_continuation_path_and_correlations():
    assert sphere_drag.continuation_path([1, 10, 100]) == pytest.approx(
        [1, 10 ** 0.5, 10, 10 ** 1.5, 100])
    assert sphere_drag.continuation_path([0.5, 2]) == pytest.approx([0.5, 1.0, 2.0])
    assert ref.clift_grace_weber_cd(100.0) == pytest.approx(1.087, abs=2e-3)
    assert ref.clift_grace_weber_cd(1e-3) == pytest.approx(24e3 + 3 / 16)
    # the two branches meet at Re = 20 within 1 %
    assert ref.clift_grace_weber_cd(20.0) == pytest.approx(
        24 / 20 * (1 + 0.1935 * 20 ** 0.6305), rel=0.01)
    with pytest.raises(ValueError, match="260"):
        ref.clift_grace_weber_cd(300.0)


def test_bad_input_is_rejected(small_sphere_domain):
    with pytest.raises(ConfigError, match="upstream"):
        sphere_in_uniform_flow(0.5, upstream=1.0)
    with pytest.raises(ConfigError, match="wake_maxh"):
        sphere_in_uniform_flow(0.5, sphere_maxh=0.2, wake_maxh=0.1)
    with pytest.raises(ConfigError, match="viscosity"):
        solve_navier_stokes(small_sphere_domain, viscosity=0.0)
    with pytest.raises(ConfigError, match="reynolds"):
        sphere_drag.sphere_drag([500.0])
    with pytest.raises(ConfigError, match="geometry"):
        sphere_drag.sphere_drag([1.0], box=3)
    # the componentwise preconditioners cannot take slip planes: a clear refusal
    with pytest.raises(ConfigError, match="domain.slip"):
        solve_stokes(small_sphere_domain)
    with pytest.raises(ConfigError, match="domain.slip"):
        ProjectionSolver(small_sphere_domain, dt=0.1)


def test_symmetry_plane_cell_gives_the_array_drag():
    """The octant of the simple cubic cell (mirror planes, reversed-mirror planes with free
    normal traction) reproduces Zick & Homsy's K = 4.292 at c = 0.125 (+0.72 % at this h,
    +0.15 % at h = 0.07) with an eighth of the unknowns; Stokes needs one linear solve."""
    dom = symmetric_cubic_cell(0.125, maxh=0.1)
    assert dom.copies == 8 and has_outflow(dom)
    flow = solve_navier_stokes(dom, viscosity=1.0, density=0.0, body_force=(1.0, 0.0, 0.0),
                               threads=2)
    assert flow.info["newton_steps"] == 1
    assert drag_array.drag_coefficient(flow) == pytest.approx(4.292, rel=0.01)
    # discrete momentum balance: the eighth of the sphere takes the body force on the
    # eighth of the fluid (the symmetry planes carry no x-traction), to solver rounding
    assert flow.forces()[0].force[0] == pytest.approx(dom.fluid_volume, rel=1e-9)


def test_cli_rejects_bad_study_input(capsys):
    from nanorheo.cli import main

    assert main(["study", "sphere-drag", "--re", "500"]) != 0
    assert "reynolds = 500.0: must lie in (0, 200]" in capsys.readouterr().err
    assert main(["study", "sphere-drag", "--re", "1,x"]) != 0
    assert "--re" in capsys.readouterr().err
    assert main(["study", "pair-shear", "--offset", "9"]) != 0
    assert "offset = 9.0" in capsys.readouterr().err


def test_octant_convergence_study_matches_the_periodic_cell():
    """The refinement study on the symmetry-plane octant (one direct solve per level): the
    same K as the whole periodic cell at h = 0.1 (10.1722, docs/fem.md) within 0.1 %, errors
    falling with h at an order above 2 (measured 2.69; 3.41 with a fourth level)."""
    res = drag_array.convergence(c=0.27, maxh=0.4, levels=3, cell="octant", threads=2)
    assert [r["h"] for r in res["levels"]] == [0.4, 0.2, 0.1]
    assert res["levels"][-1]["K"] == pytest.approx(10.1722, rel=1e-3)
    errors = [r["error_vs_extrapolated"] for r in res["levels"]]
    assert errors[0] > errors[1] > errors[2]
    assert 2.0 < res["order"] < 3.5
    with pytest.raises(ConfigError, match="cell"):
        drag_array.convergence(cell="cube")
