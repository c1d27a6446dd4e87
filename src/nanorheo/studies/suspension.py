"""Suspension studies over volume fraction and shear rate (the report's Figs. 6, 7 and 13).

- :func:`viscosity_vs_phi`: relative viscosity eta/eta_s by Müller-Plathe shear at each phi
  (one :func:`nanorheo.run.srd_shear.run` per point, resumable from its checkpoint),
  compared with Einstein–Batchelor and fitted with Krieger–Dougherty for phi_c.
- :func:`viscosity_vs_rate`: eta/eta_s at one phi under Lees–Edwards shear at each imposed
  shear rate, against the Peclet number gamma R^2 / D0 (shear thinning).
- :func:`diffusion_vs_phi`: colloid self-diffusion D(phi)/D0 from the MSD of every colloid at
  rest (no shear), D0 from one colloid in the same box; the initial slope of a weighted
  quadratic fit, against -1.83 (short-time, Batchelor) and -2.1 (long-time).
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np

from nanorheo.analysis.fits import weighted_lstsq
from nanorheo.analysis.msd import diffusion
from nanorheo.core.errors import require
from nanorheo.io import config as cfg
from nanorheo.io.files import atomic_write_json
from nanorheo.io.table import write_table
from nanorheo.md.build import volume_fraction
from nanorheo.run import srd_shear
from nanorheo.run.common import check_resumable, fingerprint
from nanorheo.theory.periodic import yeh_hummer
from nanorheo.theory.suspension import einstein_batchelor, krieger_dougherty

#: short- and long-time self-diffusion slopes d(D/D0)/dphi of hard spheres (Batchelor, J.
#: Fluid Mech. 74, 1 (1976); 131, 155 (1983))
SLOPE_SHORT, SLOPE_LONG = -1.83, -2.1


def config_at(base: dict, phi: float, **sections) -> cfg.Config:
    """The validated config ``base`` at volume fraction ``phi``, ``sections`` updated."""
    d = copy.deepcopy(base)
    d.setdefault("colloids", {})["volume_fraction"] = phi
    for name, values in sections.items():
        d.setdefault(name, {}).update(values)
    return cfg.parse(d)


def at_radius(base: dict, radius: float) -> dict:
    """The config dict ``base`` (a suspension) with colloids of ``radius`` [a0] in a box, and
    profile slabs, scaled by radius / base radius: the same colloids at every phi, each
    resolved by more collision cells (``examples/suspension_resolved.toml`` is the default at
    R = 3 a0). Box edges and slab counts are rounded to whole cells."""
    d, c = copy.deepcopy(base), cfg.parse(base)
    require(c.colloids is not None, "colloids", None, "must be set to scale a suspension")
    scale = float(radius) / c.colloids.radius
    d.setdefault("system", {})["cells"] = [round(n * scale) for n in c.system.cells]
    d.setdefault("shear", {})["slabs"] = round(c.shear.slabs * scale)
    d["colloids"]["radius"] = float(radius)
    cfg.parse(d)  # validate
    return d


def fit_phi_c(phi: np.ndarray, eta_r: np.ndarray, err: np.ndarray) -> dict:
    """Least-squares phi_c of Krieger–Dougherty ([eta] = 2.5) on a fine grid, with the range
    where chi^2 rises by 1 (one standard error), chi^2 per degree of freedom and its p-value."""
    grid = np.linspace(0.45, 1.0, 5501)
    grid = grid[grid > phi.max()]
    chi2 = np.array([(((eta_r - krieger_dougherty(phi, g)) / err) ** 2).sum() for g in grid])
    best = int(np.argmin(chi2))
    ok = grid[chi2 <= chi2[best] + 1.0]
    dof = max(len(phi) - 1, 1)
    return {"phi_c": float(grid[best]), "phi_c_low": float(ok.min()),
            "phi_c_high": float(ok.max()), "chi2_per_dof": float(chi2[best] / dof),
            "p_value": _chi2_p_value(float(chi2[best]), dof),
            "at_grid_edge": bool(best in (0, len(grid) - 1))}


def _chi2_p_value(chi2: float, dof: int) -> float:
    """Probability that a correct model with Gaussian errors gives chi^2 this large or more."""
    from scipy.stats import chi2 as chi2_law

    return float(chi2_law.sf(chi2, dof))


def fit_krieger_dougherty(phi: np.ndarray, eta_r: np.ndarray, err: np.ndarray) -> dict:
    """Weighted least-squares Krieger–Dougherty with both phi_c and the intrinsic viscosity
    [eta] free (scipy.optimize.curve_fit, absolute errors): their values, standard errors and
    chi^2 per degree of freedom. [eta] below 2.5 means spheres that resist the strain less
    than no-slip ones, e.g. spheres that slip (a Navier-slip sphere has
    [eta] = 2.5 (1 + 2b/R)/(1 + 5b/R))."""
    from scipy.optimize import curve_fit

    def model(p, phi_c, intrinsic):
        return krieger_dougherty(p, phi_c, intrinsic)

    lo = float(phi.max()) * (1 + 1e-6)
    (pc, ie), cov = curve_fit(model, phi, eta_r, p0=[max(0.64, lo + 0.05), 2.5], sigma=err,
                              absolute_sigma=True, bounds=([lo, 0.1], [5.0, 10.0]))
    chi2 = float((((eta_r - model(phi, pc, ie)) / err) ** 2).sum())
    e = np.sqrt(np.diag(cov))
    dof = max(len(phi) - 2, 1)
    return {"phi_c": float(pc), "phi_c_err": float(e[0]), "intrinsic_viscosity": float(ie),
            "intrinsic_viscosity_err": float(e[1]), "chi2_per_dof": chi2 / dof,
            "p_value": _chi2_p_value(chi2, dof)}


def _viscosity_point(res: dict) -> dict:
    """The suspension figures of one :func:`nanorheo.run.srd_shear.run` result: phi,
    colloids, eta/eta_s with its error, the pair forces' part of it (NaN without a pair
    potential), Einstein–Batchelor, wall time."""
    from nanorheo.health import warning_line

    m, s = res["measured"], res["suspension"]
    pair = s.get("pair_relative_viscosity", {"value": math.nan, "stderr": math.nan})
    h = res["health"]
    return {"phi": s["phi"], "colloids": s["colloids"], "health": h["status"],
            "health_warnings": [warning_line(c) for c in h["checks"] if c["status"] != "ok"],
            "eta_r": m["relative_viscosity"]["value"],
            "eta_r_err": m["relative_viscosity"]["stderr"],
            "eta_r_pair": pair["value"], "eta_r_pair_err": pair["stderr"],
            "einstein_batchelor": s["einstein_batchelor"], "wall_s": res["wall_s"]}


def viscosity_vs_phi(phis, base: dict | None = None, production_steps: int | None = None,
                     out: str | Path | None = None, threads: int | None = None) -> dict:
    """eta/eta_s at each volume fraction of ``phis``; ``base`` is a config dict (default: the
    built-in default run) with ``colloids.volume_fraction`` replaced per point."""
    base = copy.deepcopy(base if base is not None else cfg.DEFAULT)
    run = {"production_steps": production_steps} if production_steps else {}
    points = [(config_at(base, float(phi), run=run),
               Path(out) / f"phi_{phi:.3f}" if out is not None else None) for phi in phis]
    _check_points(points)
    rows = []
    for phi, (config, sub) in zip(phis, points, strict=True):
        res = srd_shear.run(config, sub, threads=threads, progress=False)
        rows.append({"phi_target": float(phi), **_viscosity_point(res),
                     "shear_rate": res["measured"]["shear_rate"]["value"]})
    phi = np.array([r["phi"] for r in rows])
    eta_r = np.array([r["eta_r"] for r in rows])
    err = np.array([r["eta_r_err"] for r in rows])
    dilute = phi <= 0.1 + 1e-9
    dev = eta_r[dilute] / einstein_batchelor(phi[dilute]) - 1
    result = {"points": rows, "krieger_dougherty_fit": fit_phi_c(phi, eta_r, err),
              "krieger_dougherty_free_fit": fit_krieger_dougherty(phi, eta_r, err)
              if len(phi) >= 3 else None,
              "einstein_batchelor_max_deviation_dilute":
                  float(np.abs(dev).max()) if dev.size else None}
    if out is not None:
        _write_viscosity(Path(out), result)
    return result


def _check_points(points: list[tuple[cfg.Config, Path | None]]) -> None:
    """Before the first run of a study: every point's directory may hold only its own run."""
    for config, sub in points:
        if sub is not None and sub.exists():
            check_resumable(sub, fingerprint(config), fresh=False)


