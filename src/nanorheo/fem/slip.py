"""Steady Stokes flow past perfect-slip spheres: impermeable (u.n = 0 relative to the sphere)
and free of tangential traction, the continuum problem of the SRD slip colloids (specular
bounce-back). An isolated sphere feels 4 pi mu a U (Hadamard–Rybczynski with an inviscid
interior) and no torque.

u.n = 0 is imposed weakly on every sphere by Nitsche's symmetric method (Nitsche, Abh. Math.
Sem. Univ. Hamburg 36, 9 (1971), doi:10.1007/BF02995904) with the exact normal (x - x_c)/a on
the curved mesh, which avoids the paradox of slip on polygonal boundaries (Babuška); the
tangential traction is the natural condition. Taylor–Hood P_k/P_(k-1), one direct sparse solve
(UMFPACK) of the saddle-point system with a Lagrange multiplier for the pressure's constant:
meant for the small periodic cells that check the SRD drag reference, not for large meshes.
"""

from __future__ import annotations

import time

from nanorheo.core.errors import require
from nanorheo.fem.field import FlowField
from nanorheo.fem.spaces import body_force_form, dx, ngsolve, task_manager
from nanorheo.fem.stokes import check_viscosity, viscous_form

#: Nitsche penalty gamma (times mu / h): large enough for coercivity on curved P2/P3 elements;
#: u.n on the surface falls to ~1e-4 of the mean velocity (periodic cell, c = 0.008)
NITSCHE_PENALTY = 1.0e4


def solve_stokes_slip(domain, *, viscosity: float = 1.0, body_force=(1.0, 0.0, 0.0),
                      penalty: float = NITSCHE_PENALTY, threads: int | None = None) -> FlowField:
    """Steady Stokes flow on ``domain`` (Taylor–Hood) driven by ``body_force`` [force/volume on
    the fluid], every sphere of ``domain`` at rest with a perfect-slip surface; other walls
    keep their no-slip condition. Forces and torques come from the residual of the plain
    Stokes forms, as for :func:`nanorheo.fem.stokes.solve_stokes`."""
    ng = ngsolve()
    check_viscosity(viscosity)
    require(domain.element == "taylor-hood", "element", domain.element,
            "must be taylor-hood for slip spheres")
    require(len(domain.spheres) > 0, "domain.spheres", 0, "must hold at least one sphere")
    require(penalty > 0, "penalty", penalty, "must be positive")
    names = {s.name for s in domain.spheres}
    walls = "|".join(w for w in domain.walls if w not in names)
    t0 = time.perf_counter()
    with task_manager(threads):
        V = ng.VectorH1(domain.mesh, order=domain.order, dirichlet=walls)
        Q = ng.H1(domain.mesh, order=domain.order - 1)
        if domain.periodic:
            V, Q = ng.Periodic(V), ng.Periodic(Q)
        X = V * Q * ng.NumberSpace(domain.mesh)
        (u, p, lam), (v, q, mu) = X.TnT()
        dxe = dx(domain.element)
        form = ng.BilinearForm(X)
        form += (viscous_form(u, v, viscosity) - ng.div(u) * q - ng.div(v) * p
                 + p * mu + q * lam) * dxe
        h = ng.specialcf.mesh_size
        for s in domain.spheres:
            n = (ng.CF((ng.x, ng.y, ng.z)) - ng.CF(s.center)) / s.radius
            un, vn = ng.InnerProduct(u, n), ng.InnerProduct(v, n)

            def normal_stress(w, r, n=n):
                return 2.0 * viscosity * ng.InnerProduct(ng.Sym(ng.Grad(w)) * n, n) - r

            surface = ng.ds(skeleton=True, definedon=domain.mesh.Boundaries(s.name))
            form += (-normal_stress(u, p) * vn - normal_stress(v, q) * un
                     + penalty * viscosity / h * un * vn) * surface
        form.Assemble()
        load = ng.LinearForm(X)
        load += ng.InnerProduct(ng.CF(tuple(float(x) for x in body_force)), v) * dxe
        load.Assemble()
        sol = ng.GridFunction(X)
        sol.vec.data = form.mat.Inverse(X.FreeDofs(), inverse="umfpack") * load.vec
        t_solve = time.perf_counter()
        gu = ng.GridFunction(V)
        gp = ng.GridFunction(Q)
        gu.vec.data = sol.components[0].vec
        gp.vec.data = sol.components[1].vec
        # consistent forces from the residual of the plain Stokes forms (no Nitsche terms)
        uu, vv = V.TnT()
        pp = Q.TrialFunction()
        a = ng.BilinearForm(viscous_form(uu, vv, viscosity) * dxe).Assemble()
        bt = ng.BilinearForm(trialspace=Q, testspace=V)
        bt += -ng.div(vv) * pp * dxe
        bt.Assemble()
        f = body_force_form(V, body_force, domain.element)
        residual = f.vec.CreateVector()
        residual.data = f.vec - a.mat * gu.vec - bt.mat * gp.vec
    return FlowField(domain, gu, gp, viscosity, tuple(float(x) for x in body_force), residual,
                     {"method": "stokes-slip-nitsche", "element": domain.element,
                      "penalty": penalty, "unknowns": X.ndof,
                      "solve_s": t_solve - t0, "wall_s": time.perf_counter() - t0})
