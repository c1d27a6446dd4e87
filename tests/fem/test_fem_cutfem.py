"""Unfitted (CutFEM) Stokes on a fixed periodic mesh: drag on a simple cubic array, position
independence, force consistency, a sphere settling through the fixed mesh, bad input.

Coarse mesh maxh = 0.125 (a / h = 2.5, 14 k unknowns, ~4 s per solve on one thread). Measured
there (c = 0.125): K = 4.3019 centred (+0.23 % vs Zick & Homsy's 4.292; +0.19 % at maxh 0.1),
spread over centres in [0.47, 0.53]^3 below 1e-3 relative.

Two spheres (solve_cut_spheres): a = 0.21 at (0.3, 0.3, 0.3) and (0.7, 0.7, 0.7) on maxh 0.085
(24 k unknowns, ~10 s per solve), the largest pair that keeps maxh from the faces and a
surface gap > 2 maxh with a / h ~ 2.5. Inversion x -> 1 - x swaps the spheres, so their
forces are equal; measured: drags differ by 3.2e-3 relative (discretisation: the mesh is not
symmetric), sum = f V_fluid to 1.3e-6, K per sphere 3.16..3.17 (single sphere of the same
radius in the unit cell: 2.28).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from nanorheo.core.errors import ConfigError
from nanorheo.fem import cutfem
from nanorheo.fem.mesh import sphere_radius
from nanorheo.fem.reference import ZICK_HOMSY_SC

MAXH = 0.125
C = 0.125
A = sphere_radius(C)


@pytest.fixture(scope="module", autouse=True)
def one_thread():
    import ngsolve

    ngsolve.SetNumThreads(1)


@pytest.fixture(scope="module")
def cell():
    return cutfem.fixed_mesh_cell(MAXH)


@pytest.fixture(scope="module")
def held(cell):
    """Sphere held at the cell centre, unit body force on the fluid (Zick & Homsy)."""
    return cutfem.solve_cut_sphere(cell, (0.5, 0.5, 0.5), A, body_force=(1.0, 0.0, 0.0))


def test_drag_coefficient_on_coarse_fixed_mesh(held):
    K = held.drag_coefficient()
    # measured +0.23 %; the error is positive and shrinks with h (+0.19 % at maxh 0.1)
    assert 0.0 < K / ZICK_HOMSY_SC[C] - 1 < 5e-3
    assert held.fluid_volume == pytest.approx(1 - C, rel=1e-3)
    assert held.surface_area == pytest.approx(4 * math.pi * A ** 2, rel=5e-3)
    assert held.unknowns > 10_000 and held.cut_elements > 0


def test_drag_does_not_depend_on_the_sphere_position(cell, held):
    shifted = cutfem.solve_cut_sphere(cell, (0.47, 0.527, 0.515), A, body_force=(1.0, 0.0, 0.0))
    # measured 4e-4 .. 8e-4 relative at maxh 0.125 (5e-4 over x = 0.44 .. 0.56 at maxh 0.1)
    assert shifted.drag_coefficient() == pytest.approx(held.drag_coefficient(), rel=2e-3)
    # the transverse forces vanish to the discretisation
    assert np.all(np.abs(shifted.force[1:]) < 1e-4 * shifted.force[0])


def test_force_consistency(held):
    # Nitsche flux = body force on the discrete fluid (test function e_x): an identity
    assert held.force[0] == pytest.approx(held.fluid_volume, rel=1e-6)
    assert np.allclose(held.cell_force, (1.0, 0.0, 0.0), atol=1e-6)
    # the surface-stress integral differentiates u: within 2 % at this h (+0.9 % at maxh 0.1)
    assert held.traction_force[0] == pytest.approx(held.force[0], rel=2e-2)
    assert held.pressure_gradient == pytest.approx(np.array([-1.0, 0.0, 0.0]))


def test_moving_sphere_at_zero_flux_gives_the_same_drag(cell, held):
    moving = cutfem.solve_cut_sphere(cell, (0.5, 0.5, 0.5), A, sphere_velocity=(1.0, 0.0, 0.0),
                                     zero_flux=True)
    assert np.allclose(moving.flux_velocity, 0.0, atol=1e-9)
    assert moving.drag_coefficient() == pytest.approx(held.drag_coefficient(), rel=1e-6)
    # the fluid's support G balances the cell force
    expected = -moving.pressure_gradient * moving.cell_volume
    assert np.allclose(moving.cell_force, expected, rtol=0, atol=1e-6 * abs(expected[0]))


def test_settling_sphere_reaches_terminal_slip(cell, held):
    K = held.drag_coefficient()
    drag = 6 * math.pi * A * K
    W = drag                                          # terminal speed 1 with the mesh K
    sph = cutfem.CutSettlingSphere(cell, (0.5, 0.5, 0.5), A, weight=(W, 0.0, 0.0),
                                   density_ratio=2.0, dt=0.8 * 2.0 * C / drag)
    sph.step(5)                                       # 4 Stokes solves: error 0.2^5
    assert sph.velocity[0] / sph.terminal_slip(K) == pytest.approx(1.0, abs=3e-3)
    assert np.all(np.abs(sph.velocity[1:]) < 1e-3)
    assert 0.02 < sph.position[0] - 0.5 < 0.05


PAIR_MAXH = 0.085
PAIR_A = 0.21
PAIR = ((0.3, 0.3, 0.3), (0.7, 0.7, 0.7))


@pytest.fixture(scope="module")
def pair_cell():
    return cutfem.fixed_mesh_cell(PAIR_MAXH)


@pytest.fixture(scope="module")
def held_pair(pair_cell):
    return cutfem.solve_cut_spheres(pair_cell, PAIR, PAIR_A, body_force=(1.0, 0.0, 0.0))


def test_two_equivalent_spheres_share_the_drag(held_pair):
    f = held_pair.forces
    assert f.shape == (2, 3) and f[0, 0] > 0
    # equal by symmetry; measured 3.2e-3 relative at this mesh (a / h ~ 2.5)
    assert f[0, 0] == pytest.approx(f[1, 0], rel=1e-2)
    assert np.all(np.abs(f[:, 1:]) < 2e-3 * f[0, 0])
    # both surfaces and volumes of the discrete geometry are there, once each
    assert held_pair.surface_areas == pytest.approx([4 * math.pi * PAIR_A ** 2] * 2, rel=2e-2)
    vs = 4 / 3 * math.pi * PAIR_A ** 3
    assert held_pair.sphere_volumes == pytest.approx([vs, vs], rel=2e-2)
    assert held_pair.sphere_volumes.sum() == pytest.approx(1 - held_pair.fluid_volume, rel=1e-6)


def test_two_sphere_forces_balance_the_body_force(held_pair):
    # Nitsche flux over both surfaces = body force on the discrete fluid (test function e_x):
    # measured 1.3e-6 relative (1e-6 needs a / h >~ 2.5 away from the faces)
    assert held_pair.forces[:, 0].sum() == pytest.approx(held_pair.fluid_volume, rel=1e-5)
    assert np.allclose(held_pair.forces[:, 1:].sum(axis=0), 0.0, atol=1e-5)
    assert np.allclose(held_pair.cell_forces.sum(axis=0), (1.0, 0.0, 0.0), atol=1e-5)
    # symmetric-stress cross-check: measured -3.3 % / +1.5 % at this h
    assert held_pair.traction_forces[:, 0] == pytest.approx(held_pair.forces[:, 0], rel=5e-2)


def test_two_moving_spheres_at_zero_flux(pair_cell, held_pair):
    moving = cutfem.solve_cut_spheres(pair_cell, PAIR, [PAIR_A, PAIR_A],
                                      sphere_velocities=[(1.0, 0.0, 0.0)] * 2, zero_flux=True)
    assert np.allclose(moving.flux_velocity, 0.0, atol=1e-9)
    cf = moving.cell_forces
    assert cf[0, 0] < 0 and cf[0, 0] == pytest.approx(cf[1, 0], rel=1e-2)
    # the fluid's support G balances the total cell force
    expected = -moving.pressure_gradient * moving.cell_volume
    assert np.allclose(cf.sum(axis=0), expected, rtol=0, atol=1e-5 * abs(expected[0]))


def test_one_sphere_through_the_many_sphere_solver(cell, held):
    many = cutfem.solve_cut_spheres(cell, [(0.5, 0.5, 0.5)], A, body_force=(1.0, 0.0, 0.0))
    assert np.array_equal(many.forces[0], held.force)
    assert np.array_equal(many.superficial_velocity, held.superficial_velocity)


@pytest.mark.parametrize("centers, radii, match", [
    (((0.45, 0.5, 0.5), (0.55, 0.5, 0.5)), 0.125, r"^centers\[1\] = .*sphere 0"),
    (((0.3, 0.5, 0.5), (0.7, 0.5, 0.5)), 0.13, r"^centers\[1\] = .*2 maxh"),
    (((0.3, 0.5, 0.5), (0.5, 0.5, 0.5), (0.7, 0.5, 0.5)), 0.125, r"^centers\[1\] = "),
    (((0.3, 0.5, 0.5), (0.1, 0.5, 0.5)), 0.125, r"^centers\[1\] = .*faces"),
    (((0.3, 0.5, 0.5), (0.7, 0.5, 0.5)), (0.125, 0.125, 0.125), r"^radii = "),
    (((0.3, 0.5), (0.7, 0.5)), 0.125, r"^centers = "),
])
def test_bad_sphere_sets_are_rejected(cell, centers, radii, match):
    with pytest.raises(ConfigError, match=match) as err:
        cutfem.solve_cut_spheres(cell, centers, radii)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("call, field", [
    (lambda c: cutfem.solve_cut_sphere(c, (0.5, 0.5, 0.5), 0.0), "radius"),
    (lambda c: cutfem.solve_cut_sphere(c, (0.5, 0.5, 0.5), 0.1), "maxh"),
    (lambda c: cutfem.solve_cut_sphere(c, (0.5, 0.5, 0.5), A, viscosity=0.0), "viscosity"),
    (lambda c: cutfem.solve_cut_sphere(c, (0.1, 0.5, 0.5), A), "center"),
    (lambda c: cutfem.solve_cut_sphere(c, (0.42, 0.5, 0.5), A), "center"),
    (lambda c: cutfem.solve_cut_sphere(c, (0.5, 0.5), A), "center"),
    (lambda c: cutfem.solve_cut_sphere(c, (0.5, 0.5, 0.5), 0.45), "radius"),
    (lambda c: cutfem.cut_drag_coefficient(0.6, MAXH, cell=c), "volume_fraction"),
    (lambda c: cutfem.CutSettlingSphere(c, (0.5, 0.5, 0.5), A, weight=(1, 0, 0),
                                        density_ratio=2.0, dt=0.0), "dt"),
    (lambda c: cutfem.fixed_mesh_cell(-0.1), "maxh"),
    (lambda c: cutfem.fixed_mesh_cell(0.1, order=1), "order"),
    (lambda c: cutfem.fixed_mesh_cell(0.1, order=3), "order"),
])
def test_bad_input_is_rejected(cell, call, field):
    with pytest.raises(ConfigError, match=rf"^{field} = "):
        call(cell)
