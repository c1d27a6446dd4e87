"""Finite-element spaces and the linear-algebra pieces the flow solvers share.

Two inf-sup stable velocity/pressure pairs, chosen by ``domain.element``, both periodic where
the domain is:

- ``"taylor-hood"``: velocity in continuous P_k (vector), pressure in continuous P_(k-1),
  k = ``domain.order`` (2 or 3; the geometry is curved to the same order);
- ``"mini"`` (Arnold, Brezzi & Fortin, Calcolo 21, 337 (1984), doi:10.1007/BF02576171):
  velocity in continuous P1 enriched by the quartic bubble lambda_1 lambda_2 lambda_3 lambda_4
  of each tetrahedron (one dof per cell and component), pressure in continuous P1; the
  lowest-order stable pair (``domain.order`` is then the geometry order only, 1 or 2).

The velocity operators (viscous Laplacian, mass) act on each Cartesian component alike, so one
scalar factorization or one scalar algebraic-multigrid hierarchy on the matching scalar space
(same dofs as one velocity component, bubbles included) serves all three components
(:func:`componentwise`).
"""

from __future__ import annotations

import contextlib

from nanorheo.core.errors import require

#: velocity preconditioners: exact sparse Cholesky of the scalar operator (robust, cost grows
#: faster than the unknowns) or NGSolve's algebraic multigrid ``h1amg`` (near-linear)
VELOCITY_SOLVERS = ("cholesky", "amg")


#: extra quadrature order on curved elements: with it (div v, 1) = 0 holds to rounding for
#: every velocity test function v (default order leaves ~3e-7), so the constant pressure is
#: an exact null mode and the projection's steady state is exactly the coupled one
BONUS_INTORDER = 2


#: extra quadrature order for the MINI element on top of :data:`BONUS_INTORDER`: NGSolve
#: takes an element's order from its vertices (1), not from the quartic bubble, so by
#: default it would integrate (grad b, grad b) (degree 6) at order 0 + bonus and (b, b)
#: (degree 8) at 2 + bonus; 6 more give the orders of an order-4 element (K at c = 0.125,
#: maxh 0.15, straight elements: 5.182 under-integrated, 5.343 with these orders and with 4
#: more, exact; curved: 5.386 against 5.591)
MINI_BONUS_INTORDER = 6


def dx(element: str = "taylor-hood"):
    """Volume integration symbol for all flow forms of ``element`` (see
    :data:`BONUS_INTORDER`, :data:`MINI_BONUS_INTORDER`)."""
    bonus = BONUS_INTORDER + (MINI_BONUS_INTORDER if element == "mini" else 0)
    return ngsolve().dx(bonus_intorder=bonus)


#: quiet Netgen/NGSolve unless the user asks (ngsolve.ngsglobals.msg_level)
_MSG_LEVEL = 0


def ngsolve():
    """The ngsolve module (imported on first use), with its console output silenced."""
    import ngsolve as ng

    ng.ngsglobals.msg_level = _MSG_LEVEL
    return ng


@contextlib.contextmanager
def task_manager(threads: int | None):
    """NGSolve's thread pool with ``threads`` workers (None: NGSolve's default) for the block."""
    ng = ngsolve()
    if threads is not None:
        require(isinstance(threads, int) and threads >= 1, "threads", threads,
                "must be a positive integer")
        ng.SetNumThreads(threads)
    with ng.TaskManager():
        yield


#: velocity/pressure pairs (``Domain.element``): Taylor–Hood P_k/P_(k-1) and MINI P1+bubble/P1
ELEMENTS = ("taylor-hood", "mini")


def check_element(element) -> None:
    """One-line error unless ``element`` names a pair of :data:`ELEMENTS`."""
    require(element in ELEMENTS, "element", element, f"must be one of {', '.join(ELEMENTS)}")


