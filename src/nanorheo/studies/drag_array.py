"""Finite-element studies of the report's section II.1: drag on simple cubic arrays of spheres
(Zick & Homsy; the report's Fig. 2), its convergence under mesh refinement (Fig. 3), and
plane Poiseuille flow.

Drag: F = 6 pi mu a K U, F the force per sphere that balances the mean pressure drop
(-grad p_mean x cell volume / spheres) and U the superficial velocity. Lengths in units of
the cell edge, mu = 1, flow driven by a unit body force along x. ``element`` picks the
velocity/pressure pair: Taylor–Hood P2/P1 (default) or MINI P1+bubble/P1.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from nanorheo.core.errors import require
from nanorheo.fem import reference as ref
from nanorheo.fem.mesh import SC_CLOSE_PACKING, simple_cubic_cell, symmetric_cubic_cell
from nanorheo.fem.navier_stokes import solve_navier_stokes
from nanorheo.fem.projection import ProjectionSolver
from nanorheo.fem.spaces import check_element
from nanorheo.fem.stokes import solve_stokes
from nanorheo.io.files import atomic_write_json
from nanorheo.io.table import write_table

#: volume fractions of the drag study: the series' dilute end plus Zick & Homsy's table
DEFAULT_FRACTIONS = (0.01, 0.027, 0.064, 0.125, 0.216, 0.343, 0.45)
#: mesh size (cell edges) that keeps every K of the default study within 1 % of the reference
DEFAULT_MAXH = 0.07
#: volume fraction of the report's convergence study (Fig. 3)
CONVERGENCE_FRACTION = 0.27
METHODS = ("coupled", "projection")


def drag_coefficient(flow) -> float:
    """K = F_x / (6 pi mu a U_x) of a computed periodic-array flow (spheres of one radius)."""
    a = flow.domain.spheres[0].radius
    return float(flow.drag_per_sphere()[0] / (6 * math.pi * flow.viscosity * a
                                              * flow.mean_velocity()[0]))


def solve_array(domain, method: str = "coupled", *, dt: float = 0.05, threads: int | None = None,
                velocity_solver: str = "cholesky", steady_tol: float = 1e-8):
    """Steady flow through ``domain`` under a unit body force along x, by the fully coupled
    Stokes solver or by running the projection scheme (no convection: Re = 0) to steady
    state with time step ``dt`` (units of rho L^2 / mu)."""
    require(method in METHODS, "method", method, f"must be one of {', '.join(METHODS)}")
    if method == "coupled":
        return solve_stokes(domain, body_force=(1.0, 0.0, 0.0), velocity_solver=velocity_solver,
                            threads=threads)
    solver = ProjectionSolver(domain, dt=dt, body_force=(1.0, 0.0, 0.0), convection=False,
                              velocity_solver=velocity_solver, threads=threads)
    return solver.run_to_steady(tol=steady_tol)


def drag_point(c: float, *, maxh: float = DEFAULT_MAXH, per_side: int = 1,
               method: str = "coupled", dt: float = 0.05, refinements: int = 0,
               velocity_solver: str = "cholesky", threads: int | None = None,
               element: str = "taylor-hood") -> dict:
    """K at volume fraction ``c`` with its reference and relative deviation."""
    t0 = time.perf_counter()
    domain = simple_cubic_cell(c, maxh=maxh, per_side=per_side, refinements=refinements,
                               element=element)
    t_mesh = time.perf_counter() - t0
    flow = solve_array(domain, method, dt=dt, threads=threads, velocity_solver=velocity_solver)
    K = drag_coefficient(flow)
    try:
        K_ref, source = ref.drag_reference(c)
    except ValueError:
        K_ref, source = float("nan"), "none"
    return {"c": c, "K": K, "K_ref": K_ref, "reference": source,
            "relative_error": K / K_ref - 1.0, "h": domain.h, "per_side": per_side,
            "unknowns": flow.unknowns, "method": method, "element": element,
            "iterations": flow.info.get("iterations", flow.info.get("steps")),
            "mesh_s": t_mesh, "wall_s": time.perf_counter() - t0}


def drag_vs_volume_fraction(fractions=DEFAULT_FRACTIONS, *, maxh: float = DEFAULT_MAXH,
                            method: str = "coupled", per_side: int = 1,
                            out: str | Path | None = None, threads: int | None = None,
                            echo=None, element: str = "taylor-hood") -> dict:
    """The report's Fig. 2: K(c) against Zick & Homsy and the Sangani–Acrivos series."""
    check_element(element)
    for c in fractions:  # every point valid before the first solve
        require(0 < c < SC_CLOSE_PACKING, "c", c,
                f"must lie in (0, {SC_CLOSE_PACKING:.4f}) (pi/6: touching spheres)")
    rows = []
    for c in fractions:
        rows.append(drag_point(float(c), maxh=maxh, per_side=per_side, method=method,
                               threads=threads, element=element))
        if echo is not None:
            echo(_row_line(rows[-1]))
    errors = [abs(r["relative_error"]) for r in rows if math.isfinite(r["relative_error"])]
    result = {"points": rows, "maxh": maxh, "method": method, "element": element,
              "max_relative_error": max(errors) if errors else None}
    if out is not None:
        _write_drag(Path(out), result)
    return result


