"""``nanorheo validate srd-colloid``: the SRD–colloid method's checks, measured against theory.

Each check returns a :class:`~nanorheo.validate.checks.Check`; the slow tests run the same
functions. The volume-fraction studies (D(phi), eta(phi)) take an hour or more on 2 cores and
run only when named (``--only``) or with ``--long``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from types import SimpleNamespace

import numpy as np

from nanorheo.core.errors import ConfigError
from nanorheo.io import config as cfg
from nanorheo.run import srd_shear
from nanorheo.simulation import set_threads
from nanorheo.studies.diffusion import SRDA_THERMOSTAT
from nanorheo.validate.checks import Check, run_checks
from nanorheo.validate.checks import merge as _merge

#: a small suspension at rest: 12^3 cells, 6 colloids of radius 2 (phi = 0.12)
SMALL = {"system": {"cells": [12, 12, 12]}, "shear": {"method": "none"},
         "colloids": {"volume_fraction": 0.12},
         "run": {"trajectory_every": 0, "checkpoint_every": 0}}


def _totals(job) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Total momentum and angular momentum (unwrapped positions), and their scales
    sum |m v| and sum |r x m v|, of solvent plus colloids."""
    st, col = job.sim.state, job.coupled.colloids
    r = st.box.unwrap(st.positions, st.images)
    p = st.masses[:, None] * st.velocities
    P = p.sum(0) + col.momentum()
    L = np.cross(r, p).sum(0) + col.angular_momentum()
    scale_p = float(np.abs(p).sum() + np.abs(col.masses[:, None] * col.velocities).sum())
    scale_l = float(np.linalg.norm(np.cross(r, p), axis=1).sum())
    return P, L, scale_p, scale_l


def conservation(steps: int = 1000, rule: str = "no-slip") -> list[Check]:
    """Total momentum over ``steps`` coupled steps (no thermostat, no swaps), to 1e-10
    relative. (Angular momentum is no check here: the standard collision does not keep it, a
    property of the collision, docs/colloids.md, "Conservation"; SRD+a keeps it with the
    periodic image terms booked: tests/srd/test_angular_momentum.py.)"""
    job = srd_shear.build(cfg.parse(_merge(SMALL, {"colloids": {"rule": rule}})))
    P0, _, sp, _ = _totals(job)
    job.sim.run(steps, progress=False)
    P1, _, _, _ = _totals(job)
    dp = float(np.abs(P1 - P0).max() / sp)
    detail = {"steps": steps, "bounces": job.coupled.bounces, "pushed": job.coupled.pushed}
    return [Check(f"momentum-{rule}", dp < 1e-10, f"max |dP| / sum |p| = {dp:.2e}", "< 1e-10",
                  detail)]


def slip_energy(steps: int = 300) -> Check:
    """Slip colloids (standard collision, which keeps the energy; no virtual particles, no
    potential): the kinetic energy of solvent and colloids conserved. The SMALL suspension,
    built from Python: the input refuses slip colloids with the standard collision."""
    from nanorheo.core.box import Box
    from nanorheo.md.build import random_packing
    from nanorheo.studies.diffusion import colloids_in_fluid

    box = Box(*SMALL["system"]["cells"])
    centers = random_packing(box, 2.0, phi=SMALL["colloids"]["volume_fraction"], seed=1)
    sim, integ = colloids_in_fluid(box, centers, "slip", 2.0, 0.1, 1, False, None)
    job = SimpleNamespace(sim=sim, coupled=integ)
    st, col = job.sim.state, job.coupled.colloids

    def energy():
        return st.kinetic_energy() + 0.5 * float((col.masses[:, None] * col.velocities**2).sum()
                                                 + (col.inertia[:, None]
                                                    * col.angular_velocities**2).sum())

    e0 = energy()
    job.sim.run(steps, progress=False)
    de = abs(energy() - e0) / e0
    return Check("energy-slip", de < 1e-11, f"|dE|/E = {de:.2e} over {steps} steps", "< 1e-11",
                 {"bounces": job.coupled.bounces})