def peclet(config: cfg.Config, shear_rate: float) -> dict:
    """Colloid Peclet number Pe = gamma R^2 / D0, D0 = kT / (6 pi eta_s R) (no-slip
    Stokes–Einstein with the SRD theory viscosity), and particle Reynolds number
    Re = rho gamma R^2 / eta_s, rho = M m / a0^3."""
    eta = srd_shear.srd_theory(config).eta
    s, radius = config.system, config.colloids.radius
    d0 = s.kT / (6.0 * math.pi * eta * radius)
    rho = s.density * s.mass / s.a0 ** 3
    return {"peclet": shear_rate * radius ** 2 / d0,
            "reynolds": rho * shear_rate * radius ** 2 / eta, "D0_stokes_einstein": d0}


def viscosity_vs_rate(rates, phi: float, base: dict | None = None, steps=60_000,
                      out: str | Path | None = None, threads: int | None = None) -> dict:
    """eta/eta_s of the suspension at volume fraction ``phi`` under Lees–Edwards shear at each
    imposed shear rate of ``rates`` [1/tau] (profile thermostat), one resumable
    :func:`nanorheo.run.srd_shear.run` per rate; ``steps``: production steps, one number
    or one per rate (the stress noise is rate-independent, so the error of eta grows as
    1/rate: equal errors take steps ~ 1/rate^2). ``base``: a config dict (default: the
    built-in default run). Also the weighted slope d(eta/eta_s)/d log10(Pe) (< 0: shear
    thinning)."""
    rates = [float(r) for r in rates]
    per_rate = [int(steps)] * len(rates) if np.ndim(steps) == 0 else [int(n) for n in steps]
    require(len(per_rate) == len(rates), "steps", steps,
            f"must be one number or one per shear rate ({len(rates)})")
    base = copy.deepcopy(base if base is not None else cfg.DEFAULT)
    configs = [config_at(base, float(phi), shear={"method": "lees-edwards", "shear_rate": g},
                         srd={"thermostat": "profile"}, run={"production_steps": n})
               for g, n in zip(rates, per_rate, strict=True)]  # validate all before running
    subs = [Path(out) / f"rate_{g:.6g}" if out is not None else None for g in rates]
    _check_points(list(zip(configs, subs, strict=True)))
    rows = []
    for g, config, sub in zip(rates, configs, subs, strict=True):
        res = srd_shear.run(config, sub, threads=threads, progress=False)
        m = res["measured"]
        rows.append({"shear_rate": g, "steps": config.run.production_steps,
                     **_viscosity_point(res),
                     "profile_shear_rate": m["profile_shear_rate"]["value"],
                     "profile_shear_rate_err": m["profile_shear_rate"]["stderr"],
                     **peclet(config, g),
                     "krieger_dougherty_0.64": res["suspension"]["krieger_dougherty_0.64"]})
    thinning = shear_thinning_slope(*(np.array([r[k] for r in rows])
                                      for k in ("peclet", "eta_r", "eta_r_err")))
    result = {"phi_target": float(phi), "points": rows, "shear_thinning": thinning}
    if out is not None:
        _write_rate(Path(out), result)
    return result