def _row_line(r: dict) -> str:
    return (f"c = {r['c']:<6g} K = {r['K']:9.5f}  reference {r['K_ref']:8.4f} "
            f"({r['relative_error']:+.2%})  {r['unknowns']} unknowns, {r['wall_s']:.1f} s")


def _write_drag(out: Path, result: dict) -> None:
    from nanorheo.analysis.plots import series_plot

    out.mkdir(parents=True, exist_ok=True)
    rows = result["points"]
    cols = {k: np.array([r[k] for r in rows], dtype=float)
            for k in ("c", "K", "K_ref", "relative_error", "h", "unknowns", "wall_s")}
    write_table(out / "drag_array.csv", cols)
    x = np.linspace(0.005, 0.3, 100)
    zh = np.array(sorted(ref.ZICK_HOMSY_SC.items()))
    series_plot(out / "drag_array.png", cols["c"], cols["K"], np.zeros_like(cols["K"]),
                "volume fraction c", "K = F / (6 pi mu a U)",
                {"Sangani–Acrivos series": (x, [ref.sangani_acrivos_sc(v) for v in x]),
                 "Zick & Homsy (1982)": (zh[:, 0], zh[:, 1])}, log_y=True)
    atomic_write_json(out / "drag_array.json", result)


#: cells of the convergence study: the whole periodic cell (iterative solvers) or its octant
#: with symmetry planes (one sparse direct solve; an eighth of the unknowns)
CELLS = ("periodic", "octant")


def convergence(c: float = CONVERGENCE_FRACTION, *, maxh: float = 0.4, levels: int = 4,
                method: str = "coupled", velocity_solver: str = "amg", cell: str = "periodic",
                threads: int | None = None, out: str | Path | None = None, echo=None,
                element: str = "taylor-hood") -> dict:
    """The report's Fig. 3: K on ``levels`` uniformly refined meshes (h halved each time, new
    points on the true sphere). Observed order p from three successive levels,
    p = log2((K_h - K_h/2) / (K_h/2 - K_h/4)); the error of each level against the
    Richardson extrapolation of the finest two with the last observed order. ``cell`` =
    "octant" solves the symmetry-plane eighth of the cell by one direct solve (``method``
    and ``velocity_solver`` do not apply), which reaches one level more on this machine.
    ``element``: "taylor-hood" (P2/P1, curved P2 sphere) or "mini" (P1+bubble/P1, sphere
    curved to :data:`nanorheo.fem.mesh.MINI_GEOMETRY_ORDER`)."""
    require(levels >= 3, "levels", levels, "must be >= 3 (an order needs three meshes)")
    require(cell in CELLS, "cell", cell, f"must be one of {', '.join(CELLS)}")
    check_element(element)
    if cell == "octant":
        domain = symmetric_cubic_cell(c, maxh=maxh, element=element)
    else:
        domain = simple_cubic_cell(c, maxh=maxh, element=element)
    rows = []
    for k in range(levels):
        if k:
            domain = domain.refined()
        t0 = time.perf_counter()
        if cell == "octant":
            flow = solve_navier_stokes(domain, viscosity=1.0, density=0.0,
                                       body_force=(1.0, 0.0, 0.0), threads=threads)
        else:
            flow = solve_array(domain, method, threads=threads, velocity_solver=velocity_solver)
        rows.append({"level": k, "h": domain.h, "K": drag_coefficient(flow),
                     "unknowns": flow.unknowns, "wall_s": time.perf_counter() - t0})
        if echo is not None:
            echo(f"h = {domain.h:<8.4g} K = {rows[-1]['K']:.6f}  {flow.unknowns} unknowns, "
                 f"{rows[-1]['wall_s']:.1f} s")
    K = np.array([r["K"] for r in rows])
    orders = [float(math.log2((K[i] - K[i + 1]) / (K[i + 1] - K[i + 2])))
              if (K[i] - K[i + 1]) * (K[i + 1] - K[i + 2]) > 0 else float("nan")
              for i in range(levels - 2)]
    p = orders[-1]
    K_inf = float(K[-1] + (K[-1] - K[-2]) / (2 ** p - 1)) if math.isfinite(p) else float("nan")
    for r in rows:
        r["error_vs_extrapolated"] = abs(r["K"] / K_inf - 1.0)
    result = {"c": c, "levels": rows, "observed_orders": orders, "order": p,
              "K_extrapolated": K_inf, "method": method if cell == "periodic" else "direct",
              "cell": cell, "element": element}
    if out is not None:
        _write_convergence(Path(out), result)
    return result


def _write_convergence(out: Path, result: dict) -> None:
    from nanorheo.analysis.plots import convergence_plot

    out.mkdir(parents=True, exist_ok=True)
    rows = result["levels"]
    cols = {k: np.array([r[k] for r in rows], dtype=float)
            for k in ("h", "K", "error_vs_extrapolated", "unknowns", "wall_s")}
    write_table(out / "drag_convergence.csv", cols)
    convergence_plot(out / "drag_convergence.png", cols["h"], cols["error_vs_extrapolated"],
                     result["order"], f"simple cubic array, c = {result['c']:g}")
    atomic_write_json(out / "drag_convergence.json", result)
