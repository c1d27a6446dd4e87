"""Freely moving rigid spheres in Stokes flow: the resistance problem solved by superposition,
the mobility from it.

At Re = 0 the force and torque the fluid exerts on the spheres is linear in their rigid
motions and in the driving (moving walls, body force):
    (F, T) = (F, T)_0 + R (U, Omega),
with (F, T)_0 from the flow with every sphere held fixed and the columns of the 6n x 6n
resistance matrix R from the flows with one sphere moving in one rigid mode (unit translation
or rotation) and no driving. The Taylor–Hood Stokes matrix is the same for all 6n + 1 flows,
so it is factorized once (UMFPACK) and each flow is one back-substitution; the forces are the
residual-based ones of :mod:`nanorheo.fem.forces`. Spheres free of external load move with
(U, Omega) = -R^-1 ((F, T)_0 + (F, T)_ext) (Brenner 1964; the finite-element resistance
matrix of, e.g., Hu, Patankar & Zhu, J. Comput. Phys. 169, 427 (2001), is built the same way).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from nanorheo.core.errors import require
from nanorheo.fem.forces import rigid_test_functions
from nanorheo.fem.navier_stokes import flow_system
from nanorheo.fem.spaces import (
    body_force_form,
    ngsolve,
    set_boundary_velocity,
    task_manager,
)
from nanorheo.fem.stokes import check_viscosity


@dataclass
class SphereMotion:
    """Rigid motions of the spheres of a domain: ``velocity`` and ``angular_velocity`` (n, 3),
    the force and torque (n, 3) on each with the spheres held fixed (``force_fixed``,
    ``torque_fixed``), the resistance matrix (6n, 6n; rows/columns: sphere-major, U then
    Omega), and solver figures."""

    velocity: np.ndarray
    angular_velocity: np.ndarray
    force_fixed: np.ndarray
    torque_fixed: np.ndarray
    resistance: np.ndarray
    info: dict = field(default_factory=dict)


def free_sphere_motion(domain, *, viscosity: float = 1.0, boundary_velocity: dict | None = None,
                       body_force=(0.0, 0.0, 0.0), external_force=None, external_torque=None,
                       threads: int | None = None) -> SphereMotion:
    """Velocities and angular velocities of the spheres of ``domain`` when each moves freely
    under the flow (walls moving with ``boundary_velocity``, ``body_force`` per unit volume on
    the fluid) plus the ``external_force`` / ``external_torque`` (n, 3) on it (default zero).
    Walls named in ``boundary_velocity`` must not be spheres (their motion is the unknown)."""
    ng = ngsolve()
    check_viscosity(viscosity)
    n = len(domain.spheres)
    require(n >= 1, "domain.spheres", n, "must hold at least one sphere")
    names = {s.name for s in domain.spheres}
    clash = sorted(names & set(boundary_velocity or {}))
    require(not clash, "boundary_velocity", clash,
            "must not prescribe sphere motions (they are the unknowns)")
    ext_f = np.zeros((n, 3)) if external_force is None else np.asarray(external_force, float)
    ext_t = np.zeros((n, 3)) if external_torque is None else np.asarray(external_torque, float)
    require(ext_f.shape == (n, 3), "external_force", ext_f.shape, f"must have shape ({n}, 3)")
    require(ext_t.shape == (n, 3), "external_torque", ext_t.shape, f"must have shape ({n}, 3)")
    t0 = time.perf_counter()
    with task_manager(threads):
        V, _, X, form = flow_system(domain, viscosity, 0.0)
        state = ng.GridFunction(X)
        form.AssembleLinearization(state.vec)
        inverse = form.mat.Inverse(X.FreeDofs(), inverse="umfpack")
        t_factor = time.perf_counter()
        load = body_force_form(V, body_force, domain.element)
        modes = [rigid_test_functions(V, domain, s) for s in domain.spheres]
        tests = [w for forces, torques in modes for w in (*forces, *torques)]
        residual = state.vec.CreateVector()
        momentum = load.vec.CreateVector()

        def loads(lift_vec, driven: bool) -> np.ndarray:
            """(F, T) on every sphere (6n) of the Stokes flow with wall data ``lift_vec``."""
            state.vec[:] = 0.0
            state.components[0].vec.data = lift_vec
            form.Apply(state.vec, residual)
            if driven:
                residual.Range(0, V.ndof).data -= load.vec
            state.vec.data -= inverse * residual
            form.Apply(state.vec, residual)
            momentum.data = -residual.Range(0, V.ndof)
            if driven:
                momentum.data += load.vec
            return np.array([momentum.InnerProduct(w) for w in tests])

        lift = ng.GridFunction(V)
        set_boundary_velocity(lift, domain, boundary_velocity)
        fixed = loads(lift.vec, True)
        resistance = np.column_stack([loads(w, False) for w in tests])
    rhs = -(fixed + np.column_stack([ext_f, ext_t]).reshape(-1))
    motion = np.linalg.solve(resistance, rhs).reshape(n, 6)
    return SphereMotion(motion[:, :3], motion[:, 3:], fixed.reshape(n, 6)[:, :3],
                        fixed.reshape(n, 6)[:, 3:], resistance,
                        {"unknowns": X.ndof, "factor_s": t_factor - t0,
                         "wall_s": time.perf_counter() - t0})
