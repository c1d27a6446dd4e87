"""``nanorheo validate fem``: the finite-element solver's checks, measured against exact
solutions and Zick & Homsy (criteria and figures: docs/fem.md). The same functions back the
tests."""

from __future__ import annotations

from collections.abc import Callable

from nanorheo.fem import reference as ref
from nanorheo.fem.mesh import simple_cubic_cell, spherical_shell
from nanorheo.fem.spaces import ngsolve
from nanorheo.fem.stokes import solve_stokes
from nanorheo.studies import drag_array, poiseuille, sphere_drag
from nanorheo.validate.checks import Check, run_checks


def poiseuille_check(threads: int | None = None, maxh: float = 0.3) -> list[Check]:
    """P2 velocity exact (coupled) and the projection's steady pressure gradient and velocity
    independent of dt."""
    res = poiseuille.poiseuille(maxh=maxh, threads=threads)
    c = res["coupled"]
    out = [Check("poiseuille-exact", c["velocity_l2_relative_error"] < 1e-9,
                 f"L2 error {c['velocity_l2_relative_error']:.2e}",
                 "< 1e-9 (P2 holds the parabola)",
                 c)]
    proj = res["projection"]
    grads = [p["mean_pressure_gradient_x"] for p in proj]
    errs = [p["velocity_l2_relative_error"] for p in proj]
    spread = max(grads) - min(grads)
    out.append(Check("poiseuille-projection-dt",
                     spread < 1e-8 and max(errs) < 1e-7 and abs(grads[0] + 1.0) < 1e-7,
                     f"dp/dx {', '.join(f'{g:.10f}' for g in grads)} at dt "
                     f"{', '.join(str(p['dt']) for p in proj)}; L2 error <= {max(errs):.1e}",
                     "dp/dx = -1 for every dt (spread < 1e-8), L2 error < 1e-7", {"runs": proj}))
    return out


def drag_0125(threads: int | None = None, maxh: float = drag_array.DEFAULT_MAXH) -> Check:
    """K at c = 0.125 within 0.5 % of Zick & Homsy's 4.292."""
    r = drag_array.drag_point(0.125, maxh=maxh, threads=threads)
    return Check("drag-c0.125", abs(r["relative_error"]) < 0.005,
                 f"K = {r['K']:.4f} ({r['relative_error']:+.2%}, {r['unknowns']} unknowns)",
                 "4.292 ± 0.5 % (Zick & Homsy)", r)


def drag_table(threads: int | None = None, maxh: float = drag_array.DEFAULT_MAXH,
               fractions=drag_array.DEFAULT_FRACTIONS) -> Check:
    """K(c) within 1 % of Zick & Homsy (Sangani–Acrivos series at the dilute end)."""
    res = drag_array.drag_vs_volume_fraction(fractions, maxh=maxh, threads=threads)
    worst = max(res["points"], key=lambda r: abs(r["relative_error"]))
    return Check("drag-table", res["max_relative_error"] < 0.01,
                 f"max |dK/K| = {res['max_relative_error']:.2%} (at c = {worst['c']:g}) over "
                 f"c = {', '.join(f'{c:g}' for c in fractions)}",
                 "< 1 % of Zick & Homsy / Sangani–Acrivos", res)


#: the energy-norm convergence order of each element's velocity (Taylor–Hood P2/P1: 2;
#: MINI P1+bubble/P1: 1), with curved P2 geometry
ENERGY_ORDER = {"taylor-hood": 2, "mini": 1}
#: slack of the convergence bounds for meshes not yet in the asymptotic range
ORDER_SLACK_LOW, ORDER_SLACK_HIGH = 0.3, 0.5


def order_bounds(element: str) -> tuple[float, float]:
    """The drag is a functional of the flow: its error converges at least at the energy-norm
    order k and at most at twice it (superconvergence of residual-based functionals):
    [k - slack, 2k + slack]."""
    k = ENERGY_ORDER[element]
    return k - ORDER_SLACK_LOW, 2 * k + ORDER_SLACK_HIGH


