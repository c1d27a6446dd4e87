"""Incompressible Navier–Stokes by incremental pressure projection, rotational form, BDF2.

Per step (Guermond, Minev & Shen, CMAME 195, 6011 (2006), section 3.4; density rho, dynamic
viscosity mu, Taylor–Hood spaces):
 1. rho (3 u* - 4 u^n + u^(n-1)) / (2 dt) - div(2 mu eps(u*)) + grad p# = f - rho (u_e . grad) u_e,
    u* = g on walls, with p# = p^n + (4/3) phi^n - (1/3) phi^(n-1) and u_e = 2 u^n - u^(n-1)
    (the end-of-step solenoidal velocity u* - (2 dt / 3 rho) grad phi enters only through p#);
 2. (grad phi, grad q) = -(3 rho / 2 dt)(div u*, q) — the natural (Neumann) condition
    d phi / dn = 0 on walls, so phi = 0 exactly when u* is discretely solenoidal;
 3. p^(n+1) = p^n + phi - mu P_Q(div u*)   (P_Q: L2 projection onto the pressure space).
phi is the pressure increment (the report's phi^(n+1) = p^(n+1/2) - p^(n-1/2)). At a steady
state phi = mu P_Q(div u*) and step 2 give (grad phi, grad q) + (3 rho / 2 dt mu)(phi, q) = 0,
so phi = 0, u* is discretely solenoidal and (u*, p) solve the steady Taylor–Hood equations
exactly: the steady flow (and drag) does not depend on dt and equals the fully coupled
solution (:mod:`nanorheo.fem.stokes`). Convection is explicit (extrapolated), so dt must keep
the cell Courant number below ~1; ``convection=False`` gives unsteady Stokes.

The viscous-plus-mass matrix and the pressure Laplacian are factorized once (sparse
Cholesky), or the velocity step uses conjugate gradients with algebraic multigrid.
"""

from __future__ import annotations

import math
import time