def diffusion(rule: str, steps: int = 200_000, threads: int | None = None,
              name: str | None = None, seeds: tuple[int, ...] = (1,), **options) -> Check:
    """One colloid's D (Yeh–Hummer corrected) within 10 % of Stokes–Einstein; ``options`` go
    to :func:`nanorheo.studies.diffusion.one_colloid`. Over several ``seeds`` the ratio is
    their mean, its error the seeds' scatter (standard error of the mean)."""
    from nanorheo.analysis.blocks import block_mean
    from nanorheo.studies.diffusion import one_colloid

    runs = [one_colloid(rule, steps=steps, seed=s, threads=threads, **options) for s in seeds]
    r = runs[0]
    if len(runs) == 1:
        ratio, err = r["ratio"], r["ratio_err"]
        measured = (f"D = {r['D_inf']:.5f} (periodic {r['D_pbc']:.5f} ± {r['D_pbc_err']:.5f}), "
                    f"ratio {ratio:.3f} ± {err:.3f} (lambda {r['lam']:g})")
        data = r
    else:
        ratio, err = block_mean(np.array([q["ratio"] for q in runs]))
        each = ", ".join(f"{q['ratio']:.3f} ± {q['ratio_err']:.3f}" for q in runs)
        measured = (f"ratio {ratio:.3f} ± {err:.3f} over seeds {', '.join(map(str, seeds))} "
                    f"({each}; lambda {r['lam']:g})")
        data = {"ratio": ratio, "ratio_err": err, "seeds": list(seeds), "runs": runs}
    ok = abs(ratio - 1.0) < 0.10
    return Check(name or f"diffusion-{rule}", bool(ok), measured,
                 f"Stokes–Einstein {r['D_stokes_einstein']:.5f} within 10 %", data)


def drag(rule: str, steps: int = 60_000, threads: int | None = None, radius: float = 2.0,
         L: int = 16, name: str | None = None, **options) -> Check:
    """Drag on a colloid pulled at 0.05 a0/tau within 10 % of Stokes with the periodic-array
    correction of :func:`nanorheo.theory.periodic.periodic_drag` (R = ``radius`` a0 in an L^3
    box); ``options`` go to :func:`nanorheo.studies.drag.pulled_colloid`."""
    from nanorheo.studies.drag import pulled_colloid

    r = pulled_colloid(rule, speed=0.05, steps=steps, threads=threads, radius=radius, L=L,
                       **options)
    ok = abs(r["ratio"] - 1.0) < 0.10
    return Check(name or f"drag-{rule}", bool(ok),
                 f"F = {r['drag']:.3f} ± {r['drag_err']:.3f}, ratio {r['ratio']:.3f} ± "
                 f"{r['ratio_err']:.3f} (lambda {r['lam']:g})",
                 f"periodic Stokes {r['drag_theory']:.3f} within 10 %",
                 r)


#: the SRD+a solvent of the slip checks, by itself: lambda = 0.1, M = 5, the thermostat of the
#: colloid runs (:data:`nanorheo.studies.diffusion.SRDA_THERMOSTAT`); Müller-Plathe in
#: 10 x 10 x 20 cells at a shear rate ~0.08 / tau (~1 min on one core)
SRDA_SOLVENT = {"system": {"cells": [10, 10, 20]},
                "srd": {"mean_free_path": 0.1, "angular_momentum": True,
                        "thermostat": SRDA_THERMOSTAT},
                "shear": {"method": "muller-plathe", "swap_period": 4, "swaps": 4, "slabs": 20},
                "run": {"equilibration_steps": 5000, "production_steps": 100_000, "blocks": 20,
                        "trajectory_every": 0, "checkpoint_every": 0}}


@functools.lru_cache(maxsize=4)
def srda_solvent_viscosity(threads: int | None = None) -> float:
    """The measured viscosity of the slip checks' solvent (SRD+a at lambda = 0.1). Their
    Stokes references use it rather than the one-collision kinetic theory, which reads 13 %
    low there (molecular chaos fails at small lambda, docs/srd.md), as the report compares
    with the measured solvent viscosity."""
    res = srd_shear.run(cfg.parse(SRDA_SOLVENT), None, threads=threads, progress=False)
    return float(res["measured"]["viscosity"]["value"])


def _slip_srda(check: Callable[..., Check], name: str, threads: int | None,
               **options) -> Check:
    """A slip check in the SRD+a solvent, without virtual particles (slip friction needs an
    angular-momentum-conserving collision: Theers et al., PRE 93, 032604 (2016))."""
    eta = srda_solvent_viscosity(threads)
    return check("slip", threads=threads, name=name, virtual=False, angular_momentum=True,
                 eta=eta, **options)