def velocity_space(domain, *, scalar: bool = False, boundary: bool = True,
                   periodic: bool = True):
    """The velocity space of ``domain.element`` (``scalar``: one Cartesian component, for the
    componentwise preconditioners), with the domain's Dirichlet walls and slip planes where
    ``boundary``, wrapped in ``Periodic`` where ``periodic`` and the domain is.

    MINI: continuous P1 with the cell order raised to 4 on tetrahedra and faces and edges kept
    at order 1, so exactly one interior dof per cell, the quartic bubble (NGSolve's H1 basis
    of order 4 has (4-1)(4-2)(4-3)/6 = 1 cell function on a tetrahedron). NGSolve's
    ``VectorH1`` stores three such scalar spaces one after another, so the scalar space has
    the dofs of one component in the same order (checked in the tests).
    """
    ng = ngsolve()
    kw = {}
    if boundary:
        kw["dirichlet"] = domain.dirichlet
        if not scalar:
            kw.update({f"dirichlet{axis}": names for axis, names in domain.slip.items()})
    make = ng.H1 if scalar else ng.VectorH1
    if domain.element == "mini":
        space = make(domain.mesh, order=1, **kw)
        space.SetOrder(ng.TET, 4)
        space.Update()
    else:
        space = make(domain.mesh, order=domain.order, **kw)
    return ng.Periodic(space) if periodic and domain.periodic else space


def pressure_space(domain, *, periodic: bool = True):
    """Continuous pressure space of ``domain.element``: P_(k-1) (Taylor–Hood) or P1 (MINI)."""
    ng = ngsolve()
    order = 1 if domain.element == "mini" else domain.order - 1
    space = ng.H1(domain.mesh, order=order)
    return ng.Periodic(space) if periodic and domain.periodic else space


def flow_spaces(domain):
    """(velocity space, pressure space, scalar velocity-component space) of
    ``domain.element`` on ``domain``.

    On slip planes (``domain.slip``) only the normal velocity component is fixed; the scalar
    space then does not describe every component (see :func:`require_no_slip_planes`).
    """
    check_element(domain.element)
    return (velocity_space(domain), pressure_space(domain),
            velocity_space(domain, scalar=True))


def require_no_slip_planes(domain, solver: str) -> None:
    """The componentwise preconditioners assume every velocity component has the same
    Dirichlet boundaries, which symmetry planes and slip walls break."""
    require(not domain.slip, "domain.slip", dict(domain.slip),
            f"must be empty for {solver} (nanorheo.fem.navier_stokes handles slip planes)")


def scalar_inverse(form, space, kind: str, freedofs=None, element: str = "taylor-hood"):
    """Approximate inverse of the assembled scalar SPD ``form``: its sparse Cholesky factor, or
    an ``h1amg`` preconditioner registered on the (not yet assembled) form. Assembles it.

    MINI (``element``): ``h1amg`` on the space with cell bubbles is slow (scalar Laplacian,
    5 k dofs: setup 2.3 s, 11 CG iterations 1.5 s); instead NGSolve's BDDC, whose wire basket
    is the vertex dofs alone here, eliminates the bubbles cell by cell (exactly) and applies
    ``h1amg`` to the P1 Schur complement (the same CG: setup 0.03 s, 12 iterations 0.02 s).
    """
    ng = ngsolve()
    require(kind in VELOCITY_SOLVERS, "velocity_solver", kind,
            f"must be one of {', '.join(VELOCITY_SOLVERS)}")
    check_element(element)
    if kind == "amg":
        if element == "mini":
            pre = ng.Preconditioner(form, "bddc", coarsetype="h1amg")
        else:
            pre = ng.Preconditioner(form, "h1amg")
        form.Assemble()
        return pre.mat
    form.Assemble()
    return form.mat.Inverse(space.FreeDofs() if freedofs is None else freedofs,
                            inverse="sparsecholesky")


