"""``nanorheo validate srd``: the SRD solver's physics checks, measured against theory.

Each check returns a :class:`Check` (measured, expected, tolerance, pass/fail). The same
functions back the slow tests (``pytest -m slow``) so the printed figures and the test suite
cannot drift apart.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.state import Species, State
from nanorheo.io import checkpoint
from nanorheo.io import config as cfg
from nanorheo.run import srd_shear
from nanorheo.simulation import Simulation, set_threads
from nanorheo.srd import SRDIntegrator
from nanorheo.srd.build import random_fluid
from nanorheo.validate.checks import Check, merge, run_checks

# Müller-Plathe runs: box 10 x 10 x 20 cells, M = 5; swap rates chosen per mean free path so
# the shear rate is ~0.03-0.05 / tau (linear regime). Run lengths: 2 sigma < 2 % with margin;
# the error bars were checked against the spread over 5 seeds (docs/srd.md).
VISCOSITY_CASES = {
    "viscosity-random-0.1": {"srd": {"mean_free_path": 0.1},
                             "shear": {"swap_period": 2},
                             "run": {"equilibration_steps": 5000, "production_steps": 100000}},
    "viscosity-random-1.0": {"srd": {"mean_free_path": 1.0},
                             "shear": {"swap_period": 1, "swaps": 4},
                             "run": {"production_steps": 40000}},
    "viscosity-lammps-0.6": {"srd": {"mean_free_path": 0.6, "rule": "lammps"},
                             "shear": {"swap_period": 1, "swaps": 2},
                             "run": {"production_steps": 40000}},
    # SRD+a against its Monte Carlo kinetic theory (at lambda = 0.1 it reads 13 % above it:
    # molecular chaos fails there, docs/srd.md)
    "viscosity-angular-1.0": {"srd": {"mean_free_path": 1.0, "angular_momentum": True,
                                      "thermostat": "rescale"},
                              "shear": {"swap_period": 1, "swaps": 4},
                              "run": {"production_steps": 40000}},
}


#: Couette flow between walls at -U/2 and +U/2 (shear rate 0.05 / tau) with the same fluid as
#: viscosity-random-0.1 (no thermostat, as there: the MBS cell thermostat itself raises eta by
#: ~4.7 % at lambda = 0.1, measured alike with Müller-Plathe and Couette, see docs/srd.md). The
#: virtual wall particles at kT carry the viscous heat out; the mean kT ends ~12 % high.
COUETTE_CASE = {"srd": {"mean_free_path": 0.1},
                "shear": {"method": "couette", "wall_velocity": 1.0},
                "run": {"equilibration_steps": 5000, "production_steps": 100000}}


#: Lees–Edwards at the shear rate of viscosity-random-0.1's Müller-Plathe run (~0.05 / tau),
#: the viscous heat removed by the profile thermostat (a cell thermostat would raise eta ~5 %)
LEES_EDWARDS_CASE = {"srd": {"mean_free_path": 0.1, "thermostat": "profile"},
                     "shear": {"method": "lees-edwards", "shear_rate": 0.05},
                     "run": {"equilibration_steps": 5000, "production_steps": 200000}}


def _per_cell(cell: np.ndarray, a: np.ndarray, ncells: int) -> np.ndarray:
    """Sums (ncells, 3) of the rows of ``a`` (N, 3) per cell."""
    return np.stack([np.bincount(cell, a[:, d], ncells) for d in range(3)], axis=1)


def conservation(seed: int = 1, rule: str = "random-axis") -> Check:
    """One collision: per-cell momentum and kinetic energy before vs after (no thermostat)."""
    state = random_fluid(Box(16, 16, 16), 5.0, seed=seed)
    sim = Simulation(state, seed=seed)
    integ = SRDIntegrator(dt=0.1, rule=rule)
    sim.operations.integrator = integ
    sim.run(3, progress=False)
    integ.grid.bin(state.positions, integ.grid_shift(sim.timestep))
    cell = integ.grid.cell.copy()
    ids_before = state.ids.copy()
    v0 = state.velocities[np.argsort(ids_before)].copy()
    sim.run(1, progress=False)
    v1 = state.velocities[np.argsort(state.ids)]
    cell_by_id = cell[np.argsort(ids_before)]
    n = integ.grid.ncells
    p0, p1 = _per_cell(cell_by_id, v0, n), _per_cell(cell_by_id, v1, n)
    e0 = np.bincount(cell_by_id, (v0**2).sum(axis=1), n)
    e1 = np.bincount(cell_by_id, (v1**2).sum(axis=1), n)
    scale = np.sqrt(np.maximum(e0, 1e-300))  # momentum scale of the cell: sqrt(sum m v^2)
    occupied = e0 > 0
    dp = (np.linalg.norm(p1 - p0, axis=1)[occupied] / scale[occupied]).max()
    de = (np.abs(e1 - e0)[occupied] / e0[occupied]).max()
    ok = dp < 1e-12 and de < 1e-12
    return Check(f"conservation-{rule}", bool(ok),
                 f"max |dP|/|P| = {dp:.2e}, max |dE|/E = {de:.2e} per cell",
                 "< 1e-12 each", {"dp_rel": dp, "de_rel": de, "cells": int(occupied.sum())})


def conservation_angular(seed: int = 1) -> Check:
    """One SRD+a collision: per-cell momentum and angular momentum (about the cell's corner,
    positions within the shifted cell) before vs after (no thermostat)."""
    state = random_fluid(Box(16, 16, 16), 5.0, seed=seed)
    sim = Simulation(state, seed=seed)
    integ = SRDIntegrator(dt=0.1, angular_momentum=True)
    sim.operations.integrator = integ
    sim.run(3, progress=False)
    shift = integ.grid_shift(sim.timestep)
    integ.grid.bin(state.positions, shift)
    by_id = np.argsort(state.ids)
    cell = integ.grid.cell[by_id].copy()
    s = (state.positions[by_id] - shift) / integ.a0
    r = (s - np.floor(s)) * integ.a0  # within the shifted cell
    v0 = state.velocities[by_id].copy()
    sim.run(1, progress=False)
    v1 = state.velocities[np.argsort(state.ids)]
    n = integ.grid.ncells
    scale = np.sqrt(np.bincount(cell, (v0**2).sum(axis=1), n))  # sqrt(sum v^2) per cell
    occupied = scale > 0
    dp = (np.linalg.norm(_per_cell(cell, v1, n) - _per_cell(cell, v0, n), axis=1)[occupied]
          / scale[occupied]).max()
    dl = (np.linalg.norm(_per_cell(cell, np.cross(r, v1), n) - _per_cell(cell, np.cross(r, v0), n),
                         axis=1)[occupied] / (integ.a0 * scale[occupied])).max()
    ok = dp < 1e-12 and dl < 1e-12
    return Check("conservation-angular", bool(ok),
                 f"max |dP|/|P| = {dp:.2e}, max |dL|/(a0 |P|) = {dl:.2e} per cell (SRD+a)",
                 "< 1e-12 each", {"dp_rel": dp, "dl_rel": dl, "cells": int(occupied.sum())})


def maxwell_boltzmann(seed: int = 2, collisions: int = 100) -> Check:
    """Velocities uniform in a cube relax to Maxwell–Boltzmann: chi-square of v_x, v_y, v_z."""
    from scipy import stats

    box = Box(20, 20, 20)
    rg = np.random.default_rng(seed)
    n = 5 * 8000
    v = rg.uniform(-math.sqrt(3.0), math.sqrt(3.0), (n, 3))  # <v^2> = 1 per component
    v -= v.mean(axis=0)
    state = State(box, rg.random((n, 3)) * box.lengths, v, species=[Species("srd")])
    sim = Simulation(state, seed=seed)
    sim.operations.integrator = SRDIntegrator(dt=0.5)
    sim.run(collisions, progress=False)
    kT = float((state.velocities**2).mean())
    edges = np.linspace(-4, 4, 41) * math.sqrt(kT)
    cdf = stats.norm.cdf(edges, scale=math.sqrt(kT))
    pvals = []
    for d in range(3):
        counts, _ = np.histogram(state.velocities[:, d], bins=edges)
        expected = np.diff(cdf) * counts.sum() / (cdf[-1] - cdf[0])
        pvals.append(float(stats.chisquare(counts, expected).pvalue))
    # the initial (uniform) distribution must fail the same test, or the test means nothing
    counts0, _ = np.histogram(v[:, 0], bins=edges)
    p_initial = float(stats.chisquare(counts0, np.diff(cdf) * counts0.sum()
                                      / (cdf[-1] - cdf[0])).pvalue)
    ok = min(pvals) > 1e-3 and p_initial < 1e-10
    return Check("maxwell-boltzmann", bool(ok),
                 f"chi-square p = {', '.join(f'{p:.3f}' for p in pvals)} (initial {p_initial:.0e})",
                 "p > 1e-3 after relaxation, < 1e-10 before",
                 {"p_values": pvals, "p_initial": p_initial, "kT": kT})


def viscosity(name: str, threads: int | None = None, overrides: dict | None = None) -> Check:
    """Müller-Plathe viscosity against kinetic theory: within 3 %, 2 sigma below 2 %."""
    config = cfg.parse(merge(VISCOSITY_CASES[name], overrides or {}))
    res = srd_shear.run(config, None, threads=threads, progress=False)
    m = res["measured"]
    ratio, err = m["viscosity_over_theory"]["value"], m["viscosity_over_theory"]["stderr"]
    ok = abs(ratio - 1.0) < 0.03 and 2 * err < 0.02
    eta = m["viscosity"]
    return Check(name, bool(ok),
                 f"eta = {eta['value']:.4f} ± {eta['stderr']:.4f} (ratio {ratio:.4f} ± {err:.4f})",
                 f"theory {res['theory']['eta']:.4f}, |ratio-1| < 0.03, 2 sigma < 0.02",
                 {"eta": eta, "theory": res["theory"]["eta"], "ratio": ratio, "ratio_err": err,
                  "shear_rate": m["shear_rate"]["value"]})


def flux_linearity(threads: int | None = None, periods=(1, 2, 4, 8, 16)) -> Check:
    """Momentum flux versus shear rate over 5 swap rates: R^2 > 0.999 (report Fig. 5)."""
    rates, fluxes = [], []
    for p in periods:
        config = cfg.parse(merge(VISCOSITY_CASES["viscosity-random-0.1"],
                                  {"shear": {"swap_period": p},
                                   "run": {"production_steps": 40000}}))
        res = srd_shear.run(config, None, threads=threads, progress=False)
        rates.append(res["measured"]["shear_rate"]["value"])
        fluxes.append(res["measured"]["momentum_flux"]["value"])
    rates, fluxes = np.array(rates), np.array(fluxes)
    slope, intercept = np.polyfit(rates, fluxes, 1)
    resid = fluxes - (slope * rates + intercept)
    r2 = 1.0 - (resid**2).sum() / ((fluxes - fluxes.mean()) ** 2).sum()
    ok = r2 > 0.999
    return Check("flux-linearity", bool(ok),
                 f"R^2 = {r2:.5f}, slope (eta) = {slope:.4f}, intercept = {intercept:.2e}",
                 "R^2 > 0.999", {"shear_rate": rates.tolist(), "flux": fluxes.tolist(),
                                 "swap_periods": list(periods), "r2": r2, "slope": slope})


def galilean(threads: int | None = None) -> Check:
    """Viscosity under an imposed uniform flow equals the value at rest (random grid shift)."""
    rest = viscosity("viscosity-random-0.1", threads)
    moving = viscosity("viscosity-random-0.1", threads,
                       {"system": {"flow": (1.0, 0.5, 0.0)}, "seed": 2})
    a, b = rest.detail["eta"], moving.detail["eta"]
    diff = b["value"] - a["value"]
    sigma = math.hypot(a["stderr"], b["stderr"])
    ok = abs(diff) < 3 * sigma
    return Check("galilean-invariance", bool(ok),
                 f"eta(flow) - eta(rest) = {diff:+.4f} ± {sigma:.4f} "
                 f"({b['value']:.4f} vs {a['value']:.4f})", "|difference| < 3 sigma",
                 {"rest": a, "flow": b, "flow_velocity": [1.0, 0.5, 0.0]})


def couette(threads: int | None = None) -> Check:
    """Couette flow between moving no-slip walls: the Müller-Plathe viscosity, no wall slip."""
    mp = viscosity("viscosity-random-0.1", threads)
    res = srd_shear.run(cfg.parse(COUETTE_CASE), None, threads=threads, progress=False)
    m = res["measured"]
    eta, ref = m["viscosity"], mp.detail["eta"]
    diff = eta["value"] - ref["value"]
    sigma = math.hypot(eta["stderr"], ref["stderr"])
    slips = [m["slip_bottom"], m["slip_top"]]
    ok = abs(diff) < 3 * sigma and all(abs(s["value"]) < 3 * s["stderr"] for s in slips)
    return Check("couette", bool(ok),
                 f"eta = {eta['value']:.4f} ± {eta['stderr']:.4f} vs Müller-Plathe "
                 f"{ref['value']:.4f} ± {ref['stderr']:.4f}; slip "
                 + ", ".join(f"{s['value']:+.4f} ± {s['stderr']:.4f}" for s in slips),
                 "|eta difference| < 3 sigma, |slip| < 3 sigma at both walls",
                 {"eta": eta, "muller_plathe": ref, "slip_bottom": slips[0], "slip_top": slips[1],
                  "shear_rate": m["shear_rate"]["value"], "theory": res["theory"]["eta"]})


def _short_config() -> cfg.Config:
    return cfg.parse({"system": {"cells": [6, 6, 12]}, "srd": {"thermostat": "mbs"},
                      "shear": {"slabs": 12},
                      "run": {"equilibration_steps": 100, "production_steps": 400, "blocks": 4}})


def _final(job) -> dict:
    st = job.sim.state
    o = np.argsort(st.ids)
    final = {"x": st.positions[o], "v": st.velocities[o], "img": st.images[o],
             "flux": np.array(job.viscosity.flux)}
    if job.pair_stress is not None:
        final["pair_flux"] = np.array(job.pair_stress.flux)
    return final


def _same(a: dict, b: dict) -> bool:
    return all(np.array_equal(a[k], b[k]) for k in a)


def threads_identical(config: cfg.Config | None = None) -> Check:
    """The same run with 1 and 2 numba threads gives bit-identical particles and results."""
    import numba

    config = config or _short_config()
    results = []
    for t in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
        job = srd_shear.build(config, threads=t)
        job.sim.run(job.total_steps, progress=False)
        results.append(_final(job))
    ok = _same(*results)
    return Check("threads-bit-identical", bool(ok), "identical" if ok else "DIFFERENT",
                 "bit-identical positions, velocities, images, block fluxes (1 vs 2 threads)")


def restart_identical(tmp_dir=None, config: cfg.Config | None = None) -> Check:
    """A run stopped at a checkpoint and resumed equals the uninterrupted run bit for bit."""
    import tempfile
    from pathlib import Path

    config = config or _short_config()
    straight = srd_shear.build(config)
    straight.sim.run(straight.total_steps, progress=False)
    with tempfile.TemporaryDirectory(dir=tmp_dir) as d:
        path = Path(d) / "checkpoint.npz"
        first = srd_shear.build(config)
        first.sim.run(237, progress=False)  # mid-block, between sorts
        checkpoint.save(path, first.sim, srd_shear.fingerprint(config))
        second = srd_shear.build(config)
        checkpoint.load(path, second.sim, srd_shear.fingerprint(config))
        second.sim.run(second.total_steps - second.sim.timestep, progress=False)
    ok = _same(_final(straight), _final(second))
    return Check("restart-bit-identical", bool(ok), "identical" if ok else "DIFFERENT",
                 "bit-identical after checkpoint at step 237 and restart")


def lees_edwards(threads: int | None = None) -> Check:
    """Lees–Edwards viscosity (momentum flux at an imposed shear rate) equals theory within 3 %
    and the Müller-Plathe value within error; the profile has the imposed slope."""
    mp = viscosity("viscosity-random-0.1", threads)
    res = srd_shear.run(cfg.parse(LEES_EDWARDS_CASE), None, threads=threads, progress=False)
    m = res["measured"]
    eta, ref, theory = m["viscosity"], mp.detail["eta"], res["theory"]["eta"]
    diff = eta["value"] - ref["value"]
    sigma = math.hypot(eta["stderr"], ref["stderr"])
    g = m["profile_shear_rate"]
    ok = (abs(eta["value"] / theory - 1) < 0.03 and abs(diff) < 3 * sigma
          and abs(g["value"] - 0.05) < 3 * g["stderr"] + 1e-3)
    return Check("lees-edwards", bool(ok),
                 f"eta = {eta['value']:.4f} ± {eta['stderr']:.4f} (kinetic "
                 f"{m['kinetic']['value']:.3f}, collisional {m['collisional']['value']:.3f}); "
                 f"MP {ref['value']:.4f} ± {ref['stderr']:.4f}; profile slope {g['value']:.5f}",
                 f"theory {theory:.4f} within 3 %, MP within 3 sigma, slope 0.05",
                 {"eta": eta, "mp": ref, "theory": theory, "parts": {
                     k: m[k] for k in ("kinetic", "collisional")}, "profile_shear_rate": g})


def checks(threads: int | None = None) -> dict[str, Callable[[], Check]]:
    """All checks by name, in the order they run."""
    out: dict[str, Callable[[], Check]] = {
        "conservation": lambda: conservation(),
        "conservation-lammps": lambda: conservation(rule="lammps"),
        "conservation-angular": conservation_angular,
        "maxwell-boltzmann": lambda: maxwell_boltzmann(),
        "threads-bit-identical": threads_identical,
        "restart-bit-identical": restart_identical,
    }
    for name in VISCOSITY_CASES:
        out[name] = lambda name=name: viscosity(name, threads)
    out["flux-linearity"] = lambda: flux_linearity(threads)
    out["galilean-invariance"] = lambda: galilean(threads)
    out["couette"] = lambda: couette(threads)
    out["lees-edwards"] = lambda: lees_edwards(threads)
    return out


def run_all(threads: int | None = None, only: list[str] | None = None,
            echo: Callable[[str], None] | None = print) -> list[Check]:
    """Run the checks (all, or those named in ``only``) and echo one line each."""
    set_threads(threads)
    table = checks(threads)
    return run_checks(table, list(table) if only is None else only, echo)