#: bad inputs of the issue and the message each must produce
BAD_INPUTS = [
    ({"colloids": {"volume_fraction": 0.7}}, "random close packing is 0.64"),
    ({"colloids": {"radius": 0.5}}, "must be >= system.a0"),
    ({"srd": {"shift": False, "mean_free_path": 0.2}}, "must be true when srd.mean_free_path"),
]


def input_rules() -> Check:
    """Overlapping colloids, phi above random close packing, radius below a0, lambda < 0.5 a0
    without grid shift: each is refused with a message naming the rule."""
    from nanorheo.core.box import Box
    from nanorheo.md.build import check_no_overlap

    seen = []
    for data, text in BAD_INPUTS:
        try:
            cfg.parse(data)
            seen.append(f"accepted {data}")
        except ConfigError as err:
            seen.append(str(err) if text in str(err) else f"wrong message: {err}")
    try:
        check_no_overlap(np.array([[1.0, 1.0, 1.0], [4.5, 1.0, 1.0]]), np.array([2.0, 2.0]),
                         Box(12, 12, 12))
        seen.append("overlap accepted")
    except ConfigError as err:
        seen.append(str(err))
    ok = all(("accepted" not in s and "wrong message" not in s) for s in seen)
    return Check("input-rules", ok, f"{len(seen)} refused" if ok else "; ".join(seen),
                 "each refused naming the rule", {"messages": seen})


def diffusion_phi(threads: int | None = None) -> list[Check]:
    """D(phi)/D0 for phi = 0.05 ... 0.30 (125 000 steps each): the initial slope of the
    long-time self-diffusion (MSD over 400–1200 tau, beyond R^2/D0; D0 fitted, the one colloid
    as one point) and of the short-time one (10–50 tau, from the same trajectories), each in
    [-2.5, -1.5] (theory -2.1 long time, -1.83 short time)."""
    import tempfile

    from nanorheo.studies.suspension import diffusion_vs_phi, refit_diffusion

    checks = []
    with tempfile.TemporaryDirectory() as tmp:
        long = diffusion_vs_phi([0.05, 0.1, 0.15, 0.2, 0.3], steps=125_000, steps_dilute=250_000,
                                out=tmp, threads=threads, t_fit=(400.0, 1200.0), blocks=5)
        short = refit_diffusion(tmp, (10.0, 50.0), blocks=10)
    for name, r, theory in (("diffusion-phi-long-time", long, -2.1),
                            ("diffusion-phi-short-time", short, -1.83)):
        k, e = r["free_intercept_slope"], r["free_intercept_slope_err"]
        checks.append(Check(name, -2.5 <= k <= -1.5,
                            f"initial slope {k:.2f} ± {e:.2f} (D0 fitted; D0 fixed: "
                            f"{r['initial_slope']:.2f} ± {r['initial_slope_err']:.2f})",
                            f"in [-2.5, -1.5] (theory {theory})", r))
    return checks


def viscosity_phi(threads: int | None = None, radius: float = 2.0,
                  name: str = "viscosity-phi") -> Check:
    """eta(phi)/eta_s, phi = 0.05 ... 0.35: within 10 % of Einstein–Batchelor at phi <= 0.1,
    and consistent with Krieger–Dougherty ([eta] = 2.5): phi_c in [0.58, 0.64], and the fit's
    chi^2 one that the right model with these errors reaches at least 1 % of the time
    (p >= 0.01). ``radius`` [a0]: the default suspension scaled to it
    (:func:`nanorheo.studies.suspension.at_radius`)."""
    from nanorheo.studies.suspension import at_radius, viscosity_vs_phi

    r = viscosity_vs_phi([0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35],
                         at_radius(cfg.DEFAULT, radius), threads=threads)
    fit, dev = r["krieger_dougherty_fit"], r["einstein_batchelor_max_deviation_dilute"]
    ok = (dev < 0.10 and fit["phi_c_high"] >= 0.58 and fit["phi_c_low"] <= 0.64
          and not fit["at_grid_edge"] and fit["p_value"] >= 0.01)
    return Check(name, bool(ok),
                 f"max |eta_r/EB - 1| (phi <= 0.1) = {dev:.3f}; phi_c = {fit['phi_c']:.3f} "
                 f"({fit['phi_c_low']:.3f}–{fit['phi_c_high']:.3f}), chi2/dof "
                 f"{fit['chi2_per_dof']:.2f} (p = {fit['p_value']:.2g})",
                 "< 0.10; phi_c consistent with 0.58–0.64, p >= 0.01", r)


