"""``nanorheo study ...``: the science studies, their tables."""

from __future__ import annotations

import json
import sys
from pathlib import Path

from nanorheo.cli.common import base_config, health_lines, numbers, point_health, print_table
from nanorheo.core.errors import NanorheoError, require
from nanorheo.io.paths import input_dir, output_dir

#: the relative viscosity and its pair forces' part, with errors, as printed by the studies
_ETA_COLUMNS = [("eta/eta_s", "eta_r", 10, ".4f"), ("stderr", "eta_r_err", 8, ".4f"),
                ("pair", "eta_r_pair", 8, ".4f"), ("stderr", "eta_r_pair_err", 8, ".4f")]


def command(args) -> int:
    from nanorheo.io import config as cfg
    from nanorheo.studies import suspension

    if args.study in ("drag-array", "poiseuille", "sphere-drag", "pair-shear"):
        return _study_fem(args)
    if args.study == "viscosity-rate":
        return _study_rate(args)
    if args.study == "viscosity-k":
        return _study_viscosity_k(args)
    if args.study == "pair-squeeze":
        return _study_pair_squeeze(args)
    if args.study in ("md-structure", "md-diffusion"):
        return _study_md(args)

    phis = numbers(args.phi, "--phi")
    require(len(phis) >= 2, "--phi", args.phi, "needs at least 2 volume fractions")
    require(args.steps >= 1000, "--steps", args.steps, "must be >= 1000")
    base = base_config(args.config)
    default = cfg.DEFAULT if args.study == "viscosity-phi" else suspension.DIFFUSION_BASE
    for phi in phis:  # validate every point before the first long run
        suspension.config_at(base or default, phi)
    if not getattr(args, "refit", None):
        out = output_dir(args.out or Path("runs") / args.study, "--out")
    if args.study == "viscosity-phi":
        res = suspension.viscosity_vs_phi(phis, base, args.steps, out, args.threads)
        print_table(res["points"], [("phi", "phi", 7, ".4f"), *_ETA_COLUMNS,
                                    ("E-B", "einstein_batchelor", 7, ".4f")])
        point_health(res["points"], "phi")
        f = res["krieger_dougherty_fit"]
        print(f"Krieger–Dougherty fit: phi_c = {f['phi_c']:.3f} "
              f"({f['phi_c_low']:.3f}–{f['phi_c_high']:.3f}), chi2/dof {f['chi2_per_dof']:.2f} "
              f"(p = {f['p_value']:.2g})"
              + (" (at the edge of the fitted range: no Krieger–Dougherty form fits)"
                 if f["at_grid_edge"] else ""))
        g = res["krieger_dougherty_free_fit"]
        if g is not None:
            print(f"Krieger–Dougherty, [eta] free: phi_c = {g['phi_c']:.3f} ± "
                  f"{g['phi_c_err']:.3f}, [eta] = {g['intrinsic_viscosity']:.2f} ± "
                  f"{g['intrinsic_viscosity_err']:.2f}, chi2/dof {g['chi2_per_dof']:.2f} "
                  f"(p = {g['p_value']:.2g})")
    else:
        try:
            window = tuple(float(t) for t in args.window.split(","))
        except ValueError:
            raise NanorheoError(f"--window = {args.window!r}: must be t_min,t_max [tau]") from None
        window = suspension.check_window(window, "--window")
        require(args.blocks >= 2, "--blocks", args.blocks, "must be >= 2")
        if args.refit:
            input_dir(args.refit, "--refit")
            out = output_dir(args.out or Path(args.refit) / f"window_{window[0]:g}-"
                             f"{window[1]:g}", "--out")
            res = suspension.refit_diffusion(args.refit, window, args.blocks, base, out)
        else:
            res = suspension.diffusion_vs_phi(phis, base, args.steps, args.steps_dilute,
                                              out=out, threads=args.threads, t_fit=window,
                                              blocks=args.blocks)
        print(f"D0 = {res['D0']:.5g} ± {res['D0_err']:.2g} (one colloid, same box; MSD over "
              f"{window[0]:g}-{window[1]:g} tau)")
        for r in res["points"]:
            print(f"phi {r['phi']:.4f}  D/D0 = {r['D_over_D0']:.4f} ± {r['D_over_D0_err']:.4f}")
        print(f"initial slope {res['initial_slope']:.2f} ± {res['initial_slope_err']:.2f}; "
              f"with D0 fitted: {res['free_intercept_slope']:.2f} ± "
              f"{res['free_intercept_slope_err']:.2f} "
              f"(short time {res['slope_short_time']}, long time {res['slope_long_time']})")
    print(f"tables, plots and JSON in {out}/", file=sys.stderr)
    return 0


