"""Finite-element flow (nanorheo.fem): exact solutions, momentum balance, Zick & Homsy drag,
projection = coupled at steady state, torque, and the input errors."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from nanorheo.core.errors import ConfigError
from nanorheo.fem import reference as ref
from nanorheo.fem.mesh import (
    channel,
    periodic_spheres,
    simple_cubic_cell,
    spherical_shell,
    symmetric_cubic_cell,
)
from nanorheo.fem.navier_stokes import solve_navier_stokes
from nanorheo.fem.projection import ProjectionSolver
from nanorheo.fem.slip import solve_stokes_slip
from nanorheo.fem.spaces import ngsolve
from nanorheo.fem.stokes import solve_stokes
from nanorheo.srd.colloids import stokes_coefficient
from nanorheo.studies import drag_array, poiseuille
from nanorheo.theory.periodic import periodic_array_factor, periodic_drag
from nanorheo.validate import fem as validate_fem


@pytest.fixture(scope="module")
def cell_0125():
    return simple_cubic_cell(0.125, maxh=0.1)


@pytest.fixture(scope="module")
def coupled_0125(cell_0125):
    return solve_stokes(cell_0125, threads=2)


def test_poiseuille_exact_and_projection_independent_of_dt():
    res = poiseuille.poiseuille(maxh=0.5, dts=(0.02, 0.2), threads=2)
    assert res["coupled"]["velocity_l2_relative_error"] < 1e-9
    assert res["coupled"]["mean_velocity_x"] == pytest.approx(1 / 12, rel=1e-9)
    grads = [p["mean_pressure_gradient_x"] for p in res["projection"]]
    assert np.allclose(grads, -1.0, atol=1e-8)
    assert max(p["velocity_l2_relative_error"] for p in res["projection"]) < 1e-7


def test_residual_force_balances_the_body_force(cell_0125, coupled_0125):
    """Steady periodic flow: all the body force on the fluid ends on the sphere, exactly in
    the discrete balance; the surface-traction integral agrees to discretization error."""
    f = coupled_0125.forces()[0]
    vf = cell_0125.fluid_volume
    assert f.force[0] == pytest.approx(vf, rel=1e-9)
    assert np.abs(f.force[1:]).max() < 1e-9
    t = coupled_0125.traction_forces()[0]
    assert t.force[0] == pytest.approx(vf, rel=0.05)
    assert coupled_0125.drag_per_sphere()[0] == pytest.approx(1.0, rel=1e-4)


def test_drag_c0125_near_zick_homsy(coupled_0125):
    K = drag_array.drag_coefficient(coupled_0125)
    assert abs(K / ref.ZICK_HOMSY_SC[0.125] - 1) < 0.01  # h = 0.1: +0.9 %; h = 0.07: +0.2 %


def test_amg_and_cholesky_preconditioners_agree(cell_0125, coupled_0125):
    amg = solve_stokes(cell_0125, velocity_solver="amg", threads=2)
    assert drag_array.drag_coefficient(amg) == pytest.approx(
        drag_array.drag_coefficient(coupled_0125), rel=1e-7)


def test_projection_steady_state_is_the_coupled_solution():
    domain = simple_cubic_cell(0.125, maxh=0.15)
    K_c = drag_array.drag_coefficient(solve_stokes(domain, threads=2))
    Ks = []
    for dt in (0.02, 0.2):
        flow = ProjectionSolver(domain, dt=dt, body_force=(1, 0, 0), convection=False,
                                threads=2).run_to_steady(tol=1e-8)
        Ks.append(drag_array.drag_coefficient(flow))
        assert flow.divergence_l2() < 0.05
    assert Ks == pytest.approx([K_c, K_c], rel=1e-5)


def test_rotating_sphere_torque():
    check = validate_fem.rotating_sphere(threads=2)
    assert check.passed, check.line()
    assert abs(check.detail["torque"] / check.detail["exact"] - 1) < 0.01


def test_settling_sphere_reaches_the_periodic_stokes_terminal_velocity():
    check = validate_fem.settling_sphere(threads=2, maxh=0.15, steps=80)
    assert check.passed, check.line()
    # momentum balance: at the terminal state the fluid pushes back the net weight
    assert check.detail["history"][-1]["force"][2] == pytest.approx(0.875, rel=2e-3)


def test_two_spheres_share_the_drag():
    """Two equal spheres on a body-centred pattern: each takes half the body force."""
    domain = periodic_spheres([(0.25, 0.25, 0.25), (0.75, 0.75, 0.75)], 0.15, maxh=0.1)
    flow = solve_stokes(domain, threads=2)
    forces = [f.force[0] for f in flow.forces()]
    assert sum(forces) == pytest.approx(domain.fluid_volume, rel=1e-9)
    assert forces[0] == pytest.approx(forces[1], rel=0.02)


def test_reference_formulas():
    # the series and the table agree where both hold
    for c in (0.027, 0.064, 0.125):
        assert ref.sangani_acrivos_sc(c) == pytest.approx(ref.ZICK_HOMSY_SC[c], rel=2e-3)
    assert ref.shell_torque(1.0, 1.0, 1e6, 1.0) == pytest.approx(8 * math.pi)
    assert ref.schiller_naumann_cd(1.0) == pytest.approx(24 * 1.15)
    with pytest.raises(ValueError, match="no reference drag"):
        ref.drag_reference(0.3)


@pytest.mark.parametrize("rule", ["no-slip", "slip"])
def test_pulled_colloid_reference_is_the_fem_drag_of_the_same_periodic_array(rule):
    """The SRD pulled colloid's reference (theory.periodic.periodic_drag: the hydrodynamic force
    at a speed relative to the interstitial fluid, R/L = 1/8 as in the pulled runs) against
    the finite-element flow through the same simple cubic array. P2 with a fine sphere surface:
    0.27 % (no-slip) and 0.23 % (slip) above the formulas (P3 on a finer mesh: +0.003 % and
    -0.03 %); the Zick–Homsy K alone, without the (1 - c)^2 of the other convention, would be
    1.9 % off."""
    x = 0.125
    c = 4 * math.pi / 3 * x**3
    domain = simple_cubic_cell(c, maxh=0.25, sphere_maxh=0.03)
    flow = solve_stokes(domain, threads=2) if rule == "no-slip" else solve_stokes_slip(domain)
    force = flow.forces()[0].force
    assert force[0] == pytest.approx(domain.fluid_volume, rel=1e-3)  # the momentum balance
    interstitial = flow.mean_velocity()[0] * domain.cell_volume / domain.fluid_volume
    slip = rule == "slip"
    assert force[0] / periodic_drag(1.0, x, 1.0, interstitial, slip) == pytest.approx(1, abs=6e-3)
    k_zh = flow.drag_per_sphere()[0] / (stokes_coefficient(rule) * math.pi * x
                                        * flow.mean_velocity()[0])
    assert k_zh == pytest.approx(periodic_array_factor(x, slip=rule == "slip"), rel=6e-3)
    if rule == "slip":  # impermeable, but the fluid slides along the surface
        ng = ngsolve()
        s = domain.spheres[0]
        r = (ng.CF((ng.x, ng.y, ng.z)) - ng.CF(s.center)) / s.radius
        u = flow.velocity
        area = 4 * math.pi * s.radius**2
        surface = ng.ds(definedon=domain.mesh.Boundaries(s.name))
        normal = math.sqrt(ng.Integrate(ng.InnerProduct(u, r) ** 2 * surface, domain.mesh) / area)
        total = math.sqrt(ng.Integrate(ng.InnerProduct(u, u) * surface, domain.mesh) / area)
        assert normal < 1e-3 * interstitial
        assert total > 0.3 * interstitial  # a bubble in uniform flow: |u| = U sin(theta) / 2


@pytest.mark.parametrize("build, field", [
    (lambda: simple_cubic_cell(0.53, maxh=0.1), "volume_fraction"),
    (lambda: simple_cubic_cell(0.0, maxh=0.1), "volume_fraction"),
    (lambda: simple_cubic_cell(0.125, maxh=0.5), "maxh"),
    (lambda: simple_cubic_cell(0.125, maxh=-1.0), "maxh"),
    (lambda: simple_cubic_cell(0.125, maxh=0.1, order=1), "order"),
    (lambda: simple_cubic_cell(0.125, maxh=0.2, sphere_maxh=0.5), "sphere_maxh"),
    (lambda: periodic_spheres([(0.3, 0.5, 0.5), (0.6, 0.5, 0.5)], 0.2, maxh=0.1), "centers[1]"),
    (lambda: periodic_spheres([(0.1, 0.5, 0.5)], 0.2, maxh=0.1), "centers[0]"),
    (lambda: channel(maxh=2.0), "maxh"),
    (lambda: spherical_shell(1.0, 1.01, maxh=0.3), "outer_radius"),
])
def test_bad_geometry_is_rejected(build, field):
    with pytest.raises(ConfigError, match=rf"^{field.replace('[', '.').replace(']', '.')} = "):
        build()


def test_bad_solver_input_is_rejected():
    domain = channel(maxh=0.5)
    with pytest.raises(ConfigError, match="^viscosity = 0.0: must be a positive"):
        solve_stokes(domain, viscosity=0.0)
    with pytest.raises(ConfigError, match="^dt = -0.1: must be a positive"):
        ProjectionSolver(domain, dt=-0.1)
    with pytest.raises(ConfigError, match="^velocity_solver = 'lu'"):
        solve_stokes(domain, velocity_solver="lu")
    with pytest.raises(ConfigError, match="^boundary_velocity = 'lid'"):
        solve_stokes(domain, boundary_velocity={"lid": (1, 0, 0)})


def test_drag_study_writes_table_plot_json(tmp_path):
    res = drag_array.drag_vs_volume_fraction((0.064, 0.216), maxh=0.12, out=tmp_path, threads=2)
    assert [p["c"] for p in res["points"]] == [0.064, 0.216]
    assert res["max_relative_error"] < 0.03
    data = json.loads((tmp_path / "drag_array.json").read_text())
    assert data["points"][1]["K_ref"] == 7.442
    assert (tmp_path / "drag_array.png").stat().st_size > 1000
    assert (tmp_path / "drag_array.csv").read_text().startswith("c,K,K_ref")


def test_convergence_order_from_three_levels():
    res = drag_array.convergence(c=0.27, maxh=0.4, levels=3, threads=2)
    hs = [r["h"] for r in res["levels"]]
    assert hs == [0.4, 0.2, 0.1]
    errors = [r["error_vs_extrapolated"] for r in res["levels"]]
    assert errors[0] > errors[1] > errors[2]
    assert 1.5 < res["order"] < 3.5  # measured 2.56 (docs/fem.md)


def test_cli_validate_and_study(capsys):
    from nanorheo.cli import main

    assert main(["study", "poiseuille", "--maxh", "0.5", "--threads", "2"]) == 0
    assert "projection dt" in capsys.readouterr().out
    assert main(["validate", "fem", "--only", "rotating-sphere", "--threads", "2"]) == 0
    assert "PASS  rotating-sphere-torque" in capsys.readouterr().out
    assert main(["validate", "fem", "--only", "nonsense"]) == 2


def test_fem_threads_give_the_same_flow(cell_0125, coupled_0125):
    one = solve_stokes(cell_0125, threads=1)
    ng = ngsolve()
    diff = ng.GridFunction(one.velocity.space)
    diff.vec.data = one.velocity.vec - coupled_0125.velocity.vec
    assert diff.vec.Norm() < 1e-8 * coupled_0125.velocity.vec.Norm()


# --- MINI element (P1 + quartic cell bubble / P1) ---------------------------------------

@pytest.fixture(scope="module")
def mini_cell():
    return simple_cubic_cell(0.125, maxh=0.15, element="mini")


def test_mini_spaces_have_one_bubble_per_cell_and_a_matching_scalar_space(mini_cell):
    from nanorheo.fem.spaces import flow_spaces

    ng = ngsolve()
    mesh = mini_cell.mesh
    V, Q, S = flow_spaces(mini_cell)
    p1 = ng.H1(mesh, order=1).ndof
    assert Q.ndof == p1
    assert S.ndof == p1 + mesh.ne  # one quartic bubble per tetrahedron
    assert V.ndof == 3 * S.ndof
    # the componentwise preconditioner needs component i of V at offset i * S.ndof
    for el in list(mesh.Elements(ng.VOL))[:20]:
        s_dofs, v_dofs = S.GetDofNrs(el), V.GetDofNrs(el)
        n = len(s_dofs)
        assert n == 5  # 4 vertices + 1 bubble
        for i in range(3):
            assert [d - i * S.ndof for d in v_dofs[i * n:(i + 1) * n]] == list(s_dofs)


@pytest.fixture(scope="module")
def mini_flow(mini_cell):
    return solve_stokes(mini_cell, threads=1)


def test_mini_stokes_solves_and_balances_the_body_force(mini_cell, mini_flow):
    flow = mini_flow
    assert flow.info["element"] == "mini"
    assert flow.info["iterations"] < 250  # measured 132 (Cholesky-preconditioned MinRes)
    assert flow.forces()[0].force[0] == pytest.approx(mini_cell.fluid_volume, rel=1e-9)
    assert flow.divergence_l2() < 0.05
    # P1 velocities are too stiff on coarse meshes: K far above Taylor–Hood's (measured
    # +30.3 % here against +0.9 % for Taylor–Hood at maxh 0.1)
    K = drag_array.drag_coefficient(flow)
    assert 1.15 < K / ref.ZICK_HOMSY_SC[0.125] < 1.35
    amg = solve_stokes(mini_cell, velocity_solver="amg", threads=1)
    assert drag_array.drag_coefficient(amg) == pytest.approx(K, rel=1e-7)


def test_mini_projection_steady_state_is_the_coupled_solution(mini_cell, mini_flow):
    """Guards the bubble's quadrature: NGSolve takes the MINI element's order from its
    vertices, and with the default integration order the projection's combined
    mass-plus-viscous matrix and the coupled solver's viscous matrix were integrated
    differently: steady states 4 % apart (spaces.MINI_BONUS_INTORDER; measured 2e-7 now)."""
    flow = ProjectionSolver(mini_cell, dt=0.2, body_force=(1, 0, 0), convection=False,
                            threads=1).run_to_steady(tol=1e-8)
    assert drag_array.drag_coefficient(flow) == pytest.approx(
        drag_array.drag_coefficient(mini_flow), rel=1e-5)


def test_mini_drag_converges_to_zick_homsy_at_second_order():
    """Octant (direct solve), c = 0.125: K approaches Zick & Homsy from above, the error
    falling about threefold per halving of h on these coarse meshes (measured +28.3 %,
    +9.8 %, +2.9 % at h = 0.1, 0.05, 0.025; docs/fem.md)."""
    domain = symmetric_cubic_cell(0.125, maxh=0.1, element="mini")
    errors = []
    for k in range(2):
        if k:
            domain = domain.refined()
        flow = solve_navier_stokes(domain, viscosity=1.0, density=0.0,
                                   body_force=(1.0, 0.0, 0.0), threads=1)
        errors.append(drag_array.drag_coefficient(flow) / ref.ZICK_HOMSY_SC[0.125] - 1)
    assert errors[0] > errors[1] > 0
    assert 2.5 < errors[0] / errors[1] < 5.0
    assert errors[1] < 0.12


@pytest.mark.parametrize("build, message", [
    (lambda: simple_cubic_cell(0.125, maxh=0.1, element="p1p1"),
     "element = 'p1p1': must be one of taylor-hood, mini"),
    (lambda: simple_cubic_cell(0.125, maxh=0.1, element="mini", order=3),
     "order = 3: must be 1 (straight) or 2 (curved) geometry for the MINI element"),
    (lambda: drag_array.convergence(0.27, levels=3, element="Mini"),
     "element = 'Mini': must be one of taylor-hood, mini"),
])
def test_bad_element_is_rejected_in_one_line(build, message):
    with pytest.raises(ConfigError) as err:
        build()
    assert str(err.value) == message


def test_cli_drag_array_convergence_with_mini(tmp_path, capsys):
    from nanorheo.cli import main

    assert main(["study", "drag-array", "--c", "0.125", "--maxh", "0.15",
                 "--convergence-levels", "3", "--convergence-cell", "octant",
                 "--element", "mini", "--threads", "1", "--out", str(tmp_path)]) == 0
    assert "observed order" in capsys.readouterr().out
    data = json.loads((tmp_path / "drag_convergence.json").read_text())
    assert data["element"] == "mini" and data["cell"] == "octant"
    assert 1.7 < data["order"] < 2.5  # measured 1.99 (h = 0.4, 0.2, 0.1)
    assert json.loads((tmp_path / "drag_array.json").read_text())["element"] == "mini"