def componentwise(scalar_op, scalar_ndof: int, dim: int = 3):
    """The block-diagonal operator diag(op, op, op) on a VectorH1 vector (NGSolve stores the
    components one after another)."""
    ng = ngsolve()
    blocks = []
    for i in range(dim):
        emb = ng.la.Embedding(dim * scalar_ndof, ng.IntRange(i * scalar_ndof,
                                                             (i + 1) * scalar_ndof))
        blocks.append(emb @ scalar_op @ emb.T)
    total = blocks[0]
    for b in blocks[1:]:
        total = total + b
    return total


def as_vector_cf(value):
    """A 3-vector coefficient from a tuple of numbers or an NGSolve CoefficientFunction."""
    ng = ngsolve()
    if isinstance(value, ng.CoefficientFunction):
        return value
    vals = tuple(float(v) for v in value)
    require(len(vals) == 3, "vector", value, "must have 3 components")
    return ng.CF(vals)


def set_boundary_velocity(gf, domain, boundary_velocity: dict | None) -> None:
    """Prescribe velocities on named walls of ``domain`` (others stay no-slip, zero).

    One ``Set`` over all named walls with a piecewise coefficient: NGSolve's ``Set`` with
    ``definedon`` zeroes every other dof, so setting wall after wall would keep the last only.
    """
    gf.vec[:] = 0.0
    values = dict(boundary_velocity or {})
    for name in values:
        require(name in domain.walls, "boundary_velocity", name,
                f"must name a wall of the domain: {', '.join(domain.walls)}")
    if values:
        cf = domain.mesh.BoundaryCF({name: as_vector_cf(v) for name, v in values.items()},
                                    default=ngsolve().CF((0.0, 0.0, 0.0)))
        interpolate(gf, cf, domain, "velocity",
                    definedon=domain.mesh.Boundaries("|".join(values)))


#: what :func:`interpolate` sets: a velocity or a pressure GridFunction of the domain
FIELDS = ("velocity", "pressure")


def interpolate(gf, cf, domain, field: str, definedon=None) -> None:
    """``gf.Set(cf)`` that is right on periodic spaces too; ``gf`` lives in the ``field``
    ("velocity" or "pressure") space of ``domain`` (:func:`flow_spaces`).

    On a mesh identified in two directions (the periodic channel) NGSolve's ``Set`` into a
    ``Periodic`` space leaves dofs on the identified edges wrong (a constant comes out with
    zeros there); the same dof numbering holds in the plain space, where ``Set`` is right, so
    the values are set there and copied.
    """
    ng = ngsolve()
    require(field in FIELDS, "field", field, f"must be one of {', '.join(FIELDS)}")
    kw = {} if definedon is None else {"definedon": definedon}
    if not domain.periodic:
        gf.Set(cf, **kw)
        return
    if field == "velocity":
        plain = velocity_space(domain, boundary=False, periodic=False)
    else:
        plain = pressure_space(domain, periodic=False)
    require(plain.ndof == gf.space.ndof, "space", gf.space.ndof,
            f"must number its dofs like the plain {domain.element} {field} space "
            f"({plain.ndof})")
    tmp = ng.GridFunction(plain)
    tmp.Set(cf, **kw)
    gf.vec.data = tmp.vec


def body_force_form(space, body_force, element: str = "taylor-hood"):
    """Assembled load vector (f, v) of a uniform body force (a zero force: the zero vector)
    on the velocity ``space`` of ``element``."""
    ng = ngsolve()
    v = space.TestFunction()
    form = ng.LinearForm(space)
    if any(float(x) != 0.0 for x in body_force):
        form += ng.InnerProduct(ng.CF(tuple(float(x) for x in body_force)), v) * dx(element)
    return form.Assemble()


def subtract_mean(gf, domain) -> None:
    """Shift the pressure ``gf`` on ``domain`` by a constant so its integral over the fluid
    vanishes (the pressure's free constant)."""
    ng = ngsolve()
    mesh = domain.mesh
    mean = ng.Integrate(gf, mesh) / ng.Integrate(ng.CF(1.0), mesh)
    one = ng.GridFunction(gf.space)
    interpolate(one, ng.CF(1.0), domain, "pressure")
    gf.vec.data -= mean * one.vec
