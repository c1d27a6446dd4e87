"""Meshes for the finite-element solver (Netgen/OCC): periodic cells holding spheres, a
periodic channel between walls, and a sphere inside a spherical shell.

Every builder returns a :class:`Domain`: the NGSolve mesh (sphere surfaces curved to the
element order), which boundaries carry no-slip (Dirichlet) conditions, whether the outer faces
are periodic, and the spheres (name, centre, radius) on which forces are measured. Lengths are
in the solver's units (any consistent set; the studies use the cell edge as unit).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from nanorheo.core.errors import require
from nanorheo.fem.spaces import check_element, ngsolve


@dataclass(frozen=True)
class SphereSurface:
    """One resolved sphere: boundary name in the mesh, centre and radius."""

    name: str
    center: tuple[float, float, float]
    radius: float

    @property
    def volume(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius ** 3


@dataclass
class Domain:
    """A meshed fluid region.

    ``walls`` are the boundary names with prescribed (no-slip or moving) velocity, ``periodic``
    tells whether the outer faces are identified, ``cell_volume`` is the volume of the whole
    periodic cell or enclosing region (fluid plus spheres), ``maxh`` the mesh size asked of
    Netgen before ``refinements`` uniform refinements (each halves h). ``slip`` maps a
    velocity component ("x", "y", "z") to the boundary-name pattern where that component is
    held at zero and the traction conjugate to it is free (symmetry planes and free-slip walls:
    the normal component; planes of the reversed-mirror symmetry of Stokes flow: the tangential
    ones); ``outflow`` names the boundaries where the normal traction is free, which fixes the
    pressure's constant; ``copies`` is how many mirror images make the physical domain (forces
    on a sphere cut by symmetry planes are ``copies`` times the computed ones). ``element``
    is the velocity/pressure pair the solvers use (:data:`nanorheo.fem.spaces.ELEMENTS`):
    "taylor-hood" (velocity order ``order``, pressure ``order`` - 1) or "mini" (P1 + cell
    bubble / P1); ``order`` is also the order to which the mesh is curved.
    """

    mesh: object
    walls: tuple[str, ...]
    periodic: bool
    cell_volume: float
    spheres: tuple[SphereSurface, ...] = ()
    maxh: float = 0.0
    order: int = 2
    refinements: int = 0
    description: str = ""
    extra: dict = field(default_factory=dict)
    slip: dict = field(default_factory=dict)
    copies: int = 1
    outflow: tuple[str, ...] = ()
    element: str = "taylor-hood"

    def __post_init__(self) -> None:
        check_element(self.element)

    @property
    def h(self) -> float:
        """Nominal mesh size: maxh halved once per uniform refinement."""
        return self.maxh / 2 ** self.refinements

    @property
    def dirichlet(self) -> str:
        """Netgen boundary-name pattern of the velocity Dirichlet boundaries."""
        return "|".join(self.walls)

    @property
    def fluid_volume(self) -> float:
        ng = ngsolve()
        return float(ng.Integrate(ng.CF(1.0) * ng.dx, self.mesh))

    @property
    def volume_fraction(self) -> float:
        return sum(s.volume for s in self.spheres) / self.cell_volume

    def refined(self) -> Domain:
        """This domain once more uniformly refined (new points on the true sphere surface).
        Netgen refines the mesh in place: the returned Domain replaces this one, whose mesh
        (and any solution on it) must not be used afterwards."""
        self.mesh.ngmesh.Refine()
        mesh = ngsolve().Mesh(self.mesh.ngmesh)
        mesh.Curve(self.order)
        return Domain(mesh, self.walls, self.periodic, self.cell_volume, self.spheres, self.maxh,
                      self.order, self.refinements + 1, self.description, dict(self.extra),
                      dict(self.slip), self.copies, self.outflow, self.element)


def identify_periodic(shape) -> None:
    from netgen.occ import IdentificationType, X, Y, Z

    for axis, name in ((X, "x"), (Y, "y"), (Z, "z")):
        shape.faces.Min(axis).Identify(shape.faces.Max(axis), f"periodic_{name}",
                                       IdentificationType.PERIODIC)


def check_mesh_size(maxh: float, smallest: float, what: str, field: str = "maxh") -> None:
    require(maxh > 0 and math.isfinite(maxh), field, maxh, "must be a positive number")
    require(maxh <= smallest, field, maxh,
            f"must not exceed the {what} ({smallest:.4g}): the surface would not be resolved")


def check_order(order: int) -> None:
    require(order in (2, 3), "order", order, "must be 2 (Taylor–Hood P2/P1) or 3 (P3/P2)")


#: geometry order of MINI meshes unless asked otherwise: sphere surfaces curved to second
#: order, so the geometry error (O(h^3) in the drag) stays below the element's O(h^2) and
#: the observed order is the element's own (docs/fem.md, "MINI element")
MINI_GEOMETRY_ORDER = 2


def element_order(element: str, order: int | None) -> int:
    """The checked mesh (and Taylor–Hood velocity) order for ``element``: ``order`` or its
    default (Taylor–Hood 2; MINI :data:`MINI_GEOMETRY_ORDER`). MINI takes 1 (straight
    elements: a polyhedral sphere) or 2 (curved surfaces)."""
    check_element(element)
    if element == "taylor-hood":
        order = 2 if order is None else order
        check_order(order)
    else:
        order = MINI_GEOMETRY_ORDER if order is None else order
        require(order in (1, 2), "order", order,
                "must be 1 (straight) or 2 (curved) geometry for the MINI element")
    return order


def periodic_spheres(centers, radius: float, length: float = 1.0, *, maxh: float,
                     order: int | None = None, refinements: int = 0,
                     min_gap: float = 1e-3, element: str = "taylor-hood",
                     sphere_maxh: float | None = None) -> Domain:
    """Cubic periodic cell of edge ``length`` with no-slip spheres of ``radius`` at ``centers``.

    Spheres must lie inside the cell (they may not cross its faces: identified faces must
    mesh alike) and must not overlap or touch any other sphere or periodic image (surface gap
    at least ``min_gap`` x radius). Boundaries are named ``sphere0``, ``sphere1``, ...
    ``element`` and ``order``: see :class:`Domain` and :func:`element_order`;
    ``sphere_maxh``: a finer mesh size on the sphere surfaces (default ``maxh``).
    """
    ng = ngsolve()
    from netgen.occ import Box, OCCGeometry, Pnt

    require(length > 0 and math.isfinite(length), "length", length, "must be positive")
    order = element_order(element, order)
    centers = _check_sphere_placement(centers, radius, (length,) * 3, (True,) * 3, min_gap,
                                      "cell")
    if sphere_maxh is None:
        check_mesh_size(maxh, radius, "sphere radius")
    else:
        check_mesh_size(maxh, length, "cell edge")
        check_mesh_size(sphere_maxh, radius, "sphere radius", "sphere_maxh")
    shape, spheres = _subtract_spheres(Box(Pnt(0, 0, 0), Pnt(length, length, length)), centers,
                                       radius, sphere_maxh)
    identify_periodic(shape)
    mesh = ng.Mesh(OCCGeometry(shape).GenerateMesh(maxh=maxh))
    for _ in range(refinements):
        mesh.ngmesh.Refine()
    mesh = ng.Mesh(mesh.ngmesh) if refinements else mesh
    mesh.Curve(order)
    return Domain(mesh, tuple(s.name for s in spheres), True, length ** 3, spheres,
                  maxh, order, refinements,
                  f"periodic cell L = {length:g} with {len(spheres)} sphere(s) of radius "
                  f"{radius:g}", element=element)


def _check_sphere_placement(centers, radius: float, lengths, periodic, min_gap: float,
                            what: str) -> np.ndarray:
    """Spheres of ``radius`` at ``centers`` inside the box [0, lengths] (none may cross a face:
    identified faces must mesh alike, walls must stay outside), with surface gaps of at least
    ``min_gap`` x radius to each other (minimum image along the ``periodic`` axes)."""
    centers = np.atleast_2d(np.asarray(centers, dtype=float))
    require(centers.ndim == 2 and centers.shape[1] == 3 and len(centers) >= 1, "centers",
            centers.shape, "must be a list of (x, y, z) points")
    require(radius > 0 and math.isfinite(radius), "radius", radius, "must be positive")
    lengths = np.asarray(lengths, dtype=float)
    gap = min_gap * radius
    for i, c in enumerate(centers):
        inside = np.all(c - radius >= gap) and np.all(c + radius <= lengths - gap)
        require(bool(inside), f"centers[{i}]", tuple(float(x) for x in c),
                f"sphere of radius {radius:g} crosses the {what} boundary: coordinate d must "
                f"lie in [{radius + gap:.6g}, L_d - {radius + gap:.6g}] with L = "
                f"{tuple(float(x) for x in lengths)}")
    wrap = np.asarray(periodic, dtype=float)
    for i in range(len(centers)):
        for j in range(i + 1, len(centers)):
            d = centers[j] - centers[i]
            d -= wrap * lengths * np.round(d / lengths)
            dist = float(np.linalg.norm(d))
            require(dist >= 2 * radius + gap, f"centers[{j}]", tuple(float(x) for x in centers[j]),
                    f"sphere {j} overlaps sphere {i} (centre distance {dist:.6g} < "
                    f"{2 * radius + gap:.6g} = 2 radius + gap)")
    # periodic images: a sphere near a face is within 2a of its own image only through the
    # face, which the crossing check excludes
    return centers


def _subtract_spheres(shape, centers, radius: float, sphere_maxh: float | None = None):
    """(shape minus the balls, their SphereSurface records named sphere0, sphere1, ...)."""
    from netgen.occ import Pnt, Sphere

    spheres = []
    for i, c in enumerate(centers):
        ball = Sphere(Pnt(*c), radius)
        ball.faces.name = f"sphere{i}"
        if sphere_maxh is not None:
            ball.faces.maxh = sphere_maxh
        shape = shape - ball
        spheres.append(SphereSurface(f"sphere{i}", tuple(float(x) for x in c), float(radius)))
    return shape, tuple(spheres)


def sphere_radius(volume_fraction: float, per_side: int = 1, length: float = 1.0) -> float:
    """Radius of the spheres of a simple cubic array with ``per_side``^3 spheres in the cell."""
    return length / per_side * (3.0 * volume_fraction / (4.0 * math.pi)) ** (1.0 / 3.0)


#: volume fraction of touching spheres in a simple cubic array (pi / 6)
SC_CLOSE_PACKING = math.pi / 6.0


def simple_cubic_cell(volume_fraction: float, *, maxh: float, per_side: int = 1,
                      length: float = 1.0, order: int | None = None, refinements: int = 0,
                      element: str = "taylor-hood", sphere_maxh: float | None = None) -> Domain:
    """Periodic cell with a ``per_side``^3 simple cubic array of spheres at ``volume_fraction``
    (the Zick–Homsy problem; the spheres sit at the centres of the sub-cubes). ``element``:
    "taylor-hood" or "mini" (:class:`Domain`); ``sphere_maxh``: see :func:`periodic_spheres`."""
    order = element_order(element, order)
    require(0 < volume_fraction < SC_CLOSE_PACKING, "volume_fraction", volume_fraction,
            f"must lie in (0, {SC_CLOSE_PACKING:.4f}) (pi/6: touching spheres)")
    require(isinstance(per_side, int) and 1 <= per_side <= 5, "per_side", per_side,
            "must be an integer in 1..5")
    a = sphere_radius(volume_fraction, per_side, length)
    step = length / per_side
    gap = step - 2 * a
    require(gap >= 1e-3 * a, "volume_fraction", volume_fraction,
            f"spheres nearly touch (gap {gap:.3g}); must be below {SC_CLOSE_PACKING:.4f}")
    grid = (np.arange(per_side) + 0.5) * step
    centers = np.array([(x, y, z) for x in grid for y in grid for z in grid])
    dom = periodic_spheres(centers, a, length, maxh=maxh, order=order, refinements=refinements,
                           min_gap=0.0, element=element, sphere_maxh=sphere_maxh)
    dom.description = (f"simple cubic array, c = {volume_fraction:g}, {per_side}^3 sphere(s) "
                       f"of radius {a:.5g} in a periodic cell L = {length:g}")
    dom.extra["volume_fraction"] = volume_fraction
    return dom


def symmetric_cubic_cell(volume_fraction: float, *, maxh: float, length: float = 1.0,
                         order: int | None = None, element: str = "taylor-hood") -> Domain:
    """One eighth of the simple cubic cell for flow along x: the octant [0, L/2]^3 with an
    eighth of the sphere at the corner (centre at the origin). Planes y = 0, L/2 (``y_planes``)
    and z = 0, L/2 (``z_planes``) are mirror planes (normal velocity zero); on x = 0, L/2
    (``x_planes``) Stokes flow is symmetric under the mirror x -> -x combined with flow
    reversal, so u_y = u_z = 0 and p = 0 there (free normal traction). 8 copies.
    ``element``: "taylor-hood" or "mini" (:class:`Domain`)."""
    ng = ngsolve()
    from netgen.occ import Box, OCCGeometry, Pnt, Sphere, X, Y, Z

    order = element_order(element, order)
    require(0 < volume_fraction < SC_CLOSE_PACKING, "volume_fraction", volume_fraction,
            f"must lie in (0, {SC_CLOSE_PACKING:.4f}) (pi/6: touching spheres)")
    require(length > 0 and math.isfinite(length), "length", length, "must be positive")
    a = sphere_radius(volume_fraction, 1, length)
    half = 0.5 * length
    require(half - a >= 1e-3 * a, "volume_fraction", volume_fraction,
            f"spheres nearly touch; must be below {SC_CLOSE_PACKING:.4f}")
    check_mesh_size(maxh, a, "sphere radius")
    box = Box(Pnt(0, 0, 0), Pnt(half, half, half))
    for axis, name in ((X, "x_planes"), (Y, "y_planes"), (Z, "z_planes")):
        box.faces.Min(axis).name = name
        box.faces.Max(axis).name = name
    ball = Sphere(Pnt(0, 0, 0), a)
    ball.faces.name = "sphere0"
    mesh = ng.Mesh(OCCGeometry(box - ball).GenerateMesh(maxh=maxh))
    mesh.Curve(order)
    return Domain(mesh, ("sphere0",), False, half ** 3,
                  (SphereSurface("sphere0", (0.0, 0.0, 0.0), a),), maxh, order, 0,
                  f"simple cubic array, c = {volume_fraction:g}: octant of the cell L = "
                  f"{length:g} with symmetry planes (flow along x)",
                  {"volume_fraction": volume_fraction},
                  {"y": "x_planes|y_planes", "z": "x_planes|z_planes"}, 8, ("x_planes",),
                  element)


def channel(length: float = 1.0, width: float = 1.0, height: float = 1.0, *, maxh: float,
            order: int = 2, centers=(), radius: float = 0.0, sphere_maxh: float | None = None,
            min_gap: float = 1e-2) -> Domain:
    """Plane channel: periodic in x and y, no-slip walls ``bottom`` (z = 0) and ``top``
    (z = height): Poiseuille flow under a body force along x, Couette flow with moving walls.
    Optionally spheres ``sphere0``, ``sphere1``, ... of ``radius`` at ``centers`` (inside the
    box, clear of each other, the walls and the periodic faces by ``min_gap`` x radius; mesh
    size ``sphere_maxh`` on their surfaces)."""
    ng = ngsolve()
    from netgen.occ import Box, IdentificationType, OCCGeometry, Pnt, X, Y, Z

    for name, value in (("length", length), ("width", width), ("height", height)):
        require(value > 0 and math.isfinite(value), name, value, "must be positive")
    check_order(order)
    check_mesh_size(maxh, height, "channel height")
    shape = Box(Pnt(0, 0, 0), Pnt(length, width, height))
    shape.faces.Min(Z).name = "bottom"
    shape.faces.Max(Z).name = "top"
    spheres = ()
    if len(centers):
        centers = _check_sphere_placement(centers, radius, (length, width, height),
                                          (True, True, False), min_gap, "channel")
        check_mesh_size(sphere_maxh or maxh, radius, "sphere radius")
        shape, spheres = _subtract_spheres(shape, centers, radius, sphere_maxh)
    for axis, name in ((X, "x"), (Y, "y")):
        shape.faces.Min(axis).Identify(shape.faces.Max(axis), f"periodic_{name}",
                                       IdentificationType.PERIODIC)
    mesh = ng.Mesh(OCCGeometry(shape).GenerateMesh(maxh=maxh))
    mesh.Curve(order)
    return Domain(mesh, ("bottom", "top") + tuple(s.name for s in spheres), True,
                  length * width * height, spheres, maxh, order, 0,
                  f"channel {length:g} x {width:g} x {height:g}, walls at z = 0 and {height:g}"
                  + (f", {len(spheres)} sphere(s) of radius {radius:g}" if spheres else ""),
                  {"height": height, "length": length, "width": width})


def spherical_shell(inner_radius: float, outer_radius: float, *, maxh: float,
                    order: int = 2, inner_maxh: float | None = None) -> Domain:
    """Fluid between a sphere ``sphere0`` (radius ``inner_radius``) and a concentric fixed
    spherical wall ``outer`` (for the rotating-sphere torque check)."""
    ng = ngsolve()
    from netgen.occ import OCCGeometry, Pnt, Sphere

    require(inner_radius > 0, "inner_radius", inner_radius, "must be positive")
    require(outer_radius > 1.05 * inner_radius, "outer_radius", outer_radius,
            f"must exceed 1.05 x inner_radius = {1.05 * inner_radius:g}")
    check_order(order)
    check_mesh_size(inner_maxh or maxh, inner_radius, "inner radius")
    outer = Sphere(Pnt(0, 0, 0), outer_radius)
    outer.faces.name = "outer"
    ball = Sphere(Pnt(0, 0, 0), inner_radius)
    ball.faces.name = "sphere0"
    if inner_maxh is not None:
        ball.faces.maxh = inner_maxh
    shape = outer - ball
    mesh = ng.Mesh(OCCGeometry(shape).GenerateMesh(maxh=maxh))
    mesh.Curve(order)
    return Domain(mesh, ("sphere0", "outer"), False, 4.0 / 3.0 * math.pi * outer_radius ** 3,
                  (SphereSurface("sphere0", (0.0, 0.0, 0.0), inner_radius),), maxh, order, 0,
                  f"sphere a = {inner_radius:g} in a spherical shell b = {outer_radius:g}",
                  {"outer_radius": outer_radius})


def sphere_in_uniform_flow(radius: float = 0.5, *, upstream: float = 32.0,
                           downstream: float = 64.0, half_width: float = 32.0,
                           sphere_maxh: float = 0.1, maxh: float = 6.0, wake_maxh: float = 0.4,
                           wake_length: float = 6.0, order: int = 2,
                           grading: float = 0.25) -> Domain:
    """A fixed sphere ``sphere0`` (radius ``radius``, centre at the origin) in a uniform stream
    along +x: the quarter y >= 0, z >= 0 of the box [-upstream, downstream] x
    [-half_width, half_width]^2, with symmetry planes ``sym_y`` (y = 0) and ``sym_z`` (z = 0)
    (flow past a sphere stays axisymmetric up to Re ~ 210). The free stream enters at ``inlet``
    (x = -upstream, prescribed velocity), the lateral faces ``side_y``, ``side_z`` are free-slip
    walls (which the uniform stream satisfies; prescribing the velocity there as well would
    leave Taylor–Hood elements in the inlet corners with every velocity dof fixed, a singular
    pressure), ``outlet`` (x = downstream) is traction-free. The mesh is ``sphere_maxh`` on
    the sphere, ``wake_maxh`` in a box around the axis from x = -3 radius to ``wake_length``
    behind the centre, and grows towards ``maxh`` far away.
    """
    ng = ngsolve()
    from netgen.occ import Box, Glue, OCCGeometry, Pnt, Sphere, X, Y, Z

    require(radius > 0 and math.isfinite(radius), "radius", radius, "must be positive")
    for name, value in (("upstream", upstream), ("downstream", downstream),
                        ("half_width", half_width)):
        require(value >= 4 * radius and math.isfinite(value), name, value,
                f"must be at least 4 x radius = {4 * radius:g}")
    require(wake_length > radius and wake_length + 2 * radius < downstream, "wake_length",
            wake_length, f"must lie in ({radius:g}, {downstream - 2 * radius:g})")
    require(0 < grading <= 1, "grading", grading, "must lie in (0, 1]")
    check_order(order)
    check_mesh_size(sphere_maxh, radius, "sphere radius")
    for name, value in (("wake_maxh", wake_maxh), ("maxh", maxh)):
        require(value >= sphere_maxh and math.isfinite(value), name, value,
                f"must be >= sphere_maxh = {sphere_maxh:g}")
    box = Box(Pnt(-upstream, 0, 0), Pnt(downstream, half_width, half_width))
    box.faces.Min(X).name = "inlet"
    box.faces.Max(X).name = "outlet"
    box.faces.Max(Y).name = "side_y"
    box.faces.Max(Z).name = "side_z"
    box.faces.Min(Y).name = "sym_y"
    box.faces.Min(Z).name = "sym_z"
    ball = Sphere(Pnt(0, 0, 0), radius)
    ball.faces.name = "sphere0"
    ball.faces.maxh = sphere_maxh
    wake_width = min(3 * radius, half_width / 2)
    wake = Box(Pnt(-3 * radius, 0, 0), Pnt(wake_length, wake_width, wake_width))
    wake.faces.Min(Y).name = "sym_y"
    wake.faces.Min(Z).name = "sym_z"
    inner = wake - ball
    inner.solids.maxh = wake_maxh
    shape = Glue([box - wake, inner])
    mesh = ng.Mesh(OCCGeometry(shape).GenerateMesh(maxh=maxh, grading=grading))
    mesh.Curve(order)
    length = upstream + downstream
    return Domain(mesh, ("sphere0", "inlet"), False,
                  length * 4 * half_width ** 2 / 4,
                  (SphereSurface("sphere0", (0.0, 0.0, 0.0), radius),), sphere_maxh, order, 0,
                  f"sphere a = {radius:g} in a uniform stream, box [{-upstream:g}, "
                  f"{downstream:g}] x [{-half_width:g}, {half_width:g}]^2 (quarter)",
                  {"upstream": upstream, "downstream": downstream, "half_width": half_width,
                   "wake_maxh": wake_maxh, "far_maxh": maxh},
                  {"y": "sym_y|side_y", "z": "sym_z|side_z"}, 4, ("outlet",))
