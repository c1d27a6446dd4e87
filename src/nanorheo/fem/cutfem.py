"""Unfitted (CutFEM) Stokes flow around a rigid sphere cut out of a fixed periodic background
mesh (NGSolve add-on ``xfem``, ngsxfem), and a sphere settling through that fixed mesh.

The periodic cube is meshed once (:func:`fixed_mesh_cell`); a sphere is described by the level
set phi = a - |x - x_c| (fluid where phi < 0) and may sit anywhere inside the cell without
re-meshing. Formulation (Taylor–Hood P2/P1 on the active elements, i.e. those with fluid):

- isoparametric geometry of order 2: the mesh is deformed so that the zero level of the
  piecewise-linear level set approximates the sphere to third order (Lehrenfeld 2016,
  ``LevelSetMeshAdaptation``);
- mu (grad u, grad v) - (p, div v) - (q, div u) over the cut fluid domain (Laplace form; for
  a rigidly moving sphere in a periodic cell the exact force equals the symmetric-stress one);
- the sphere velocity g is imposed weakly by symmetric Nitsche terms (Nitsche 1971),
  penalty mu gamma_N / h;
- ghost penalty on the facets of cut elements (Burman 2010; Burman & Hansbo 2012/2014,
  "direct" facet-patch version): mu gamma_u / h^2 [u]^2 and -gamma_p / mu [p]^2, which make
  the system well conditioned and inf-sup stable however the surface cuts the elements;
- the pressure mean over the fluid is fixed by a scalar multiplier; with ``zero_flux`` the
  cell's volume flux (integral of u over the fluid + sphere velocity x sphere volume) is
  set to zero by a vector multiplier, which is then the mean pressure gradient G (the
  support of the cell, a uniform body force -G on the fluid);
- one sparse direct factorization (NGSolve ``sparsecholesky`` factorizes this symmetric
  indefinite system without pivoting trouble).

Forces are those exerted by the fluid on the sphere, as in :mod:`nanorheo.fem.forces`:
``force`` is the Nitsche-consistent flux int_Gamma (p I - mu grad u) n + mu gamma_N / h (u - g)
(n the fluid's outward normal), which balances the fluid's body force to rounding (testing
the discrete equations with v = e_i); ``traction_force`` is the symmetric-stress integral
(an independent check, converging like h^2). ``cell_force`` adds the mean pressure
gradient's buoyancy -G V_s: Zick & Homsy's force F = 6 pi mu a K U.

Limitation: the level set and the mesh deformation are not periodic (and no ghost penalty
acts across the identified faces), so the sphere must keep at least maxh from the cell faces
(checked, ConfigError). Netgen's elements can exceed maxh: cut elements that still touch a
face get a zero deformation on it, so both sides of the face keep one geometry.

Several spheres (:func:`solve_cut_spheres`): level set phi = max_i (a_i - |x - c_i|); surface
gaps (periodic images included) must exceed 2 maxh so that no element is cut by two spheres;
the force on sphere i integrates the interface flux times the indicator of
|x - c_i| < a_i + maxh, and the Nitsche data is the piecewise sphere velocity.

Accuracy against Zick & Homsy's K and against the re-meshed solver: docs/fem.md, "Fixed mesh:
CutFEM".

References: E. Burman, P. Hansbo, Fictitious domain finite element methods using cut
elements: II, Appl. Numer. Math. 62 (2012) 328; E. Burman, P. Hansbo, Fictitious domain
methods using cut elements: III, ESAIM M2AN 48 (2014) 859; E. Burman, Ghost penalty,
C. R. Math. 348 (2010) 1217; C. Lehrenfeld, High order unfitted finite element methods on
level set domains using isoparametric mappings, CMAME 300 (2016) 716; J. Nitsche, Abh. Math.
Sem. Univ. Hamburg 36 (1971) 9; A. A. Zick, G. M. Homsy, J. Fluid Mech. 115 (1982) 13.
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import dataclass, field

import numpy as np

from nanorheo.core.errors import SimulationError, require
from nanorheo.fem.mesh import (
    SC_CLOSE_PACKING,
    check_mesh_size,
    check_order,
    identify_periodic,
    sphere_radius,
)
from nanorheo.fem.spaces import ngsolve
from nanorheo.io.files import jsonable

#: Nitsche penalty gamma_N (times mu / h); K changes by -0.06 % / +0.04 % for 20 / 80 at h 0.1
GAMMA_NITSCHE = 40.0
#: velocity ghost-penalty weight gamma_u (times mu / h^2)
GAMMA_GHOST_VELOCITY = 0.1
#: pressure ghost-penalty weight gamma_p (times 1 / mu); 1.0 costs -1.3 % in K at h 0.1
GAMMA_GHOST_PRESSURE = 0.1
#: LevelSetMeshAdaptation threshold (fraction of h); the tutorial value 0.1 clips the
#: isoparametric shift at a / h ~ 3 (K -1.3 % at h 0.1), 0.5 equals no clipping there
DEFORMATION_THRESHOLD = 0.5
#: quadrature order of the post-processing cut integrals (volume, area, fluxes, forces); the
#: default follows the integrand's degree and is too low on deformed cut elements
POST_ORDER = 8
#: direct solver of the saddle-point system
DIRECT_SOLVER = "sparsecholesky"
#: zero the isoparametric deformation on the cell faces (see solve_cut_sphere)
PIN_FACE_DEFORMATION = True


def _xfem():
    ngsolve()
    with contextlib.redirect_stdout(None):   # the add-on prints a banner on first import
        import xfem
        import xfem.lsetcurv
    return xfem


@dataclass
class FixedMeshCell:
    """The periodic cube [0, length]^3 meshed once (unstructured tetrahedra, maxh), on which
    spheres are cut out by level sets. ``boundary_vertices``: mesh vertices on the faces."""

    mesh: object
    length: float
    maxh: float
    order: int
    boundary_vertices: frozenset = field(repr=False)

    @property
    def cell_volume(self) -> float:
        return self.length ** 3


def fixed_mesh_cell(maxh: float, length: float = 1.0, order: int = 2) -> FixedMeshCell:
    """Mesh the periodic cube of edge ``length`` with element size ``maxh`` (same units) once.
    ``order``: Taylor–Hood velocity order and isoparametric order (2: P2/P1, the only one
    validated)."""
    ng = ngsolve()
    from netgen.occ import Box, OCCGeometry, Pnt

    require(length > 0 and math.isfinite(length), "length", length, "must be positive")
    require(maxh > 0 and math.isfinite(maxh), "maxh", maxh, "must be a positive number")
    require(maxh <= length / 4, "maxh", maxh,
            f"must not exceed length / 4 = {length / 4:g} (a sphere would not be resolved)")
    check_order(order)
    require(order == 2, "order", order,
            "must be 2 (P2/P1, order-2 isoparametric geometry; order 3 is not validated)")
    shape = Box(Pnt(0, 0, 0), Pnt(length, length, length))
    identify_periodic(shape)
    mesh = ng.Mesh(OCCGeometry(shape).GenerateMesh(maxh=maxh))
    bnd = frozenset(v.nr for el in mesh.Elements(ng.BND) for v in el.vertices)
    return FixedMeshCell(mesh, float(length), float(maxh), order, bnd)


@dataclass(frozen=True)
class CutSphereFlow:
    """Result of :func:`solve_cut_sphere`. Forces in force units (mu x velocity x length),
    velocities in velocity units, G in force / length^3, times in s (wall clock).

    ``force``: Nitsche-consistent force of the fluid on the sphere (periodic fields);
    ``traction_force``: int sigma n over the sphere (symmetric stress, cross-check);
    ``pressure_gradient``: mean pressure gradient G (the fluid feels the body force -G; with
    a prescribed body force b and no flux constraint, G = -b); ``superficial_velocity``:
    integral of u over the fluid / cell volume; ``flux_velocity``: the cell's volume flux
    (superficial + sphere velocity x V_s / V_cell); ``fluid_volume``, ``surface_area``: of
    the discrete (isoparametric) geometry; ``cut_elements``: elements cut by the surface,
    ``face_cut_elements`` those of them touching the cell faces (deformation pinned there).
    """

    center: tuple
    radius: float
    viscosity: float
    cell_volume: float
    sphere_velocity: np.ndarray
    force: np.ndarray
    traction_force: np.ndarray
    pressure_gradient: np.ndarray
    superficial_velocity: np.ndarray
    flux_velocity: np.ndarray
    fluid_volume: float
    surface_area: float
    unknowns: int
    cut_elements: int
    face_cut_elements: int
    wall_time: float

    @property
    def sphere_volume(self) -> float:
        """Discrete sphere volume V_cell - V_fluid."""
        return self.cell_volume - self.fluid_volume

    @property
    def cell_force(self) -> np.ndarray:
        """Total force of the fluid on the sphere, the mean pressure gradient's buoyancy
        -G V_s included: Zick & Homsy's F (= b V_cell for a held sphere under body force b)."""
        return self.force - self.pressure_gradient * self.sphere_volume

    @property
    def slip_velocity(self) -> np.ndarray:
        """Sphere velocity relative to the cell's volume flux."""
        return self.sphere_velocity - self.flux_velocity

    def drag_coefficient(self) -> float:
        """Zick & Homsy's K = F / (6 pi mu a U): F the cell force along the slip, U the slip
        speed (for a held sphere: the superficial velocity)."""
        s = self.slip_velocity
        s2 = float(s @ s)
        require(s2 > 0, "slip_velocity", s.tolist(), "must not vanish to define a drag")
        return float(-(self.cell_force @ s) / (6 * math.pi * self.viscosity * self.radius * s2))

    def to_dict(self) -> dict:
        return jsonable({**self.__dict__, "cell_force": self.cell_force})


