"""Finite-element spaces and the linear-algebra pieces the flow solvers share.

Taylor–Hood: velocity in continuous P_k (vector), pressure in continuous P_(k-1), both
periodic where the domain is. The velocity operators (viscous Laplacian, mass) act on each
Cartesian component alike, so one scalar factorization or one scalar algebraic-multigrid
hierarchy serves all three components (:func:`componentwise`).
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


def dx():
    """Volume integration symbol for all flow forms (see :data:`BONUS_INTORDER`)."""
    return ngsolve().dx(bonus_intorder=BONUS_INTORDER)


def ngsolve():
    from nanorheo.fem.mesh import load_ngsolve

    return load_ngsolve()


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


def taylor_hood(domain):
    """(velocity space, pressure space, scalar velocity-component space) on ``domain``.

    On slip planes (``domain.slip``) only the normal velocity component is fixed; the scalar
    space then does not describe every component (see :func:`require_no_slip_planes`).
    """
    ng = ngsolve()
    k = domain.order
    normal = {f"dirichlet{axis}": names for axis, names in domain.slip.items()}
    V = ng.VectorH1(domain.mesh, order=k, dirichlet=domain.dirichlet, **normal)
    Q = ng.H1(domain.mesh, order=k - 1)
    S = ng.H1(domain.mesh, order=k, dirichlet=domain.dirichlet)
    if domain.periodic:
        V, Q, S = ng.Periodic(V), ng.Periodic(Q), ng.Periodic(S)
    return V, Q, S


def require_no_slip_planes(domain, solver: str) -> None:
    """The componentwise preconditioners assume every velocity component has the same
    Dirichlet boundaries, which symmetry planes and slip walls break."""
    require(not domain.slip, "domain.slip", dict(domain.slip),
            f"must be empty for {solver} (nanorheo.fem.navier_stokes handles slip planes)")


def scalar_inverse(form, space, kind: str, freedofs=None):
    """Approximate inverse of the assembled scalar SPD ``form``: its sparse Cholesky factor, or
    an ``h1amg`` preconditioner registered on the (not yet assembled) form. Assembles it."""
    ng = ngsolve()
    require(kind in VELOCITY_SOLVERS, "velocity_solver", kind,
            f"must be one of {', '.join(VELOCITY_SOLVERS)}")
    if kind == "amg":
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
        interpolate(gf, cf, domain, domain.order, vector=True,
                    definedon=domain.mesh.Boundaries("|".join(values)))


def interpolate(gf, cf, domain, order: int, vector: bool, definedon=None) -> None:
    """``gf.Set(cf)`` that is right on periodic spaces too.

    On a mesh identified in two directions (the periodic channel) NGSolve's ``Set`` into a
    ``Periodic`` space leaves dofs on the identified edges wrong (a constant comes out with
    zeros there); the same dof numbering holds in the plain space, where ``Set`` is right, so
    the values are set there and copied.
    """
    ng = ngsolve()
    kw = {} if definedon is None else {"definedon": definedon}
    if not domain.periodic:
        gf.Set(cf, **kw)
        return
    plain = (ng.VectorH1 if vector else ng.H1)(domain.mesh, order=order)
    require(plain.ndof == gf.space.ndof, "space", gf.space.ndof,
            f"must number its dofs like the plain order-{order} space ({plain.ndof})")
    tmp = ng.GridFunction(plain)
    tmp.Set(cf, **kw)
    gf.vec.data = tmp.vec


def body_force_form(space, body_force):
    """Assembled load vector (f, v) of a uniform body force (a zero force: the zero vector)."""
    ng = ngsolve()
    v = space.TestFunction()
    form = ng.LinearForm(space)
    if any(float(x) != 0.0 for x in body_force):
        form += ng.InnerProduct(ng.CF(tuple(float(x) for x in body_force)), v) * dx()
    return form.Assemble()


def subtract_mean(gf, domain) -> None:
    """Shift the Taylor–Hood pressure ``gf`` on ``domain`` by a constant so its integral over
    the fluid vanishes (the pressure's free constant)."""
    ng = ngsolve()
    mesh = domain.mesh
    mean = ng.Integrate(gf, mesh) / ng.Integrate(ng.CF(1.0), mesh)
    one = ng.GridFunction(gf.space)
    interpolate(one, ng.CF(1.0), domain, domain.order - 1, vector=False)
    gf.vec.data -= mean * one.vec