def _study_fem(args) -> int:
    from nanorheo.studies import drag_array, poiseuille, sphere_drag

    if args.study == "pair-shear":
        from nanorheo.studies import sphere_pair_shear

        out = output_dir(args.out or Path("runs") / "pair-shear", "--out")
        res = sphere_pair_shear.pair_in_shear(separation=args.separation, offset=args.offset,
                                              dt=args.dt, threads=args.threads, out=out,
                                              echo=print)
        print(f"{res['kind']} trajectory: offset {res['offset_before']:g} before, "
              f"{res['offset_after']:.4f} after ({res['reversibility_error']:+.2%}); closest "
              f"centre distance {res['min_distance']:.3f}; {res['solves']} re-meshed solves, "
              f"{res['wall_s']:.0f} s")
        health_lines(res["health"])
        print(f"trajectory table, plot and JSON in {out}/", file=sys.stderr)
        return 0
    if args.study == "sphere-drag":
        reynolds = numbers(args.re, "--re")
        out = output_dir(args.out or Path("runs") / "sphere-drag", "--out")
        w = args.half_width
        res = sphere_drag.sphere_drag(reynolds, out=out, threads=args.threads, echo=print,
                                      half_width=w, upstream=w, downstream=2 * w,
                                      sphere_maxh=args.sphere_maxh, wake_maxh=args.wake_maxh)
        print(f"max |C_D / Clift-Grace-Weber - 1| = {res['max_error_clift_grace_weber']:.2%}, "
              f"max |C_D / Schiller-Naumann - 1| = {res['max_error_schiller_naumann']:.2%}")
        print(f"table, plot and JSON in {out}/", file=sys.stderr)
        return 0
    if args.study == "poiseuille":
        res = poiseuille.poiseuille(maxh=args.maxh, threads=args.threads)
        c = res["coupled"]
        print(f"coupled Stokes: L2 error {c['velocity_l2_relative_error']:.2e}, "
              f"dp/dx {c['mean_pressure_gradient_x']:.10f}, {c['unknowns']} unknowns")
        for p in res["projection"]:
            print(f"projection dt {p['dt']:<5g}: {p['steps']} steps, L2 error "
                  f"{p['velocity_l2_relative_error']:.2e}, dp/dx "
                  f"{p['mean_pressure_gradient_x']:.10f}")
        return 0
    fractions = numbers(args.c, "--c")
    out = output_dir(args.out or Path("runs") / "drag-array", "--out")
    res = drag_array.drag_vs_volume_fraction(fractions, maxh=args.maxh, method=args.method,
                                             out=out, threads=args.threads, echo=print,
                                             element=args.element)
    print(f"max |K/K_ref - 1| = {res['max_relative_error']:.2%}")
    if args.levels:
        conv = drag_array.convergence(levels=args.levels, threads=args.threads, out=out,
                                      cell=args.conv_cell, echo=print, element=args.element)
        print(f"observed order {conv['order']:.2f} (successive "
              f"{', '.join(f'{o:.2f}' for o in conv['observed_orders'])}), K extrapolated "
              f"{conv['K_extrapolated']:.5f}")
    print(f"tables, plots and JSON in {out}/", file=sys.stderr)
    return 0


def _study_md(args) -> int:
    from nanorheo.studies import md as md_studies

    phis = numbers(args.phi, "--phi")
    require(len(phis) >= 1, "--phi", args.phi, "needs at least one volume fraction")
    base = base_config(args.config) or md_studies.STUDY_BASE
    require("md" in base, "config", args.config, "must be an [md] input")
    if args.steps is not None:
        require(args.steps >= 1000, "--steps", args.steps, "must be >= 1000")
        base = {**base, "run": {**base.get("run", {}), "production_steps": args.steps}}
    edges = [md_studies.EDGE] if args.edge is None else numbers(args.edge, "--edge")
    require(all(e > 0 for e in edges), "--edge", args.edge, "must be > 0")
    edge = edges[0]
    out = output_dir(args.out or Path("runs") / args.study, "--out")
    if args.study == "md-structure":
        res = md_studies.structure(phis, base, out, args.threads, edge)
        print_table(res["points"], [
            ("phi", "phi", 7, ".4f"), ("N", "nanoparticles", 5, "d"),
            ("r_ex", "explicit_g_nn_r", 8, ".3f"), ("err", "explicit_g_nn_r_err", 6, ".3f"),
            ("r_im", "implicit_g_nn_r", 8, ".3f"), ("err", "implicit_g_nn_r_err", 6, ".3f"),
            ("dr/err", "difference_r_sigmas", 7, ".1f"),
            ("h_ex", "explicit_g_nn_h", 7, ".3f"), ("h_im", "implicit_g_nn_h", 7, ".3f"),
            ("dh/err", "difference_h_sigmas", 7, ".1f"),
            ("r_ns", "g_ns_r", 7, ".3f"), ("h_ns", "g_ns_h", 7, ".3f"),
            ("r_layer", "layer_r", 8, ".3f"), ("h_ex", "layer_h_explicit", 7, ".3f"),
            ("h_im", "layer_h_implicit", 7, ".3f"), ("dh/err", "layer_sigmas", 7, ".1f")])
    else:
        pairs = [p.strip() for p in args.pairs.split(",") if p.strip()]
        require(len(edges) in (1, len(pairs)), "--edge", args.edge,
                f"must be one edge or one per pair ({len(pairs)})")
        per_pair = dict(zip(pairs, edges * len(pairs) if len(edges) == 1 else edges,
                            strict=False))
        res = md_studies.diffusion(phis, pairs, base, out, args.threads, per_pair)
        print_table(res["points"], [("pair", "pair", 18, "s"), ("phi", "phi", 7, ".4f"),
                                    ("D/D0", "D_over_D0", 8, ".4f"),
                                    ("stderr", "D_over_D0_err", 8, ".4f")])
        for name, f in res["fits"].items():
            print(f"{name}: D/D0 = {f['intercept']:.3f} + ({f['slope']:.2f} ± "
                  f"{f['slope_err']:.2f}) phi (Cichocki–Felderhof {f['cichocki_felderhof']})")
    print(f"tables, plots and JSON in {out}/", file=sys.stderr)
    return 0