def _vec3(value, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float).reshape(-1)
    require(arr.shape == (3,) and bool(np.all(np.isfinite(arr))), name,
            tuple(np.atleast_1d(value).tolist()), "must be 3 finite numbers")
    return arr


def _check_sphere(cell: FixedMeshCell, center: np.ndarray, radius: float,
                  center_name: str = "center", radius_name: str = "radius") -> None:
    require(radius > 0 and math.isfinite(radius), radius_name, radius, "must be positive")
    check_mesh_size(cell.maxh, radius, "sphere radius")
    L, lo, hi = cell.length, radius + cell.maxh, cell.length - radius - cell.maxh
    require(lo <= hi, radius_name, radius,
            f"must not exceed length / 2 - maxh = {L / 2 - cell.maxh:.6g}: the sphere would "
            f"come within maxh of the cell faces (the level set is not periodic)")
    require(bool(np.all(center >= lo) and np.all(center <= hi)), center_name,
            tuple(center.tolist()),
            f"sphere of radius {radius:g} crosses or comes within maxh = {cell.maxh:g} of the "
            f"cell faces (the level set is not periodic): each coordinate must lie in "
            f"[{lo:.6g}, {hi:.6g}]")


def _check_spheres(cell: FixedMeshCell, centers, radii):
    """Validate ``centers`` (n x 3) and ``radii`` (scalar or n values): each sphere keeps maxh
    from the cell faces, and any two surfaces (periodic images included) are more than
    2 maxh apart, so that no element is cut by two spheres. Returns (centers, radii)."""
    arr = np.asarray(centers, dtype=float)
    if arr.ndim == 1 and arr.size == 3:
        arr = arr.reshape(1, 3)
    require(arr.ndim == 2 and arr.shape[0] >= 1 and arr.shape[1] == 3
            and bool(np.all(np.isfinite(arr))), "centers", np.shape(centers),
            "must be one or more 3-vectors of finite numbers (shape n x 3)")
    n = arr.shape[0]
    rad = np.asarray(radii, dtype=float).reshape(-1)
    if rad.size == 1:
        rad = np.full(n, float(rad[0]))
    require(rad.size == n, "radii", rad.tolist(), f"must be one radius or {n} (one per centre)")
    for i in range(n):
        _check_sphere(cell, arr[i], float(rad[i]), f"centers[{i}]", f"radii[{i}]")
    L, gap_min = cell.length, 2 * cell.maxh
    for j in range(n):
        for i in range(j):
            d = arr[j] - arr[i]
            d = d - L * np.round(d / L)                 # nearest periodic image
            gap = float(np.linalg.norm(d)) - rad[i] - rad[j]
            require(gap > gap_min, f"centers[{j}]", tuple(arr[j].tolist()),
                    f"sphere {j} comes within 2 maxh = {gap_min:g} of sphere {i} at "
                    f"{tuple(arr[i].tolist())} (surface gap {gap:.6g}): no element may be "
                    f"cut by two spheres")
    return arr, rad


