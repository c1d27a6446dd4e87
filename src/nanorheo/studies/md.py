"""Explicit-solvent MD studies of nanoparticle suspensions (the report's Figs. 11 and 12).

- :func:`structure`: g_nn(r) and g_ns(r) at each volume fraction, explicit solvent against the
  implicit twin (the same nanoparticles at the explicit run's volume fraction after its NPT,
  the solvent removed, a Stokes-friction Langevin bath): first-peak position and height with
  block errors and their explicit - implicit difference in standard errors, and the
  explicit g_nn's solvent-separated peak against the implicit g_nn there.
- :func:`diffusion`: D(phi_v) / D0 of the nanoparticles for each Hamaker pair (Yeh–Hummer
  corrected, D0 = kT / (6 pi eta_s a)), with the initial slope of a weighted line at low phi_v
  against Cichocki & Felderhof's long-time -2.1.

Each point is one :func:`nanorheo.run.md.run` in its own directory (resumable from its
checkpoint); the box holds as many nanoparticles as fill ``edge`` at that phi_v, so every
point has the same box size and finite-size corrections.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np

from nanorheo.analysis.fits import weighted_lstsq
from nanorheo.core.errors import require
from nanorheo.io.config import parse
from nanorheo.io.files import atomic_write_json
from nanorheo.io.table import write_table
from nanorheo.run import md as md_run
from nanorheo.run.common import check_resumable, fingerprint
from nanorheo.studies.suspension import SLOPE_LONG

#: the report's Hamaker pairs (A_nn, A_ns) [epsilon]
HAMAKER_PAIRS = {"hard-sphere-like": (1.0, 72.0), "same-density": (12.9, 258.0),
                 "gel": (4.0 * math.pi**2, 450.0)}

#: the studies' base input: a = 2.5 sigma (the report also ran it; R^2/D ~ 300 tau), the
#: report's cutoffs (LJ 3, nanoparticle–solvent a + 4, nanoparticles 5 a), T = 1, NPT to
#: P = 0.1 from a solvent lattice at 0.66 (near that pressure's density), Langevin damp 100
STUDY_BASE = {
    "seed": 11,
    "md": {"nanoparticles": {"radius": 2.5, "A_nn": 1.0, "A_ns": 72.0},
           "solvent": {"density": 0.66},
           "prepare": {"relax_steps": 1000, "npt_steps": 20000},
           "measure": {"msd_every": 100, "rdf_every": 500}},
    "run": {"equilibration_steps": 10000, "production_steps": 100000, "blocks": 5,
            "sample_every": 100, "log_every": 1000, "trajectory_every": 20000,
            "trajectory_max_particles": 100000, "checkpoint_every": 10000},
}
#: the box edge every point fills [sigma]: > 2 (5 a + skin) for a = 2.5
EDGE = 28.0


def point(base: dict, phi: float, edge: float, **nanoparticles) -> dict:
    """The input dict ``base`` at ``phi`` with the nanoparticle count that fills a box of
    about ``edge`` (validated)."""
    d = copy.deepcopy(base)
    n = d["md"].setdefault("nanoparticles", {})
    n.update(nanoparticles)
    radius = n.get("radius", 5.0)
    n["volume_fraction"] = float(phi)
    n["count"] = max(1, round(phi * edge**3 / (4.0 / 3.0 * math.pi * radius**3)))
    parse(d)
    return d


def implicit_twin(explicit: dict, phi: float) -> dict:
    """The implicit-solvent twin of the input ``explicit`` at volume fraction ``phi``."""
    d = copy.deepcopy(explicit)
    d["md"]["solvent"] = {"model": "implicit"}
    d["md"]["nanoparticles"]["volume_fraction"] = float(phi)
    d["md"]["prepare"] = {**d["md"].get("prepare", {}), "npt_steps": 0}
    parse(d)
    return d


def _check(points: list[tuple[dict, Path | None]]) -> None:
    for data, sub in points:
        if sub is not None and sub.exists():
            check_resumable(sub, fingerprint(parse(data)), fresh=False)


def _run(data: dict, sub: Path | None, threads) -> dict:
    return md_run.run(parse(data), sub, threads=threads, progress=False)


def _peak(res: dict, name: str) -> dict:
    m = res["measured"]
    return {f"{name}_r": m[f"{name}_peak_position"]["value"],
            f"{name}_r_err": m[f"{name}_peak_position"]["stderr"],
            f"{name}_h": m[f"{name}_peak_height"]["value"],
            f"{name}_h_err": m[f"{name}_peak_height"]["stderr"]}


def structure(phis, base: dict | None = None, out: str | Path | None = None,
              threads: int | None = None, edge: float = EDGE) -> dict:
    """Fig. 11: g_nn and g_ns at each phi_v, explicit against implicit solvent."""
    base = copy.deepcopy(STUDY_BASE if base is None else base)
    out = None if out is None else Path(out)
    explicit = [(point(base, phi, edge), None if out is None else out / f"phi_{phi:.3f}"
                 / "explicit") for phi in phis]
    _check(explicit)
    rows, curves = [], {}
    for phi, (data, sub) in zip(phis, explicit, strict=True):
        ex = _run(data, sub, threads)
        phi_actual = ex["suspension"]["volume_fraction"]
        twin = implicit_twin(data, phi_actual)
        isub = None if sub is None else sub.parent / "implicit"
        _check([(twin, isub)])
        im = _run(twin, isub, threads)
        row = {"phi_target": float(phi), "phi": phi_actual,
               "nanoparticles": ex["suspension"]["nanoparticles"],
               **{f"explicit_{k}": v for k, v in _peak(ex, "g_nn").items()},
               **{f"implicit_{k}": v for k, v in _peak(im, "g_nn").items()},
               **_peak(ex, "g_ns"),
               "closest_explicit": ex["suspension"]["closest_pair"],
               "closest_implicit": im["suspension"]["closest_pair"],
               "health": [ex["health"]["status"], im["health"]["status"]],
               "wall_s": ex["wall_s"] + im["wall_s"]}
        for what in ("r", "h"):
            diff = row[f"explicit_g_nn_{what}"] - row[f"implicit_g_nn_{what}"]
            err = math.hypot(row[f"explicit_g_nn_{what}_err"], row[f"implicit_g_nn_{what}_err"])
            row[f"difference_{what}"], row[f"difference_{what}_sigmas"] = diff, diff / err
        if sub is not None:  # keyed by the volume fraction after NPT
            curves[phi_actual] = (_table(sub / "rdf.csv"), _table(isub / "rdf.csv"))
            row.update(solvent_separated_peak(*curves[phi_actual], row["explicit_g_nn_r"]))
        rows.append(row)
    result = {"points": rows, "base": base, "edge": edge}
    if out is not None:
        _write_structure(out, result, curves)
    return result


#: where the solvent-separated peak of g_nn lies beyond the contact peak [sigma]: one solvent
#: diameter, give or take
LAYER_WINDOW = (0.6, 1.6)


def solvent_separated_peak(explicit: dict, implicit: dict, contact: float) -> dict:
    """The explicit-solvent g_nn's maximum in :data:`LAYER_WINDOW` beyond the contact peak at
    ``contact``: two nanoparticles with a solvent layer between them; its position and height
    with the bin's block error, the implicit g_nn in the same bin and the difference in
    standard errors."""
    r, g, e = explicit["r"], explicit["g_nn"], explicit["g_nn_stderr"]
    window = np.flatnonzero((r >= contact + LAYER_WINDOW[0]) & (r <= contact + LAYER_WINDOW[1]))
    k = int(window[np.argmax(g[window])])
    hi, ei = implicit["g_nn"][k], implicit["g_nn_stderr"][k]
    return {"layer_r": float(r[k]), "layer_h_explicit": float(g[k]),
            "layer_h_explicit_err": float(e[k]), "layer_h_implicit": float(hi),
            "layer_h_implicit_err": float(ei),
            "layer_sigmas": float((g[k] - hi) / math.hypot(e[k], ei))}


def _numeric(rows: list[dict]) -> dict:
    """The numeric columns of ``rows`` (names and health words are in the JSON)."""
    return {k: np.array([r[k] for r in rows]) for k, v in rows[0].items()
            if isinstance(v, int | float) and not isinstance(v, bool)}


def _table(path: Path) -> dict:
    data = np.genfromtxt(path, delimiter=",", names=True)
    return {k: np.asarray(data[k]) for k in data.dtype.names}


def _write_structure(out: Path, result: dict, curves: dict) -> None:
    from nanorheo.analysis.plots import rdf_plot

    atomic_write_json(out / "structure.json", result)
    rows = result["points"]
    write_table(out / "structure.csv", _numeric(rows))
    if curves:
        rdf_plot(out / "g_nn.png", curves, "g_nn", "nanoparticle–nanoparticle g(r)")
        rdf_plot(out / "g_ns.png", curves, "g_ns", "nanoparticle–solvent g(r)",
                 implicit=False)


def diffusion(phis, pairs=("hard-sphere-like", "same-density"), base: dict | None = None,
              out: str | Path | None = None, threads: int | None = None,
              edge: float | dict = EDGE) -> dict:
    """Fig. 12: D(phi_v)/D0 for each Hamaker pair of :data:`HAMAKER_PAIRS`; ``edge`` one box
    edge for all, or one per pair (a pair whose solvent NPT compresses more needs a larger
    start)."""
    base = copy.deepcopy(STUDY_BASE if base is None else base)
    for name in pairs:
        require(name in HAMAKER_PAIRS, "--pairs", name, f"must be one of {list(HAMAKER_PAIRS)}")
    edges = edge if isinstance(edge, dict) else {name: edge for name in pairs}
    out = None if out is None else Path(out)
    plan = []
    for name in pairs:
        A_nn, A_ns = HAMAKER_PAIRS[name]
        for phi in phis:
            plan.append((name, phi, point(base, phi, edges[name], A_nn=A_nn, A_ns=A_ns),
                         None if out is None else out / name / f"phi_{phi:.3f}"))
    _check([(d, s) for _, _, d, s in plan])
    rows = []
    for name, phi, data, sub in plan:
        res = _run(data, sub, threads)
        m = res["measured"]
        rows.append({"pair": name, "A_nn": HAMAKER_PAIRS[name][0],
                     "A_ns": HAMAKER_PAIRS[name][1], "phi_target": float(phi),
                     "phi": res["suspension"]["volume_fraction"],
                     "D": m["diffusion_yeh_hummer"]["value"],
                     "D_err": m["diffusion_yeh_hummer"]["stderr"],
                     "D_over_D0": m["diffusion_over_stokes_einstein"]["value"],
                     "D_over_D0_err": m["diffusion_over_stokes_einstein"]["stderr"],
                     "health": res["health"]["status"], "wall_s": res["wall_s"]})
    slopes = {}
    for name in pairs:
        sel = [r for r in rows if r["pair"] == name]
        if len(sel) >= 2:
            phi = np.array([r["phi"] for r in sel])
            y = np.array([r["D_over_D0"] for r in sel])
            e = np.array([r["D_over_D0_err"] for r in sel])
            coef, cov, chi2 = weighted_lstsq(np.stack([np.ones_like(phi), phi], 1), y, e)
            radius = parse(plan[0][2]).md.nanoparticles.radius
            slopes[name] = {"intercept": float(coef[0]), "slope": float(coef[1]),
                            "slope_err": float(math.sqrt(cov[1, 1])),
                            "intercept_err": float(math.sqrt(cov[0, 0])),
                            "cichocki_felderhof": SLOPE_LONG,
                            # D(0) = kT / (6 pi eta a_h) (no slip) or kT / (4 pi eta a_h)
                            "hydrodynamic_radius_no_slip": radius / float(coef[0]),
                            "hydrodynamic_radius_slip": 1.5 * radius / float(coef[0])}
    result = {"points": rows, "fits": slopes, "base": base, "edge": edges}
    if out is not None:
        from nanorheo.analysis.plots import diffusion_plot

        atomic_write_json(out / "diffusion.json", result)
        write_table(out / "diffusion.csv", _numeric(rows))
        diffusion_plot(out / "diffusion.png", rows, slopes)
    return result