def shear_thinning_slope(pe: np.ndarray, eta_r: np.ndarray, err: np.ndarray) -> dict:
    """Weighted line eta_r = a + b log10(Pe): b and its standard error from the error bars
    (NaN with fewer than 2 distinct rates)."""
    x = np.log10(pe)
    if len(x) < 2 or np.ptp(x) == 0 or not np.all(err > 0):
        return {"slope_per_decade": math.nan, "slope_per_decade_err": math.nan}
    coef, cov = np.polyfit(x, eta_r, 1, w=1.0 / err, cov="unscaled")
    return {"slope_per_decade": float(coef[0]), "slope_per_decade_err": float(math.sqrt(cov[0, 0]))}


def _write_rate(out: Path, result: dict) -> None:
    from nanorheo.analysis.plots import series_plot

    rows = result["points"]
    cols = {k: np.array([r[k] for r in rows]) for k in (
        "shear_rate", "peclet", "reynolds", "eta_r", "eta_r_err", "eta_r_pair",
        "eta_r_pair_err", "profile_shear_rate", "phi", "steps")}
    write_table(out / "viscosity_rate.csv", cols)
    x = np.geomspace(cols["peclet"].min() / 1.5, cols["peclet"].max() * 1.5, 50)
    ref = {"Einstein–Batchelor": rows[0]["einstein_batchelor"],
           "Krieger–Dougherty, $\\phi_c$ = 0.64": rows[0]["krieger_dougherty_0.64"]}
    series_plot(out / "viscosity_rate.png", cols["peclet"], cols["eta_r"], cols["eta_r_err"],
                r"Pe = $\dot\gamma R^2 / D_0$",
                rf"$\eta/\eta_s$ at $\phi$ = {cols['phi'].mean():.3f}",
                {k: (x, np.full_like(x, v)) for k, v in ref.items()}, log_x=True)
    atomic_write_json(out / "viscosity_rate.json", result)