@dataclass(frozen=True)
class CutSpheresFlow:
    """Result of :func:`solve_cut_spheres` (n spheres; units as in :class:`CutSphereFlow`).

    Per sphere i (arrays with n rows): ``forces`` (Nitsche-consistent force of the fluid on
    sphere i), ``traction_forces`` (symmetric-stress cross-check), ``surface_areas``,
    ``sphere_volumes`` (discrete, isoparametric); for the cell: ``pressure_gradient`` G,
    ``superficial_velocity`` (integral of u over the fluid / V_cell), ``flux_velocity``
    (superficial + sum_i U_i V_s,i / V_cell), ``fluid_volume``."""

    centers: tuple
    radii: np.ndarray
    viscosity: float
    cell_volume: float
    sphere_velocities: np.ndarray
    forces: np.ndarray
    traction_forces: np.ndarray
    pressure_gradient: np.ndarray
    superficial_velocity: np.ndarray
    flux_velocity: np.ndarray
    fluid_volume: float
    surface_areas: np.ndarray
    sphere_volumes: np.ndarray
    unknowns: int
    cut_elements: int
    face_cut_elements: int
    wall_time: float

    @property
    def cell_forces(self) -> np.ndarray:
        """Per-sphere force with the mean pressure gradient's buoyancy -G V_s,i (n x 3)."""
        return self.forces - np.outer(self.sphere_volumes, self.pressure_gradient)

    def to_dict(self) -> dict:
        return jsonable({**self.__dict__, "cell_forces": self.cell_forces})


