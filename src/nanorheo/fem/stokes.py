"""Steady Stokes flow, fully coupled: Taylor–Hood P2/P1 or MINI P1+bubble/P1 (the domain's
``element``), MinRes with a block-diagonal preconditioner.

Weak form (symmetric strain, so the natural traction is the physical one and residual torques
are exact): find u (u = g on walls), p with
    2 mu (eps(u), eps(v)) - (p, div v) = (f, v)   for all v (v = 0 on walls)
    -(div u, q) = 0                               for all q.
Preconditioner diag(A_hat^-1, mu M_p^-1): A_hat = mu times the scalar Laplacian on each
velocity component (Korn: spectrally equivalent to the strain form; the scalar space has the
dofs of one component, MINI bubbles included), inverted by sparse Cholesky or one V-cycle of
algebraic multigrid (for MINI: BDDC condensing the bubbles, AMG on the vertices); M_p the
pressure mass matrix (Jacobi). The pressure's constant mode (periodic cells, closed shells) is
left to MinRes, which stays in the range for a consistent right-hand side; the reported
pressure has zero mean.
"""

from __future__ import annotations

import time

from nanorheo.core.errors import require
from nanorheo.fem.field import FlowField
from nanorheo.fem.spaces import (
    body_force_form,
    componentwise,
    dx,
    flow_spaces,
    ngsolve,
    require_no_slip_planes,
    scalar_inverse,
    set_boundary_velocity,
    subtract_mean,
    task_manager,
)


def viscous_form(u, v, viscosity: float):
    """2 mu eps(u) : eps(v), the viscous term of the momentum equation (integrand)."""
    ng = ngsolve()
    return 2.0 * viscosity * ng.InnerProduct(ng.Sym(ng.Grad(u)), ng.Sym(ng.Grad(v)))


def check_viscosity(viscosity: float) -> None:
    require(viscosity > 0 and viscosity == viscosity and viscosity != float("inf"),
            "viscosity", viscosity, "must be a positive finite number")


def solve_stokes(domain, *, viscosity: float = 1.0, body_force=(1.0, 0.0, 0.0),
                 boundary_velocity: dict | None = None, velocity_solver: str = "cholesky",
                 tol: float = 1e-10, maxiter: int = 20000,
                 threads: int | None = None) -> FlowField:
    """Steady Stokes flow on ``domain`` driven by ``body_force`` (force per unit volume on the
    fluid; in a periodic cell the same as a mean pressure gradient -body_force) and by wall
    velocities ``boundary_velocity`` {wall name: (ux, uy, uz) or CoefficientFunction}.

    ``tol`` is MinRes's relative tolerance on the preconditioned residual.
    """
    ng = ngsolve()
    from ngsolve.krylovspace import MinResSolver

    check_viscosity(viscosity)
    require(0 < tol < 1, "tol", tol, "must lie in (0, 1)")
    require_no_slip_planes(domain, "solve_stokes")
    t0 = time.perf_counter()
    with task_manager(threads):
        V, Q, S = flow_spaces(domain)
        dxe = dx(domain.element)
        u, v = V.TnT()
        p, q = Q.TnT()
        us, vs = S.TnT()
        a = ng.BilinearForm(viscous_form(u, v, viscosity) * dxe).Assemble()
        b = ng.BilinearForm(-ng.div(u) * q * dxe).Assemble()
        lap = ng.BilinearForm(viscosity * ng.grad(us) * ng.grad(vs) * dxe)
        lap_inv = scalar_inverse(lap, S, velocity_solver, element=domain.element)
        mass = ng.BilinearForm(p * q / viscosity * dxe)
        mass_pre = ng.Preconditioner(mass, "local")
        mass.Assemble()
        f = body_force_form(V, body_force, domain.element)
        t_setup = time.perf_counter()

        gu, gp = ng.GridFunction(V), ng.GridFunction(Q)
        set_boundary_velocity(gu, domain, boundary_velocity)
        K = ng.BlockMatrix([[a.mat, b.mat.T], [b.mat, None]])
        C = ng.BlockMatrix([[componentwise(lap_inv, S.ndof), None], [None, mass_pre.mat]])
        sol = ng.BlockVector([gu.vec, gp.vec])
        rhs = sol.CreateVector()
        rhs[0].data = f.vec
        rhs[1][:] = 0.0
        rhs.data -= K * sol  # lift the wall velocities
        # no correction on Dirichlet dofs: the preconditioner is zero there
        corr = sol.CreateVector()
        corr[:] = 0.0
        solver = MinResSolver(mat=K, pre=C, tol=tol, maxiter=maxiter)
        solver.Solve(rhs=rhs, sol=corr)
        sol.data += corr
        t_solve = time.perf_counter()
        subtract_mean(gp, domain)
        residual = f.vec.CreateVector()
        residual.data = f.vec - a.mat * gu.vec - b.mat.T * gp.vec
    require(solver.iterations < maxiter, "maxiter", maxiter,
            f"MinRes did not reach tol = {tol:g} (raise maxiter or use another solver)")
    return FlowField(domain, gu, gp, viscosity, tuple(float(x) for x in body_force), residual,
                     {"method": "stokes-coupled", "element": domain.element,
                      "velocity_solver": velocity_solver,
                      "iterations": solver.iterations, "unknowns": V.ndof + Q.ndof,
                      "setup_s": t_setup - t0, "solve_s": t_solve - t_setup,
                      "wall_s": time.perf_counter() - t0, "tol": tol})

