"""Hydrodynamic force and torque on resolved spheres — the coupling interface to particle
integrators.

Residual-based ("consistent") forces: with the discrete momentum residual
r(w) = (f, w) - a((u, p), w) evaluated for a test function w that equals a rigid motion on
one sphere's surface degrees of freedom and vanishes at all others, r(w) is the force (w = e_i)
or torque (w = e_i x (x - x_c)) the fluid exerts on that sphere, exactly in balance with the
discrete momentum equations (it needs no surface derivative of u and converges like the
solution's energy error). The surface-traction integral is offered as a cross-check.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nanorheo.fem.spaces import interpolate, ngsolve


@dataclass(frozen=True)
class SphereForce:
    """Force and torque (about the centre) exerted by the fluid on one sphere."""

    name: str
    force: np.ndarray
    torque: np.ndarray

    def to_dict(self) -> dict:
        return {"name": self.name, "force": self.force.tolist(), "torque": self.torque.tolist()}


def rigid_test_functions(space, domain, sphere):
    """Six vectors of ``space``: e_i and e_i x (x - x_c) on the surface dofs of ``sphere``,
    zero elsewhere (exact on curved P2 surfaces: both fields are polynomials of degree <= 1
    in x; with the MINI element the surface dofs are the P1 vertex values, and the cell
    bubbles vanish on every face)."""
    ng = ngsolve()
    gf = ng.GridFunction(space)
    where = domain.mesh.Boundaries(sphere.name)
    r = ng.CF((ng.x, ng.y, ng.z)) - ng.CF(sphere.center)
    out = []
    for i in range(3):
        e = ng.CF(tuple(1.0 if j == i else 0.0 for j in range(3)))
        for field in (e, ng.Cross(e, r)):
            gf.vec[:] = 0.0
            interpolate(gf, field, domain, "velocity", definedon=where)
            out.append(gf.vec.CreateVector())
            out[-1].data = gf.vec
    return out[0::2], out[1::2]


def residual_forces(residual, space, domain) -> list[SphereForce]:
    """Force and torque on each sphere of ``domain`` from the momentum residual vector
    ``residual`` = f - A u - B^T p (assembled over all dofs, Dirichlet rows included)."""
    out = []
    for s in domain.spheres:
        forces, torques = rigid_test_functions(space, domain, s)
        out.append(SphereForce(s.name,
                               np.array([residual.InnerProduct(w) for w in forces]),
                               np.array([residual.InnerProduct(w) for w in torques])))
    return out


def traction_forces(velocity, pressure, viscosity: float, domain) -> list[SphereForce]:
    """Force and torque from integrating the traction sigma n over each sphere surface
    (sigma = -p I + mu (grad u + grad u^T), n out of the sphere). A cross-check of
    :func:`residual_forces`: it converges one order slower (it differentiates u)."""
    ng = ngsolve()
    n = -ng.specialcf.normal(3)  # Netgen's boundary normal points out of the fluid
    # the velocity gradient from the adjacent volume element (on a boundary element NGSolve
    # would evaluate only the surface gradient, zero on a no-slip wall)
    grad = ng.BoundaryFromVolumeCF(ng.Grad(velocity))
    sigma = -pressure * ng.Id(3) + viscosity * (grad + grad.trans)
    t = sigma * n
    out = []
    for s in domain.spheres:
        where = domain.mesh.Boundaries(s.name)
        r = ng.CF((ng.x, ng.y, ng.z)) - ng.CF(s.center)
        f = ng.Integrate(t, domain.mesh, ng.BND, definedon=where)
        tq = ng.Integrate(ng.Cross(r, t), domain.mesh, ng.BND, definedon=where)
        out.append(SphereForce(s.name, np.array(f), np.array(tq)))
    return out