def solve_cut_spheres(cell: FixedMeshCell, centers, radii_or_radius, *, viscosity: float = 1.0,
                      body_force=(0.0, 0.0, 0.0), sphere_velocities=None,
                      zero_flux: bool = False, threads: int | None = None) -> CutSpheresFlow:
    """Steady Stokes flow in the periodic ``cell`` around n rigid spheres (``centers``, n x 3;
    ``radii_or_radius``: one radius or n) translating with ``sphere_velocities`` (n x 3, or
    one 3-vector for all; None: held), the fluid driven by the uniform ``body_force``.

    The fluid is phi < 0 for phi = max_i (a_i - |x - c_i|). Spheres keep maxh from the cell
    faces and more than 2 maxh from each other (ConfigError), so each cut element belongs to
    one sphere: the sphere velocity in the Nitsche terms and the force on sphere i use the
    indicator of |x - c_i| < a_i + maxh on the interface. ``zero_flux`` and ``threads`` as in
    :func:`solve_cut_sphere`.
    """
    ng = ngsolve()
    xf = _xfem()
    from xfem.lsetcurv import LevelSetMeshAdaptation

    t0 = time.perf_counter()
    centers, radii = _check_spheres(cell, centers, radii_or_radius)
    nsph = len(radii)
    require(viscosity > 0 and math.isfinite(viscosity), "viscosity", viscosity,
            "must be a positive number")
    b = _vec3(body_force, "body_force")
    if sphere_velocities is None:
        g = np.zeros((nsph, 3))
    else:
        g = np.asarray(sphere_velocities, dtype=float)
        if g.shape == (3,):
            g = np.tile(g, (nsph, 1))
        require(g.shape == (nsph, 3) and bool(np.all(np.isfinite(g))), "sphere_velocities",
                np.shape(sphere_velocities), f"must be {nsph} finite 3-vectors (or one)")
    mu, k, mesh = float(viscosity), cell.order, cell.mesh

    run = contextlib.nullcontext()
    if threads is not None:
        from nanorheo.fem.spaces import task_manager

        run = task_manager(threads)
    with run:
        dist = [ng.sqrt(sum((coord - float(c)) ** 2 for coord, c in
                            zip((ng.x, ng.y, ng.z), ci_, strict=True))) for ci_ in centers]
        levelset = float(radii[0]) - dist[0]
        for ri, ai in zip(dist[1:], radii[1:], strict=True):
            phi_i = float(ai) - ri
            levelset = ng.IfPos(phi_i - levelset, phi_i, levelset)      # max
        # indicator of sphere i's neighbourhood (disjoint: surface gaps exceed 2 maxh)
        near = [ng.IfPos(ri - (float(ai) + cell.maxh), 0.0, 1.0)
                for ri, ai in zip(dist, radii, strict=True)]
        adapt = LevelSetMeshAdaptation(mesh, order=k, threshold=DEFORMATION_THRESHOLD,
                                       discontinuous_qn=True)
        deformation = adapt.CalcDeformation(levelset)
        lset = adapt.lset_p1
        ci = xf.CutInfo(mesh, lset)
        active = ci.GetElementsOfType(xf.HASNEG)
        solid = ci.GetElementsOfType(xf.HASPOS)
        cut = ci.GetElementsOfType(xf.IF)
        touching = sum(1 for el in mesh.Elements(ng.VOL)
                       if cut[el.nr] and any(v.nr in cell.boundary_vertices
                                             for v in el.vertices))
        if touching and PIN_FACE_DEFORMATION:
            # the deformation space is not periodic: pin it to zero on the faces so that
            # both sides of each identified face keep the same (undeformed) geometry
            dspace, dvec = deformation.space, deformation.vec
            for el in mesh.Elements(ng.BND):
                for d in dspace.GetDofNrs(el):
                    if d >= 0:
                        dvec[d] = 0.0
        gp_facets = xf.GetFacetsWithNeighborTypes(mesh, a=active, b=cut, bnd_val_a=False,
                                                  bnd_val_b=False)

        V = xf.Restrict(ng.Periodic(ng.VectorH1(mesh, order=k, dgjumps=True)), active)
        Q = xf.Restrict(ng.Periodic(ng.H1(mesh, order=k - 1, dgjumps=True)), active)
        spaces = [V, Q, ng.NumberSpace(mesh)]
        if zero_flux:
            spaces += [ng.NumberSpace(mesh) for _ in range(3)]
        X = ng.FESpace(spaces)
        trial, test = X.TnT()
        u, p, lam = trial[:3]
        v, q, nu = test[:3]

        h = ng.specialcf.mesh_size
        n = ng.Normalize(ng.grad(lset))          # fluid's outward normal (into the spheres)
        dx = xf.dCut(lset, xf.NEG, definedonelements=active, deformation=deformation)
        ds = xf.dCut(lset, xf.IF, definedonelements=cut, deformation=deformation)
        dw = xf.dFacetPatch(definedonelements=gp_facets, deformation=deformation)
        dxp = xf.dCut(lset, xf.NEG, definedonelements=active, deformation=deformation,
                      order=POST_ORDER)
        dsp = xf.dCut(lset, xf.IF, definedonelements=cut, deformation=deformation,
                      order=POST_ORDER)
        dxs = xf.dCut(lset, xf.POS, definedonelements=solid, deformation=deformation,
                      order=POST_ORDER)

        gN, gu, gp = GAMMA_NITSCHE, GAMMA_GHOST_VELOCITY, GAMMA_GHOST_PRESSURE
        A = xf.RestrictedBilinearForm(X, element_restriction=active,
                                      facet_restriction=gp_facets, check_unused=False)
        A += (mu * ng.InnerProduct(ng.Grad(u), ng.Grad(v)) - ng.div(u) * q
              - ng.div(v) * p) * dx
        A += (-mu * (ng.Grad(u) * n) * v - mu * (ng.Grad(v) * n) * u + mu * gN / h * u * v
              + p * (v * n) + q * (u * n)) * ds
        A += mu * gu / h ** 2 * (u - u.Other()) * (v - v.Other()) * dw
        A += -gp / mu * (p - p.Other()) * (q - q.Other()) * dw
        A += (p * nu + q * lam) * dx
        if zero_flux:
            m = ng.CF(tuple(trial[3:6]))
            w = ng.CF(tuple(test[3:6]))
            A += (m * v + w * u) * dxp

        # piecewise sphere velocity on the interface: g_i near sphere i
        gcf = ng.CF((0.0, 0.0, 0.0))
        for chi, gi in zip(near, g, strict=True):
            if np.any(gi != 0):
                gcf = gcf + chi * ng.CF(tuple(gi.tolist()))
        F = ng.LinearForm(X)
        if np.any(b != 0):
            F += ng.CF(tuple(b.tolist())) * v * dx
        if np.any(g != 0):
            F += (-mu * (ng.Grad(v) * n) * gcf + mu * gN / h * gcf * v + q * (gcf * n)) * ds

        one = ng.CF(1.0)
        fluid_volume = float(ng.Integrate(one * dxp, mesh))
        areas = np.array([ng.Integrate(chi * dsp, mesh) for chi in near])
        if nsph == 1:   # V_cell - V_fluid, as the flux condition has always used
            vols = np.array([cell.cell_volume - fluid_volume])
        else:
            vols = np.array([ng.Integrate(chi * dxs, mesh) for chi in near])
        A.Assemble()
        F.Assemble()
        if zero_flux:   # int_fluid u = -sum_i U_i V_s,i (V_s,i of the discrete geometry)
            for i in range(3):
                F.vec[X.Range(3 + i).start] = -float(g[:, i] @ vols)
        sol = ng.GridFunction(X)
        inv = A.mat.Inverse(X.FreeDofs(), inverse=DIRECT_SOLVER)
        sol.vec.data = inv * F.vec
        del inv

        uh, ph = sol.components[0], sol.components[1]
        G = -b
        if zero_flux:
            G = G + np.array([sol.components[3 + i].vec[0] for i in range(3)])
        flux = np.array([ng.Integrate(uh[i] * dxp, mesh) for i in range(3)])
        nS = -n                                   # spheres' outward normal
        laplace_stress = -ph * ng.Id(3) + mu * ng.Grad(uh)
        nitsche = laplace_stress * nS + mu * gN / h * (uh - gcf)
        stress = -ph * ng.Id(3) + mu * (ng.Grad(uh) + ng.Grad(uh).trans)
        traction_cf = stress * nS
        forces = np.array([[ng.Integrate(chi * nitsche[i] * dsp, mesh) for i in range(3)]
                           for chi in near])
        traction = np.array([[ng.Integrate(chi * traction_cf[i] * dsp, mesh)
                              for i in range(3)] for chi in near])
        ndof = X.FreeDofs().NumSet()
        ncut = cut.NumSet()
    if not (np.all(np.isfinite(forces)) and np.all(np.isfinite(flux))):
        raise SimulationError(f"cut spheres at {centers.tolist()}: solution not finite")
    vcell = cell.cell_volume
    superficial = flux / vcell
    return CutSpheresFlow(tuple(tuple(c) for c in centers.tolist()), radii, mu, vcell, g,
                          forces, traction, G, superficial, superficial + vols @ g / vcell,
                          fluid_volume, areas, vols, int(ndof), int(ncut), int(touching),
                          time.perf_counter() - t0)