def _write_viscosity(out: Path, result: dict) -> None:
    from nanorheo.analysis.plots import series_plot

    rows = result["points"]
    cols = {k: np.array([r[k] for r in rows]) for k in (
        "phi", "eta_r", "eta_r_err", "eta_r_pair", "eta_r_pair_err", "einstein_batchelor",
        "shear_rate")}
    write_table(out / "viscosity_phi.csv", cols)
    fit = result["krieger_dougherty_fit"]
    x = np.linspace(0, max(cols["phi"].max(), 0.05) * 1.1, 100)
    series_plot(out / "viscosity_phi.png", cols["phi"], cols["eta_r"], cols["eta_r_err"],
                r"$\phi$", r"$\eta/\eta_s$",
                {"Einstein–Batchelor": (x, einstein_batchelor(x)),
                 "Krieger–Dougherty, $\\phi_c$ = 0.58": (x, krieger_dougherty(x, 0.58)),
                 "Krieger–Dougherty, $\\phi_c$ = 0.64": (x, krieger_dougherty(x, 0.64)),
                 f"Krieger–Dougherty, fit $\\phi_c$ = {fit['phi_c']:.3f}":
                     (x, krieger_dougherty(x, fit["phi_c"]))})
    atomic_write_json(out / "viscosity_phi.json", result)


def _require_steps(steps: int, dt: float, blocks: int, every: int, t_max: float) -> None:
    need = 2 * blocks * (int(math.ceil(t_max / dt)) + every)
    require(steps >= need, "steps", steps, f"must be >= {need} ({blocks} blocks, each twice "
                                           f"the fit window of {t_max:g} tau)")