def convergence_order(threads: int | None = None, levels: int = 4, element: str = "taylor-hood",
                      cell: str = "octant", name: str = "drag-convergence") -> Check:
    """Observed order of the drag error in h at c = 0.27 (the report's Fig. 3) from the finest
    three of ``levels`` meshes, within :func:`order_bounds` of the element."""
    res = drag_array.convergence(levels=levels, threads=threads, element=element, cell=cell)
    p = res["order"]
    lo, hi = order_bounds(element)
    successive = ", ".join(f"{o:.2f}" for o in res["observed_orders"])
    return Check(name, lo <= p <= hi, f"order {p:.2f} (successive: {successive})",
                 f"{lo:g} … {hi:g} ({element}: energy-norm order {ENERGY_ORDER[element]}, "
                 "a functional up to twice it)", res)


def projection_vs_coupled(threads: int | None = None, maxh: float = 0.1,
                          dts=(0.01, 0.1)) -> list[Check]:
    """Same steady drag from the projection scheme and the coupled solver (0.2 %), and the
    projection's steady drag unchanged (0.1 %) over a 10x range of dt."""
    domain = simple_cubic_cell(0.125, maxh=maxh)
    K_c = drag_array.drag_coefficient(drag_array.solve_array(domain, "coupled",
                                                             threads=threads))
    runs = []
    for dt in dts:
        flow = drag_array.solve_array(domain, "projection", dt=dt, threads=threads)
        runs.append({"dt": dt, "K": drag_array.drag_coefficient(flow),
                     "steps": flow.info["steps"]})
    dev = max(abs(r["K"] / K_c - 1) for r in runs)
    spread = (max(r["K"] for r in runs) - min(r["K"] for r in runs)) / K_c
    detail = {"K_coupled": K_c, "runs": runs, "maxh": maxh}
    return [Check("projection-vs-coupled", dev < 0.002,
                  f"max |K_proj / K_coupled - 1| = {dev:.1e}", "< 2e-3", detail),
            Check("projection-dt", spread < 0.001,
                  f"K spread {spread:.1e} over dt = {', '.join(str(d) for d in dts)}",
                  "< 1e-3 over a 10x range", detail)]


def rotating_sphere(threads: int | None = None, inner: float = 0.5, outer: float = 2.0,
                    maxh: float = 0.4, inner_maxh: float = 0.1) -> Check:
    """Torque on a sphere rotating inside a fixed concentric sphere = 8 pi mu a^3 Omega /
    (1 - (a/b)^3) within 1 % (residual-based torque)."""
    ng = ngsolve()
    domain = spherical_shell(inner, outer, maxh=maxh, inner_maxh=inner_maxh)
    omega = 1.0
    flow = solve_stokes(domain, body_force=(0.0, 0.0, 0.0), threads=threads,
                        boundary_velocity={"sphere0": ng.CF((-omega * ng.y, omega * ng.x, 0.0))})
    torque = -flow.forces()[0].torque[2]
    traction = -flow.traction_forces()[0].torque[2]
    exact = ref.shell_torque(1.0, inner, outer, omega)
    return Check("rotating-sphere-torque", abs(torque / exact - 1) < 0.01,
                 f"T = {torque:.5f} ({torque / exact - 1:+.2%}; surface traction "
                 f"{traction / exact - 1:+.2%})",
                 f"{exact:.5f} ± 1 % (8 pi mu a^3 Omega / (1 - (a/b)^3))",
                 {"torque": torque, "traction_torque": traction, "exact": exact,
                  "unknowns": flow.unknowns})