def _study_rate(args) -> int:
    from nanorheo.studies import suspension

    rates = numbers(args.rates, "--rates")
    require(len(rates) >= 2, "--rates", args.rates, "needs at least 2 shear rates")
    steps = numbers(args.steps, "--steps", int)
    require(len(steps) in (1, len(rates)), "--steps", args.steps,
            f"must be one number or one per rate ({len(rates)})")
    require(min(steps) >= 1000, "--steps", args.steps, "must be >= 1000")
    base = base_config(args.config)
    out = output_dir(args.out or Path("runs") / args.study, "--out")
    res = suspension.viscosity_vs_rate(rates, args.phi, base,
                                       steps[0] if len(steps) == 1 else steps, out, args.threads)
    print_table(res["points"], [("rate", "shear_rate", 9, ".5f"), ("Pe", "peclet", 7, ".3f"),
                                *_ETA_COLUMNS, ("steps", "steps", 8, "d")])
    point_health(res["points"], "shear_rate")
    t = res["shear_thinning"]
    print(f"phi = {res['points'][0]['phi']:.4f}: d(eta/eta_s)/d log10(Pe) = "
          f"{t['slope_per_decade']:.3f} ± {t['slope_per_decade_err']:.3f} (< 0: shear thinning)")
    print(f"tables, plots and JSON in {out}/", file=sys.stderr)
    return 0


def _study_viscosity_k(args) -> int:
    from nanorheo.studies import wavevector_viscosity

    res = wavevector_viscosity.srd_fluid(
        cells=args.cells, density=args.density, lam=args.lam, steps=args.steps,
        angular_momentum=args.angular_momentum, thermostat=args.thermostat, n_max=args.n_max,
        seed=args.seed, threads=args.threads)
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"{'k a0':>7s} {'eta(k)':>9s} {'stderr':>8s}")
    for k, e, s in zip(res["k"], res["eta"], res["eta_err"], strict=True):
        print(f"{k:7.3f} {e:9.4f} {s:8.4f}")
    f = res["small_k_fit"]
    if f is not None:
        print(f"eta(k) = a + b k^2: a = {f['a']:.4f} ± {f['a_err']:.4f} (k -> 0), "
              f"b = {f['b']:.4f} ± {f['b_err']:.4f}, chi2/dof {f['chi2_per_dof']:.2f}")
    print(f"kinetic theory eta = {res['eta_theory']:.4f}  ({res['thermostat']} thermostat, "
          f"{res['steps']} steps, {res['wall_s']:.0f} s)")
    return 0


def _study_pair_squeeze(args) -> int:
    from nanorheo.srd.coupled import VIRTUAL_DENSITY_RATIO
    from nanorheo.studies import pair_squeeze

    gaps = numbers(args.gaps, "--gaps")
    require(len(gaps) == 2, "--gaps", args.gaps, "must be two numbers min,max [a0]")
    res = pair_squeeze.srd_pair(
        speed=args.speed, steps=args.steps, L=args.cells, radius=args.radius,
        gap_range=tuple(gaps), seed=args.seed, threads=args.threads,
        virtual_density_ratio=args.virtual_density_ratio or VIRTUAL_DENSITY_RATIO)
    if args.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"{'gap [a0]':>9s} {'approach':>16s} {'separate':>16s} {'Stokes':>8s} "
          f"{'approach/Stokes':>16s} {'speed/U':>8s}   (F / 6 pi eta R U)")
    for b in res["bins"]:
        print(f"{b['gap']:9.3f} {b['approach']:8.3f} ± {b['approach_err']:5.3f} "
              f"{b['separate']:8.3f} ± {b['separate_err']:5.3f} {b['theory']:8.3f} "
              f"{b['approach'] / b['theory']:9.3f} ± {b['approach_err'] / b['theory']:5.3f} "
              f"{b['approach_speed'] / res['speed']:8.3f}")
    print(f"eta = {res['eta']:.4f} ({res['eta_source']}), Re = {res['reynolds']:.2f}, "
          f"{res['passes']} passes, {res['pushed']} SRD particles pushed out, "
          f"{res['wall_s']:.0f} s")
    return 0