def colloid_diffusion(config: cfg.Config, steps: int, every: int = 10, blocks: int = 10,
                      t_fit: tuple[float, float] = (10.0, 50.0), equilibrate: int = 2000,
                      threads: int | None = None, frames_file: str | Path | None = None) -> dict:
    """D [a0^2/tau] of the colloids of an unsheared suspension from their MSD over ``t_fit``
    [tau] (all colloids, ``blocks`` blocks), the periodic-box value (no Yeh–Hummer correction).
    ``frames_file``: also save the unwrapped colloid positions every ``every`` steps (npz:
    ``positions`` (frames, N, 3), ``frame_dt``) to re-fit other windows later."""
    require(config.shear.method == "none", "shear.method", config.shear.method,
            "must be 'none' for a diffusion run")
    _require_steps(steps, config.dt, blocks, every, t_fit[1])
    job = srd_shear.build(config, threads)
    sim, col = job.sim, job.coupled.colloids
    sim.run(equilibrate, progress=False)
    frames = []
    for _ in range(steps // every):
        sim.run(every, progress=False)
        frames.append(col.positions.copy())
    frames = np.array(frames)
    if frames_file is not None:
        np.savez_compressed(frames_file, positions=frames, frame_dt=every * config.dt)
    d, d_err = diffusion(frames, every * config.dt, t_min=t_fit[0], t_max=t_fit[1],
                         blocks=blocks)
    return {"phi": volume_fraction(sim.state.box, col.radius), "colloids": len(col.radius),
            "D": d, "D_err": d_err, "wall_s": sim.wall_time, "pushed": job.coupled.pushed}


#: the base of the D(phi) study: the default suspension in a cubic box (the Yeh–Hummer
#: correction is for cubic boxes), at rest
DIFFUSION_BASE = {**cfg.DEFAULT, "system": {"cells": [20, 20, 20]}, "shear": {"method": "none"}}


def _slope_fits(phi: np.ndarray, y: np.ndarray, err: np.ndarray) -> dict:
    """Initial slope of y(phi) with y(0) = 1: weighted quadratic 1 + k1 phi + k2 phi^2 over all
    points, and a weighted line 1 + k phi over phi <= 0.2."""
    coef, cov, _ = weighted_lstsq(np.column_stack([phi, phi**2]), y - 1.0, err)
    low = phi <= 0.2 + 1e-9
    k = k_err = float("nan")  # no point at phi <= 0.2: no line
    if low.any():
        line, line_cov, _ = weighted_lstsq(phi[low, None], y[low] - 1.0, err[low])
        k, k_err = float(line[0]), float(math.sqrt(line_cov[0, 0]))
    return {"initial_slope": float(coef[0]), "initial_slope_err": float(math.sqrt(cov[0, 0])),
            "quadratic": float(coef[1]), "linear_slope_phi_le_0.2": k, "linear_slope_err": k_err}


def _free_intercept_slope(phi: np.ndarray, d: np.ndarray, err: np.ndarray) -> dict:
    """Initial slope k of D(phi) = D0 (1 + k phi + q phi^2) with D0 fitted too (weighted
    least squares): k = b/a of a + b phi + c phi^2 (a line a + b phi with three points; NaN
    with fewer), its error propagated from the fit covariance. The one-colloid D0 enters as
    one point with its own error instead of fixing the intercept: at long MSD windows one
    colloid gives a noisy D0 (few independent displacements) and the fixed-intercept fit
    passes all of that noise to the slope."""
    degree = min(2, phi.size - 2)
    if degree < 1:
        nan = float("nan")
        return {"free_intercept_slope": nan, "free_intercept_slope_err": nan,
                "free_intercept_D0": nan, "free_intercept_D0_err": nan}
    coef, cov, _ = weighted_lstsq(np.column_stack([phi**p for p in range(degree + 1)]), d, err)
    a, b = coef[0], coef[1]
    grad = np.zeros(degree + 1)
    grad[:2] = (-b / a**2, 1.0 / a)
    return {"free_intercept_slope": float(b / a),
            "free_intercept_slope_err": float(math.sqrt(grad @ cov @ grad)),
            "free_intercept_D0": float(a), "free_intercept_D0_err": float(math.sqrt(cov[0, 0]))}


def _diffusion_box(base: dict, phi: float) -> dict:
    """What the D(phi) analysis needs of the box of ``base``: cells, a0, kT, the solvent
    viscosity eta_s from SRD theory, and the volume fraction of one colloid."""
    probe = config_at(base, phi)
    cells = list(probe.system.cells)
    a0 = probe.system.a0
    return {"cells": cells, "a0": a0, "kT": probe.system.kT,
            "eta_s": srd_shear.srd_theory(probe).eta, "dt": probe.dt,
            "phi_one": 4.0 / 3.0 * math.pi * probe.colloids.radius**3
            / (float(np.prod(cells)) * a0**3)}


def _diffusion_table(dilute: dict, rows: list[dict], box: dict) -> dict:
    """Ratios D/D0 (periodic box and Yeh–Hummer corrected, see :func:`diffusion_vs_phi`) and
    the initial-slope fits from the one-colloid run ``dilute`` and the suspension ``rows``
    (each with ``phi``, ``D``, ``D_err`` [a0^2/tau]); adds the ratios to ``rows``."""
    cells = box["cells"]
    cubic = cells[0] == cells[1] == cells[2]

    def corrected(d, phi):
        if not cubic:
            return d
        eta = box["eta_s"] * einstein_batchelor(phi)
        return yeh_hummer(d, box["kT"], eta, cells[0] * box["a0"])

    d0, d0_err = dilute["D"], dilute["D_err"]
    d0_inf = corrected(d0, dilute["phi"])
    for r in rows:
        ratio = r["D"] / d0
        rel = math.hypot(r["D_err"] / r["D"], d0_err / d0)
        ratio_inf = corrected(r["D"], r["phi"]) / d0_inf
        r.update({"D_over_D0": ratio, "D_over_D0_err": ratio * rel,
                  "D_inf_over_D0_inf": ratio_inf,
                  "D_inf_over_D0_inf_err": math.hypot(r["D_err"] / d0_inf,
                                                      d0_err / d0_inf * ratio_inf)})
    phi = np.array([r["phi"] for r in rows])
    key = "D_inf_over_D0_inf" if cubic else "D_over_D0"
    fit = _slope_fits(phi, np.array([r[key] for r in rows]),
                      np.array([r[key + "_err"] for r in rows]))
    every = [dilute, *rows]  # the one-colloid run is a point too, at its small phi
    fit.update(_free_intercept_slope(np.array([r["phi"] for r in every]),
                                     np.array([corrected(r["D"], r["phi"]) for r in every]),
                                     np.array([r["D_err"] for r in every])))
    return {"D0": d0, "D0_err": d0_err, "D0_inf": d0_inf, "box_corrected": cubic,
            "fitted": key, "dilute": dilute, "points": rows, "box": box, **fit,
            "slope_short_time": SLOPE_SHORT, "slope_long_time": SLOPE_LONG}


def check_window(t_fit, field: str = "window") -> tuple[float, float]:
    """The MSD fit window (t_min, t_max) [tau] as floats; one-line error naming ``field``
    unless 0 <= t_min < t_max."""
    require(len(t_fit) == 2 and 0 <= t_fit[0] < t_fit[1], field, tuple(t_fit),
            "must be two times 0 <= t_min < t_max [tau]")
    return float(t_fit[0]), float(t_fit[1])


def _diffusion_base(base: dict | None) -> dict:
    """A copy of ``base`` (default :data:`DIFFUSION_BASE`) at rest."""
    base = copy.deepcopy(base if base is not None else DIFFUSION_BASE)
    base["shear"] = {"method": "none"}
    return base


def _frames_path(run_dir: str | Path, tag: str | float) -> Path:
    """Where a D(phi) run keeps the trajectory of ``tag``: "dilute" or a target phi."""
    name = tag if isinstance(tag, str) else f"phi{float(tag):g}"
    return Path(run_dir) / f"frames_{name}.npz"


def diffusion_vs_phi(phis, base: dict | None = None, steps: int = 50_000, steps_dilute=None,
                     out: str | Path | None = None, threads: int | None = None,
                     t_fit: tuple[float, float] = (10.0, 50.0), blocks: int = 10,
                     equilibrate: int = 2000) -> dict:
    """D(phi)/D0 for ``phis`` (each > 0) in the box of ``base`` (default
    :data:`DIFFUSION_BASE`); D0 from one colloid in the same box (``steps_dilute`` steps,
    default 4 ``steps``: one colloid gives few samples). D from the MSD slope over ``t_fit``
    [tau] in ``blocks`` blocks: the default 10–50 tau is short against the Brownian time
    R^2/D0 (~350 tau at R = 2 a0), i.e. short-time self-diffusion; a window of several
    R^2/D0 gives the long-time one; ``equilibrate`` steps before each. With ``out`` the
    colloid trajectories are saved (``frames_phi<phi>.npz``, ``frames_dilute.npz``) and
    :func:`refit_diffusion` fits other windows to them.

    In a cubic box both are also corrected to infinite size (Yeh–Hummer) with the viscosity of
    the suspension around the colloid, eta_s (1 + 2.5 phi + 6.2 phi^2) (Einstein–Batchelor):
    the periodic images' backflow is screened by the suspension, not the solvent, so taking
    eta_s at every phi would bias D/D0 upwards. The initial slope is fitted to the corrected
    ratios (the periodic-box ones where the box is not cubic), with D0 fixed to the one-colloid
    value (``initial_slope``), and to the corrected D of every run, the one-colloid one
    included, with D0 fitted (``free_intercept_slope``)."""
    base = _diffusion_base(base)
    t_fit = check_window(t_fit)
    box = _diffusion_box(base, float(phis[0]))
    _require_steps(steps, box["dt"], blocks, 10, t_fit[1])

    def frames_file(tag):
        if out is None:
            return None
        Path(out).mkdir(parents=True, exist_ok=True)
        return _frames_path(out, tag)

    dilute = colloid_diffusion(config_at(base, box["phi_one"]), steps_dilute or 4 * steps,
                               blocks=blocks, t_fit=t_fit, equilibrate=equilibrate,
                               threads=threads, frames_file=frames_file("dilute"))
    rows = []
    for phi in phis:
        r = colloid_diffusion(config_at(base, float(phi)), steps, blocks=blocks, t_fit=t_fit,
                              equilibrate=equilibrate, threads=threads,
                              frames_file=frames_file(float(phi)))
        r["phi_target"] = float(phi)
        rows.append(r)
    result = {**_diffusion_table(dilute, rows, box), "t_fit": list(t_fit), "blocks": blocks}
    if out is not None:
        _write_diffusion(Path(out), result)
    return result


def refit_diffusion(run_dir: str | Path, t_fit: tuple[float, float], blocks: int = 10,
                    base: dict | None = None, out: str | Path | None = None) -> dict:
    """Fit the saved trajectories of a :func:`diffusion_vs_phi` run in ``run_dir`` over another
    MSD window ``t_fit`` [tau] (``base``: the run's base config, default
    :data:`DIFFUSION_BASE`); written to ``out`` (default ``run_dir/window_<t_min>-<t_max>``)."""
    import json

    run_dir = Path(run_dir)
    t_fit = check_window(t_fit)
    source = run_dir / "diffusion_phi.json"
    require(source.exists(), "run directory", str(run_dir), "must hold diffusion_phi.json")
    old = json.loads(source.read_text())

    def refit(record: dict, tag) -> dict:
        path = _frames_path(run_dir, tag)
        require(path.exists(), "run directory", str(run_dir), f"must hold {path.name}")
        with np.load(path) as f:
            d, err = diffusion(f["positions"], float(f["frame_dt"]), t_min=t_fit[0],
                               t_max=t_fit[1], blocks=blocks)
        return {**{k: record[k] for k in ("phi", "colloids", "phi_target") if k in record},
                "D": d, "D_err": err}

    base = _diffusion_base(base)
    box = _diffusion_box(base, float(old["points"][0]["phi_target"]))
    dilute = refit(old["dilute"], "dilute")
    rows = [refit(r, r["phi_target"]) for r in old["points"]]
    result = {**_diffusion_table(dilute, rows, box), "t_fit": list(t_fit), "blocks": blocks,
              "refit_of": str(run_dir)}
    _write_diffusion(Path(out) if out is not None
                     else run_dir / f"window_{t_fit[0]:g}-{t_fit[1]:g}", result)
    return result


def _write_diffusion(out: Path, result: dict) -> None:
    from nanorheo.analysis.plots import series_plot

    out.mkdir(parents=True, exist_ok=True)
    rows = result["points"]
    cols = {k: np.array([r[k] for r in rows]) for k in (
        "phi", "D", "D_err", "D_over_D0", "D_over_D0_err", "D_inf_over_D0_inf",
        "D_inf_over_D0_inf_err")}
    write_table(out / "diffusion_phi.csv", cols)
    key = result["fitted"]
    x = np.linspace(0, cols["phi"].max() * 1.1, 100)
    k1, k2 = result["initial_slope"], result["quadratic"]
    series_plot(out / "diffusion_phi.png", cols["phi"], cols[key], cols[key + "_err"],
                r"$\phi$", r"$D/D_0$" + (" (box-size corrected)" if result["box_corrected"]
                                          else " (periodic box)"),
                {f"fit, initial slope {k1:.2f}": (x, 1 + k1 * x + k2 * x**2),
                 "short time 1 - 1.83 phi": (x, 1 + SLOPE_SHORT * x),
                 "long time 1 - 2.1 phi": (x, 1 + SLOPE_LONG * x)})
    atomic_write_json(out / "diffusion_phi.json", result)