def solve_cut_sphere(cell: FixedMeshCell, center, radius: float, *, viscosity: float = 1.0,
                     body_force=(0.0, 0.0, 0.0), sphere_velocity=(0.0, 0.0, 0.0),
                     zero_flux: bool = False, threads: int | None = None) -> CutSphereFlow:
    """Steady Stokes flow in the periodic ``cell`` around a rigid sphere (``center``,
    ``radius``, lengths) translating with ``sphere_velocity``, the fluid (``viscosity``)
    driven by the uniform ``body_force`` (force / volume).

    ``zero_flux``: impose zero volume flux through the cell and solve for the mean pressure
    gradient that this takes (drive by the sphere: a settling sphere in a suspension at rest).
    Otherwise the body force drives the flow (a held sphere: Zick & Homsy's problem).
    ``threads``: NGSolve task manager with that many threads (None: none, one thread).
    One-sphere case of :func:`solve_cut_spheres`.
    """
    center = _vec3(center, "center")
    radius = float(radius)
    g = _vec3(sphere_velocity, "sphere_velocity")
    _check_sphere(cell, center, radius)
    flow = solve_cut_spheres(cell, center.reshape(1, 3), radius, viscosity=viscosity,
                             body_force=body_force, sphere_velocities=g.reshape(1, 3),
                             zero_flux=zero_flux, threads=threads)
    return CutSphereFlow(tuple(center.tolist()), radius, flow.viscosity, flow.cell_volume, g,
                         flow.forces[0], flow.traction_forces[0], flow.pressure_gradient,
                         flow.superficial_velocity, flow.flux_velocity, flow.fluid_volume,
                         float(flow.surface_areas[0]), flow.unknowns, flow.cut_elements,
                         flow.face_cut_elements, flow.wall_time)


