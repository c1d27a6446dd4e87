"""Steady incompressible Navier–Stokes flow by Newton's method: Taylor–Hood P2/P1 (or the MINI
element, ``domain.element``), each Newton step solved by a sparse direct factorization
(UMFPACK).

Weak form (symmetric strain, as :mod:`nanorheo.fem.stokes`): find u (u = g on walls), p with
    2 mu (eps(u), eps(v)) + rho ((grad u) u, v) - (p, div v) = (f, v)   for all v
    -(div u, q) = 0                                                     for all q.
Newton linearizes the convective term exactly, so it converges quadratically from a start
close enough; for high Reynolds numbers, continue from the solution at a lower one
(``initial``). Symmetry planes and free-slip walls (``domain.slip``) are supported: only the
normal velocity is fixed there, the tangential traction is free. Boundaries not in
``domain.walls`` are traction-free outflows (sigma n = 0); without one (periodic cells, closed
boxes) a Lagrange multiplier keeps the mean pressure at zero.

Meant for the moderate sizes of the isolated-sphere studies (up to ~1e5 unknowns: the direct
factorization's fill grows faster than the unknowns).
"""

from __future__ import annotations

import math
import time

from nanorheo.core.errors import SimulationError, require
from nanorheo.fem.field import FlowField
from nanorheo.fem.spaces import (
    body_force_form,
    dx,
    flow_spaces,
    ngsolve,
    set_boundary_velocity,
    task_manager,
)
from nanorheo.fem.stokes import check_viscosity, viscous_form


def has_outflow(domain) -> bool:
    """Whether some boundary has a free normal traction (``domain.outflow``), which fixes the
    pressure's constant."""
    return bool(domain.outflow)


def navier_stokes_form(space, viscosity: float, density: float, mean_zero: bool,
                       element: str = "taylor-hood"):
    """The nonlinear form a((u, p[, lam]), (v, q[, nu])) on the velocity-pressure product
    ``space`` of ``element`` (per unit volume: viscous + convective - pressure - continuity);
    with ``mean_zero`` a Lagrange multiplier (NumberSpace) holds the integral of p at zero."""
    ng = ngsolve()
    if mean_zero:
        (u, p, lam), (v, q, mu) = space.TnT()
    else:
        (u, p), (v, q) = space.TnT()
    form = ng.BilinearForm(space)
    integrand = (viscous_form(u, v, viscosity) + density * ng.InnerProduct(ng.Grad(u) * u, v)
                 - ng.div(v) * p - ng.div(u) * q)
    if mean_zero:
        integrand = integrand + p * mu + q * lam
    form += integrand * dx(element)
    return form


def flow_system(domain, viscosity: float, density: float):
    """(V, Q, X, form): the velocity and pressure spaces of ``domain`` (its element:
    Taylor–Hood or MINI, :func:`nanorheo.fem.spaces.flow_spaces`), their product X (with the
    mean-zero pressure multiplier where no outflow fixes the pressure: periodic cells, closed
    boxes) and :func:`navier_stokes_form` on it."""
    ng = ngsolve()
    V, Q, _ = flow_spaces(domain)
    mean_zero = domain.periodic or not has_outflow(domain)
    X = V * Q * ng.NumberSpace(domain.mesh) if mean_zero else V * Q
    return V, Q, X, navier_stokes_form(X, viscosity, density, mean_zero, domain.element)


def solve_navier_stokes(domain, *, viscosity: float, density: float = 1.0,
                        boundary_velocity: dict | None = None, body_force=(0.0, 0.0, 0.0),
                        initial: FlowField | None = None, tol: float = 1e-10,
                        max_newton: int = 25, threads: int | None = None) -> FlowField:
    """Steady Navier–Stokes flow on ``domain`` (force per unit volume ``body_force`` on the
    fluid, wall velocities ``boundary_velocity`` {wall name: (ux, uy, uz) or CF}).

    Newton iterates until the update's Euclidean norm is below ``tol`` times the norm of the
    solution (the free stream, for a flow past a body). ``initial``: a solution on the same
    domain to start from (continuation in the Reynolds number); else Newton starts from rest
    (zero velocity and pressure away from the walls). At ``density`` = 0 (Stokes) one linear
    solve is exact and Newton stops after it.
    """
    ng = ngsolve()
    check_viscosity(viscosity)
    require(density >= 0 and math.isfinite(density), "density", density,
            "must be a finite number >= 0 (0: Stokes)")
    require(0 < tol < 1, "tol", tol, "must lie in (0, 1)")
    require(int(max_newton) >= 1, "max_newton", max_newton, "must be an integer >= 1")
    t0 = time.perf_counter()
    with task_manager(threads):
        V, Q, X, form = flow_system(domain, viscosity, density)
        load = body_force_form(V, body_force, domain.element)
        state = ng.GridFunction(X)
        gu, gp = state.components[:2]
        if initial is not None:
            require(initial.velocity.space.ndof == V.ndof, "initial", "FlowField",
                    "must be a solution on the same domain")
            gu.vec.data = initial.velocity.vec
            gp.vec.data = initial.pressure.vec
        lift = ng.GridFunction(V)
        set_boundary_velocity(lift, domain, boundary_velocity)
        # the wall values from the lift, the interior from the start
        free = V.FreeDofs()
        start = gu.vec.CreateVector()
        start.data = ng.Projector(free, True) * gu.vec + ng.Projector(free, False) * lift.vec
        gu.vec.data = start
        residual = state.vec.CreateVector()
        update = state.vec.CreateVector()
        history = []
        converged = False
        for _ in range(int(max_newton)):
            form.Apply(state.vec, residual)
            residual.Range(0, V.ndof).data -= load.vec
            form.AssembleLinearization(state.vec)
            inverse = form.mat.Inverse(X.FreeDofs(), inverse="umfpack")
            update.data = inverse * residual
            state.vec.data -= update
            step = ng.Norm(update) / max(ng.Norm(state.vec), 1e-300)
            history.append(step)
            if not math.isfinite(step):
                break
            if step < tol or density == 0.0:  # Stokes: one exact linear solve
                converged = True
                break
        if not converged:
            raise SimulationError(
                f"Newton did not converge in {len(history)} steps (relative updates "
                f"{', '.join(f'{h:.1e}' for h in history[-4:])}): continue from a solution at "
                "a lower Reynolds number (initial=...) or refine the mesh")
        form.Apply(state.vec, residual)
        momentum = ng.GridFunction(V)
        momentum.vec.data = load.vec - residual.Range(0, V.ndof)
        velocity, pressure = ng.GridFunction(V), ng.GridFunction(Q)
        velocity.vec.data = gu.vec
        pressure.vec.data = gp.vec
    return FlowField(domain, velocity, pressure, viscosity,
                     tuple(float(x) for x in body_force), momentum.vec,
                     {"method": "navier-stokes-newton", "newton_steps": len(history),
                      "newton_updates": history, "unknowns": X.ndof,
                      "element": domain.element,
                      "wall_s": time.perf_counter() - t0, "density": density, "tol": tol})