from nanorheo.core.errors import SimulationError, require
from nanorheo.fem.field import FlowField
from nanorheo.fem.spaces import (
    VELOCITY_SOLVERS,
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
from nanorheo.fem.stokes import check_viscosity, viscous_form


class ProjectionSolver:
    """Time stepper on ``domain``; ``step()`` advances one dt, ``run_to_steady()`` iterates
    until the velocity stops changing. Units: any consistent set (rho, mu, lengths, dt)."""

    def __init__(self, domain, *, dt: float, viscosity: float = 1.0, density: float = 1.0,
                 body_force=(0.0, 0.0, 0.0), boundary_velocity: dict | None = None,
                 convection: bool = True, velocity_solver: str = "cholesky",
                 cg_tol: float = 1e-12, threads: int | None = None):
        check_viscosity(viscosity)
        require(dt > 0 and math.isfinite(dt), "dt", dt, "must be a positive number")
        require(density > 0 and math.isfinite(density), "density", density,
                "must be a positive number")
        require(velocity_solver in VELOCITY_SOLVERS, "velocity_solver", velocity_solver,
                f"must be one of {', '.join(VELOCITY_SOLVERS)}")
        require_no_slip_planes(domain, "ProjectionSolver")
        self.domain, self.dt, self.viscosity, self.density = domain, dt, viscosity, density
        self.body_force = tuple(float(x) for x in body_force)
        self.boundary_velocity = boundary_velocity
        self.convection, self.velocity_solver, self.cg_tol = convection, velocity_solver, cg_tol
        self.threads = threads
        self.steps = 0
        self.time = 0.0
        self.velocity_iterations = 0
        t0 = time.perf_counter()
        with task_manager(threads):
            self._setup()
        self.setup_s = time.perf_counter() - t0

    def _setup(self) -> None:
        ng = ngsolve()
        V, Q, S = flow_spaces(self.domain)
        dxe = dx(self.domain.element)
        self.V, self.Q = V, Q
        u, v = V.TnT()
        p, q = Q.TnT()
        rho, mu, dt = self.density, self.viscosity, self.dt
        self.mass = ng.BilinearForm(rho * ng.InnerProduct(u, v) * dxe).Assemble()
        self.a = ng.BilinearForm(viscous_form(u, v, mu) * dxe).Assemble()
        self.h = ng.BilinearForm((1.5 / dt * rho * ng.InnerProduct(u, v)
                                  + viscous_form(u, v, mu)) * dxe)
        if self.velocity_solver == "cholesky":
            self.h.Assemble()
            self.h_inv = self.h.mat.Inverse(V.FreeDofs(), inverse="sparsecholesky")
        else:
            us, vs = S.TnT()
            scalar = ng.BilinearForm((1.5 / dt * rho * us * vs
                                      + mu * ng.grad(us) * ng.grad(vs)) * dxe)
            self.h_pre = componentwise(scalar_inverse(scalar, S, "amg",
                                                      element=self.domain.element), S.ndof)
            # the AMG hierarchy lives with its form and space: keep them (NGSolve segfaults
            # when the preconditioner outlives them)
            self._amg_keepalive = (S, scalar)
            self.h.Assemble()
        self.b = ng.BilinearForm(-ng.div(u) * q * dxe).Assemble()
        self.lap_p = ng.BilinearForm(ng.grad(p) * ng.grad(q) * dxe).Assemble()
        # phi is fixed up to a constant (Neumann on every wall, periodic elsewhere): pin one
        # dof; the right-hand side sums to zero, so this only picks the constant
        # (a periodic space keeps its slave dofs, marked not free: pin the first free one)
        pinned = ng.BitArray(Q.FreeDofs())
        pinned.Clear(next(i for i in range(Q.ndof) if pinned[i]))
        self.lap_p_inv = self.lap_p.mat.Inverse(pinned, inverse="sparsecholesky")
        self.mass_p = ng.BilinearForm(p * q * dxe).Assemble()
        self.mass_p_inv = self.mass_p.mat.Inverse(Q.FreeDofs(), inverse="sparsecholesky")
        # the constant pressure mode: its share of the Poisson right-hand side (zero up to
        # quadrature on curved elements) is removed, else the pinned dof turns it into a
        # pressure drift and the steady state would not be discretely solenoidal
        self._one = self.mass_p.mat.CreateColVector()
        self._one.FV().NumPy()[:] = [1.0 if Q.FreeDofs()[i] else 0.0 for i in range(Q.ndof)]
        self._mass_one = self._one.CreateVector()
        self._mass_one.data = self.mass_p.mat * self._one
        self._volume = ng.InnerProduct(self._mass_one, self._one)
        self.f = body_force_form(V, self.body_force, self.domain.element)

        self.u, self.u_old = ng.GridFunction(V), ng.GridFunction(V)  # u^n, u^(n-1)
        self.u_old2 = ng.GridFunction(V)  # u^(n-2), for the BDF2 inertia of the residual
        self.p = ng.GridFunction(Q)
        self.phi, self.phi_old = ng.GridFunction(Q), ng.GridFunction(Q)
        set_boundary_velocity(self.u, self.domain, self.boundary_velocity)
        self.u_old.vec.data = self.u.vec
        self.u_old2.vec.data = self.u.vec
        self.u_ext = ng.GridFunction(V)
        self.conv = ng.LinearForm(-rho * ng.InnerProduct(ng.Grad(self.u_ext) * self.u_ext, v)
                                  * dxe)
        self._lift = ng.GridFunction(V)
        set_boundary_velocity(self._lift, self.domain, self.boundary_velocity)
        self._rhs = self.f.vec.CreateVector()
        self._tmp = self.f.vec.CreateVector()
        self._prhs = self.p.vec.CreateVector()
        self._div = self.p.vec.CreateVector()

    def set_boundary_velocity(self, boundary_velocity: dict) -> None:
        """New wall velocities {wall name: value} from the next step on (a moving particle's
        rigid-body velocity, set by the particle integrator each step)."""
        self.boundary_velocity = {**(self.boundary_velocity or {}), **boundary_velocity}
        with task_manager(self.threads):
            set_boundary_velocity(self._lift, self.domain, self.boundary_velocity)

    def step(self, n: int = 1) -> None:
        """Advance ``n`` time steps."""
        with task_manager(self.threads):
            for _ in range(n):
                self._step()

    def _step(self) -> None:
        ng = ngsolve()
        from ngsolve.krylovspace import CGSolver

        dt, rho, mu = self.dt, self.density, self.viscosity
        u_new = self._tmp
        rhs = self._rhs
        # momentum: H u* = f + rho M (4 u^n - u^(n-1)) / (2 dt) - B^T p# - conv
        rhs.data = self.f.vec
        self._prhs.data = self.p.vec + (4.0 / 3.0) * self.phi.vec - (1.0 / 3.0) * self.phi_old.vec
        rhs.data -= self.b.mat.T * self._prhs
        u_new.data = (2.0 / dt) * self.u.vec - (0.5 / dt) * self.u_old.vec
        rhs.data += self.mass.mat * u_new
        if self.convection:
            self.u_ext.vec.data = 2.0 * self.u.vec - self.u_old.vec
            self.conv.Assemble()
            rhs.data += self.conv.vec
        u_new.data = self._lift.vec
        rhs.data -= self.h.mat * u_new
        if self.velocity_solver == "cholesky":
            u_new.data += self.h_inv * rhs
        else:
            corr = rhs.CreateVector()
            corr[:] = 0.0
            cg = CGSolver(self.h.mat, self.h_pre, tol=self.cg_tol, maxiter=2000)
            cg.Solve(rhs=rhs, sol=corr)
            self.velocity_iterations += cg.iterations
            u_new.data += corr
        # pressure increment: (grad phi, grad q) = (3 rho / 2 dt) (B u*)
        self._div.data = self.b.mat * u_new
        self._prhs.data = (1.5 * rho / dt) * self._div
        self._prhs.data -= (ng.InnerProduct(self._prhs, self._one) / self._volume) * self._mass_one
        self.phi_old.vec.data = self.phi.vec
        self.phi.vec.data = self.lap_p_inv * self._prhs
        # p^(n+1) = p^n + phi - mu P_Q(div u*), with (div u*, q) = -(B u*)
        self.p.vec.data += self.phi.vec
        self.p.vec.data += mu * (self.mass_p_inv * self._div)
        self.u_old2.vec.data = self.u_old.vec
        self.u_old.vec.data = self.u.vec
        self.u.vec.data = u_new
        self.steps += 1
        self.time += dt
        if not math.isfinite(ng.InnerProduct(u_new, u_new)):
            raise SimulationError(f"FEM projection: velocity not finite at step {self.steps} "
                                  f"(t = {self.time:g}); reduce dt (explicit convection)")

    def relative_change(self) -> float:
        """|u^(n) - u^(n-1)| / |u^(n)| (Euclidean norms of the coefficient vectors)."""
        d = self._tmp
        d.data = self.u.vec - self.u_old.vec
        norm = self.u.vec.Norm()
        return d.Norm() / norm if norm > 0 else d.Norm()

    def run_to_steady(self, tol: float = 1e-9, max_steps: int = 20000,
                      min_steps: int = 3) -> FlowField:
        """Step until the relative velocity change per unit (viscous) time drops below ``tol``:
        |du| / |u| < tol x dt / t_visc with t_visc = rho L^2 / mu, L = cell volume^(1/3)."""
        require(0 < tol < 1, "tol", tol, "must lie in (0, 1)")
        length = self.domain.cell_volume ** (1.0 / 3.0)
        t_visc = self.density * length ** 2 / self.viscosity
        t0 = time.perf_counter()
        change = math.inf
        while self.steps < max_steps:
            self.step()
            change = self.relative_change()
            if self.steps >= min_steps and change < tol * self.dt / t_visc:
                break
        else:
            raise SimulationError(
                f"FEM projection: no steady state after {max_steps} steps (relative change "
                f"{change:.3g} per step, wanted {tol * self.dt / t_visc:.3g}); raise max_steps")
        field = self.field()
        field.info.update({"steps": self.steps, "relative_change": change,
                           "run_s": time.perf_counter() - t0})
        return field

    def residual(self):
        """Momentum residual of the last step, f - A u - B^T p - rho M (3 u^n - 4 u^(n-1)
        + u^(n-2)) / 2 dt - convection: at the wall dofs, the reaction of the walls (the
        hydrodynamic force on a particle, fluid inertia included)."""
        with task_manager(self.threads):
            r = self.f.vec.CreateVector()
            r.data = self.f.vec - self.a.mat * self.u.vec - self.b.mat.T * self.p.vec
            if self.convection:
                self.u_ext.vec.data = self.u.vec
                self.conv.Assemble()
                r.data += self.conv.vec
            self._tmp.data = ((1.5 / self.dt) * self.u.vec - (2.0 / self.dt) * self.u_old.vec
                              + (0.5 / self.dt) * self.u_old2.vec)
            r.data -= self.mass.mat * self._tmp
        return r

    def field(self) -> FlowField:
        """The current flow, with the residual of :meth:`residual` for consistent forces."""
        ng = ngsolve()
        r = self.residual()
        with task_manager(self.threads):
            pressure = ng.GridFunction(self.Q)
            pressure.vec.data = self.p.vec
            subtract_mean(pressure, self.domain)
            velocity = ng.GridFunction(self.V)
            velocity.vec.data = self.u.vec
        return FlowField(self.domain, velocity, pressure, self.viscosity, self.body_force, r,
                         {"method": "projection", "dt": self.dt, "steps": self.steps,
                          "time": self.time, "velocity_solver": self.velocity_solver,
                          "unknowns": self.V.ndof + self.Q.ndof, "setup_s": self.setup_s,
                          "velocity_cg_iterations": self.velocity_iterations})