def viscosity_methods(steps: int = 60_000, threads: int | None = None) -> Check:
    """eta/eta_s of the default suspension (phi = 0.2) by Müller-Plathe shear of the solvent
    and by Lees–Edwards shear at the shear rate the Müller-Plathe run measured (the same
    suspension, seed and run length; profile thermostat for Lees–Edwards): they agree within
    two combined standard errors."""
    base = _merge(cfg.DEFAULT, {"run": {"production_steps": steps, "trajectory_every": 0,
                                        "checkpoint_every": 0}})
    mp = srd_shear.run(cfg.parse(base), None, threads=threads, progress=False)
    rate = mp["measured"]["shear_rate"]["value"]
    le_config = _merge(base, {"shear": {"method": "lees-edwards", "shear_rate": rate},
                              "srd": {"thermostat": "profile"}})
    le = srd_shear.run(cfg.parse(le_config), None, threads=threads, progress=False)
    a, b = (r["measured"]["relative_viscosity"] for r in (mp, le))
    sigma = float(np.hypot(a["stderr"], b["stderr"]))
    diff = b["value"] - a["value"]
    detail = {"muller_plathe": a, "lees_edwards": b, "shear_rate": rate,
              "lees_edwards_parts": {k: le["measured"][k] for k in
                                     ("kinetic", "collisional", "coupling")}}
    return Check("viscosity-mp-vs-le", abs(diff) <= 2.0 * sigma,
                 f"eta/eta_s MP {a['value']:.3f} ± {a['stderr']:.3f}, LE {b['value']:.3f} ± "
                 f"{b['stderr']:.3f} (difference {diff / sigma:+.1f} sigma)",
                 "within 2 combined standard errors", detail)


LONG = ("diffusion-phi", "viscosity-phi", "viscosity-phi-R3")


def checks(threads: int | None = None) -> dict[str, Callable[[], list[Check] | Check]]:
    """All checks by name, in the order they run (the LONG ones last)."""
    return {
        "conservation": lambda: conservation(),
        "energy-slip": slip_energy,
        "input-rules": input_rules,
        "diffusion-no-slip": lambda: diffusion("no-slip", threads=threads),
        "drag-no-slip": lambda: drag("no-slip", threads=threads),
        # slip colloids need SRD+a (the standard collision, refused for them by the input,
        # gave D 1.25x and drag 0.81x: docs/colloids.md), against the measured solvent
        # viscosity: D over five seeds
        # (one seed's D scatters by +-0.05, 1.00-1.13; ~30 min on one core), the drag over
        # 200 000 steps (~10 min; 60 000 left +-0.05, and two seeds 2 errors apart)
        "diffusion-slip-srda": lambda: _slip_srda(diffusion, "diffusion-slip-srda", threads,
                                                  seeds=(1, 2, 3, 4, 5)),
        "drag-slip-srda": lambda: _slip_srda(drag, "drag-slip-srda", threads, steps=200_000),
        # the same at twice the radius and box (17 min on one core)
        "drag-slip-srda-R4": lambda: _slip_srda(drag, "drag-slip-srda-R4", threads,
                                                radius=4.0, L=32),
        # the surface (Enskog) friction acts in series with Stokes' and its share falls as
        # 1/R: the same R/L at twice the radius (4 min on 2 cores)
        "drag-no-slip-R4": lambda: drag("no-slip", steps=40_000, threads=threads, radius=4.0,
                                        L=32, name="drag-no-slip-R4"),
        # the two viscosity methods on one suspension (phi = 0.2; 8 min on 2 cores)
        "viscosity-mp-vs-le": lambda: viscosity_methods(threads=threads),
        "diffusion-phi": lambda: diffusion_phi(threads),
        "viscosity-phi": lambda: viscosity_phi(threads),
        # the same colloids resolved by 1.5x finer cells (R = 3 a0, 24 x 24 x 48 cells;
        # ~60 min on one core): the Krieger–Dougherty form that R = 2 a0 misses
        "viscosity-phi-R3": lambda: viscosity_phi(threads, radius=3.0, name="viscosity-phi-R3"),
    }


def run_all(threads: int | None = None, only: list[str] | None = None, long: bool = False,
            echo: Callable[[str], None] | None = print) -> list[Check]:
    """Run the checks (all but the LONG ones unless ``long``, or those in ``only``)."""
    set_threads(threads)
    table = checks(threads)
    names = [n for n in table if long or n not in LONG] if only is None else only
    return run_checks(table, names, echo)