def settling_sphere(threads: int | None = None, maxh: float = 0.1, dt: float = 0.005,
                    steps: int = 80, density_ratio: float = 2.0) -> Check:
    """A sphere settling in a periodic cell (c = 0.125, unsteady Stokes + explicit DEM)
    reaches the terminal slip W / (6 pi mu a K) within 2 %, K from the fixed-sphere drag on
    the same mesh; the ratio to Zick & Homsy's K is reported too."""
    from nanorheo.fem.coupling import SettlingSphere

    domain = simple_cubic_cell(0.125, maxh=maxh)
    K = drag_array.drag_coefficient(drag_array.solve_array(domain, threads=threads))
    sphere = SettlingSphere(domain, weight=(0.0, 0.0, -1.0), density_ratio=density_ratio,
                            dt=dt, threads=threads)
    sphere.step(steps)
    slip = -sphere.history[-1]["slip"][2]
    late = -sphere.history[-steps // 4]["slip"][2]
    ratio = slip / sphere.terminal_slip(K)
    ratio_zh = slip / sphere.terminal_slip(ref.ZICK_HOMSY_SC[0.125])
    return Check("settling-sphere", abs(ratio - 1) < 0.02 and abs(slip / late - 1) < 1e-3,
                 f"slip / (W / 6 pi mu a K) = {ratio:.4f} (Zick & Homsy K: {ratio_zh:.4f}) at "
                 f"t = {sphere.solver.time:g}", "1 ± 0.02, steady",
                 {"slip": slip, "K_mesh": K, "ratio": ratio, "ratio_zick_homsy": ratio_zh,
                  "history": sphere.history[::10]})


def isolated_sphere(threads: int | None = None, reynolds=sphere_drag.DEFAULT_REYNOLDS) -> Check:
    """C_D of an isolated sphere at Re = 1, 10, 100 (steady Navier–Stokes, large box) within
    3 % of the Clift–Grace–Weber standard drag curve; Schiller–Naumann reported alongside."""
    res = sphere_drag.sphere_drag(reynolds, threads=threads)
    pts = res["points"]
    return Check("isolated-sphere-drag", res["max_error_clift_grace_weber"] < 0.03,
                 "C_D " + ", ".join(f"{p['Cd']:.4f} (Re {p['Re']:g}: CGW "
                                    f"{p['error_clift_grace_weber']:+.2%}, SN "
                                    f"{p['error_schiller_naumann']:+.2%})" for p in pts),
                 "within 3 % of Clift, Grace & Weber (1978) at every Re",
                 res)


def fixed_mesh_settling(threads: int | None = None, maxh: float = 0.1) -> Check:
    """A sphere settling through a fixed background mesh (CutFEM, no re-meshing) reaches the
    terminal slip of the re-meshed method (:func:`settling_sphere`, same h) within 3 %."""
    from nanorheo.fem import cutfem

    remeshed = settling_sphere(threads=threads, maxh=maxh)
    fixed = cutfem.settling_run(maxh, threads=threads)
    re_zh = remeshed.detail["ratio_zick_homsy"]
    ratio = fixed["ratio_zick_homsy"] / re_zh
    return Check("fixed-mesh-settling", abs(ratio - 1) < 0.03,
                 f"fixed / re-meshed terminal slip = {ratio:.4f} (fixed mesh vs Zick & Homsy "
                 f"{fixed['ratio_zick_homsy']:.4f}, re-meshed {re_zh:.4f}); drag spread along "
                 f"the path {fixed['K_path_spread']:.1e}",
                 "1 ± 0.03", {"fixed": {k: v for k, v in fixed.items() if k != "history"},
                              "remeshed": remeshed.detail})


def pair_shear(threads: int | None = None) -> Check:
    """Two free spheres passing in Couette flow, re-meshed every step: the offset after
    passing equals the one before (Stokes reversibility) within 2 %."""
    from nanorheo.studies.sphere_pair_shear import pair_in_shear

    res = pair_in_shear(threads=threads)
    return Check("pair-shear-reversibility", abs(res["reversibility_error"]) < 0.02,
                 f"{res['kind']}: offset {res['offset_before']:g} -> {res['offset_after']:.4f} "
                 f"({res['reversibility_error']:+.2%}), closest distance "
                 f"{res['min_distance']:.3f}, {res['solves']} meshes",
                 "|offset after| = offset before ± 2 %",
                 {k: v for k, v in res.items() if k != "trajectory"})


def checks(threads: int | None = None) -> dict[str, Callable]:
    return {
        "poiseuille": lambda: poiseuille_check(threads),
        "drag-c0.125": lambda: drag_0125(threads),
        "drag-table": lambda: drag_table(threads),
        "projection": lambda: projection_vs_coupled(threads),
        "rotating-sphere": lambda: rotating_sphere(threads),
        "settling-sphere": lambda: settling_sphere(threads),
        "isolated-sphere": lambda: isolated_sphere(threads),
        "fixed-mesh-settling": lambda: fixed_mesh_settling(threads),
        "pair-shear": lambda: pair_shear(threads),
        "drag-convergence": lambda: convergence_order(threads),
        "drag-convergence-mini": lambda: convergence_order(
            threads, element="mini", name="drag-convergence-mini"),
    }


def run_all(threads: int | None = None, only: list[str] | None = None,
            echo: Callable[[str], None] | None = print) -> list[Check]:
    table = checks(threads)
    return run_checks(table, list(table) if only is None else only, echo)