def _sc_radius(c: float, length: float) -> float:
    require(0 < c < SC_CLOSE_PACKING, "volume_fraction", c,
            f"must lie in (0, {SC_CLOSE_PACKING:.4f}) (pi/6: touching spheres)")
    return sphere_radius(c, 1, length)


def cut_drag_coefficient(c: float, maxh: float, center=None, *, cell: FixedMeshCell | None = None,
                         length: float = 1.0, order: int = 2,
                         threads: int | None = None) -> float:
    """Zick & Homsy's K of the simple cubic array at volume fraction ``c`` on the fixed mesh
    (``cell``, or one built with ``maxh``): one sphere held at ``center`` (default: the cell
    centre) in a unit body force; K = f V_cell / (6 pi mu a U), U the superficial velocity."""
    a = _sc_radius(c, length)
    cell = cell or fixed_mesh_cell(maxh, length, order)
    center = (length / 2,) * 3 if center is None else center
    flow = solve_cut_sphere(cell, center, a, body_force=(1.0, 0.0, 0.0), threads=threads)
    return flow.drag_coefficient()


class CutSettlingSphere:
    """A sphere settling through the fixed periodic mesh ``cell`` under the constant external
    force ``weight`` (3-vector, net of the fluid's hydrostatic buoyancy), explicit DEM.

    Same physics as :class:`nanorheo.fem.coupling.SettlingSphere` in the quasi-steady limit
    (Re -> 0, fluid inertia neglected): the mean pressure gradient G supports the suspension
    (body force -G on the fluid, buoyancy -G V_s on the sphere) and the cell's volume flux is
    zero. Each step solves :func:`solve_cut_sphere` (``zero_flux``) at the sphere's current
    position and velocity U, which gives G and the cell force F = F_fluid - G V_s, then
    m dU/dt = F + W, x += U dt (semi-implicit Euler). At the terminal state G = W / V_cell as
    in SettlingSphere, and the slip is |W| / (6 pi mu a K). (With G held at W / V_cell instead,
    quasi-steady Stokes would balance the sphere at any U: the frame needs the flux condition.)
    Explicit and stable for dt < 2 m / (6 pi mu a K); relaxation time m / (6 pi mu a K).
    """

    def __init__(self, cell: FixedMeshCell, center, radius: float, *, weight,
                 density_ratio: float, dt: float, viscosity: float = 1.0,
                 fluid_density: float = 1.0, threads: int | None = None):
        self.cell = cell
        self.position = _vec3(center, "center")
        self.radius = float(radius)
        _check_sphere(cell, self.position, self.radius)
        self.weight = _vec3(weight, "weight")
        require(density_ratio > 0 and math.isfinite(density_ratio), "density_ratio",
                density_ratio, "must be a positive number")
        require(dt > 0 and math.isfinite(dt), "dt", dt, "must be a positive number")
        require(viscosity > 0 and math.isfinite(viscosity), "viscosity", viscosity,
                "must be a positive number")
        require(fluid_density > 0, "fluid_density", fluid_density, "must be positive")
        self.mass = density_ratio * fluid_density * 4.0 / 3.0 * math.pi * self.radius ** 3
        self.dt, self.viscosity, self.threads = float(dt), float(viscosity), threads
        self.time = 0.0
        self.velocity = np.zeros(3)
        self.force = np.zeros(3)
        self.history: list[dict] = []

    def step(self, n: int = 1) -> None:
        """Advance ``n`` DEM steps (one cut Stokes solve each, none while U = 0: F = 0)."""
        for _ in range(n):
            t0 = time.perf_counter()
            K, u_solve = math.nan, self.velocity.copy()
            if np.any(self.velocity != 0):
                flow = solve_cut_sphere(self.cell, self.position, self.radius,
                                        viscosity=self.viscosity,
                                        sphere_velocity=self.velocity, zero_flux=True,
                                        threads=self.threads)
                self.force = flow.cell_force
                K = flow.drag_coefficient()
            else:
                self.force = np.zeros(3)
            self.velocity = self.velocity + self.dt * (self.force + self.weight) / self.mass
            self.position = self.position + self.dt * self.velocity
            self.time += self.dt
            if not np.all(np.isfinite(self.velocity)):
                raise SimulationError(f"cut settling sphere: velocity not finite at t = "
                                      f"{self.time:g}; reduce dt")
            self.history.append({"t": self.time, "position": self.position.tolist(),
                                 "velocity": self.velocity.tolist(),
                                 "solve_velocity": u_solve.tolist(),
                                 "force": self.force.tolist(), "drag_coefficient": K,
                                 "wall_time": time.perf_counter() - t0})

    def terminal_slip(self, K: float) -> float:
        """Expected terminal slip speed |W| / (6 pi mu a K)."""
        return float(np.linalg.norm(self.weight)) / (6 * math.pi * self.viscosity
                                                      * self.radius * K)


def settling_run(maxh: float = 0.1, *, c: float = 0.125, start: float = 0.44,
                 travel: float = 0.12, density_ratio: float = 2.0, dt: float = 0.005,
                 threads: int | None = None, echo=None) -> dict:
    """A sphere (volume fraction ``c`` in the unit cell) settling along x through the fixed
    mesh from x = ``start`` (y = z = 1/2) until it has travelled ``travel``. The weight is
    W = 6 pi mu a K_ZH (terminal speed 1 with Zick & Homsy's K; Stokes flow is linear, so the
    ratios do not depend on W). Returns the terminal slip (mean over the last quarter of the
    steps) against W / (6 pi mu a K) for Zick & Homsy's K and for the fixed-mesh K at the
    start, the largest relative spread of the fixed-mesh drag K_h(x) along the path, steps
    and wall time."""
    from nanorheo.fem.reference import ZICK_HOMSY_SC

    t0 = time.perf_counter()
    a = _sc_radius(c, 1.0)
    k_zh = ZICK_HOMSY_SC[c] if c in ZICK_HOMSY_SC else math.nan
    cell = fixed_mesh_cell(maxh)
    k_mesh = cut_drag_coefficient(c, maxh, (start, 0.5, 0.5), cell=cell, threads=threads)
    weight = 6 * math.pi * a * (k_zh if math.isfinite(k_zh) else k_mesh)
    sph = CutSettlingSphere(cell, (start, 0.5, 0.5), a, weight=(weight, 0.0, 0.0),
                            density_ratio=density_ratio, dt=dt, threads=threads)
    while sph.position[0] - start < travel:
        sph.step()
        if echo:
            hh = sph.history[-1]
            echo(f"t = {hh['t']:.4f}  x = {hh['position'][0]:.5f}  U = {hh['velocity'][0]:.6f}"
                 f"  K_h = {hh['drag_coefficient']:.5f}  ({hh['wall_time']:.1f} s)")
    hist = sph.history
    late = hist[-max(len(hist) // 4, 1):]
    slip = float(np.mean([hh["velocity"][0] for hh in late]))
    ks = np.array([hh["drag_coefficient"] for hh in hist if math.isfinite(hh["drag_coefficient"])])
    return {"maxh": maxh, "c": c, "radius": a, "weight": weight, "density_ratio": density_ratio,
            "dt": dt, "steps": len(hist), "travel": float(sph.position[0] - start),
            "K_mesh_start": k_mesh, "K_zick_homsy": k_zh,
            "terminal_slip": slip,
            "ratio_zick_homsy": slip / sph.terminal_slip(k_zh),
            "ratio_mesh": slip / sph.terminal_slip(k_mesh),
            "late_velocity_spread": float(np.ptp([hh["velocity"][0] for hh in late]) / slip),
            "K_path_min": float(ks.min()), "K_path_max": float(ks.max()),
            "K_path_spread": float(np.ptp(ks) / ks.mean()),
            "late_force_spread": float(np.ptp([hh["force"][0] for hh in late]) / weight),
            "wall_time": time.perf_counter() - t0, "history": hist}


if __name__ == "__main__":   # python -m nanorheo.fem.cutfem [maxh]
    import json
    import sys

    ngsolve().SetNumThreads(1)
    out = settling_run(float(sys.argv[1]) if len(sys.argv) > 1 else 0.1, echo=print)
    print(json.dumps({k: v for k, v in out.items() if k != "history"}, indent=1))
