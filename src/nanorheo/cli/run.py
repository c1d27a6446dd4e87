"""``nanorheo run``: one run from an input, its summary and health."""

from __future__ import annotations

import sys
from pathlib import Path

from nanorheo.cli.common import health_lines
from nanorheo.core.errors import require


def command(args) -> int:
    from nanorheo.io import config as cfg
    from nanorheo.io.md_config import MDConfig
    from nanorheo.run import md as md_run
    from nanorheo.run import srd_shear

    config = cfg.load(args.config) if args.config else cfg.default()
    if args.print_config:
        import tomli_w

        print(tomli_w.dumps(config.model_dump(mode="json", exclude_none=True)), end="")
        return 0
    out = Path(args.out) if args.out else Path("runs") / (
        Path(args.config).stem if args.config else "default")
    progress = False if args.quiet else None
    for name in ("threads", "checkpoint_every", "max_steps"):
        value = getattr(args, name)
        low = 1 if name != "checkpoint_every" else 0
        require(value is None or value >= low, "--" + name.replace("_", "-"), value,
                f"must be an integer >= {low}")
    print(f"nanorheo run: {'built-in default' if not args.config else args.config} -> {out}/",
          file=sys.stderr)
    try:
        engine = md_run if isinstance(config, MDConfig) else srd_shear
        res = engine.run(config, out, threads=args.threads, progress=progress,
                         fresh=args.fresh, checkpoint_every=args.checkpoint_every,
                         max_steps=args.max_steps)
    except KeyboardInterrupt:
        print(f"\ninterrupted: checkpoint and partial results in {out}/ "
              "(run the same command again to resume)", file=sys.stderr)
        return 130
    (md_summary if isinstance(config, MDConfig) else summary)(res)
    return 0


def _line(name: str, q: dict, digits: int = 5) -> str:
    return f"{name} {q['value']:.{digits}g} ± {q['stderr']:.2g} {q['units']}".rstrip()


def md_summary(res: dict) -> None:
    """The MD run's thermodynamics, D, g(r) peaks and health."""
    m = res["measured"]
    print(f"particles {res['particles']}  steps {res['steps']}  wall {res['wall_s']:.1f} s  "
          f"({res['particle_steps_per_s']:.3g} particle-steps/s, {res['threads']} threads)")
    for key in ("temperature", "potential_energy_per_particle", "pressure",
                "viscosity_green_kubo", "diffusion", "diffusion_yeh_hummer",
                "diffusion_over_stokes_einstein", "g_nn_peak_position", "g_nn_peak_height",
                "g_ns_peak_position", "g_ns_peak_height", "g_peak_position", "g_peak_height"):
        if key in m:
            print(_line(key, m[key]))
    if "suspension" in res:
        sus = res["suspension"]
        print(f"phi_v {sus['volume_fraction']:.4f} ({sus['nanoparticles']} nanoparticles, box "
              f"{sus['box_edge']:.4g} sigma); closest pair {sus['closest_pair']:.4g} sigma; "
              f"Stokes–Einstein no-slip D0 {sus['stokes_einstein_no_slip']:.4g} (eta_s "
              f"{sus['solvent_viscosity_reference']})")
    h = res["health"]
    print(f"status {res['status']}; checks cost {100 * h.get('cost_share', 0.0):.2f} % of the "
          "wall time")
    health_lines(h)


def summary(res: dict) -> None:
    m, th = res["measured"], res["theory"]
    print(f"particles {res['particles']}  steps {res['steps']}  wall {res['wall_s']:.1f} s  "
          f"({res['particle_steps_per_s']:.3g} particle-steps/s, {res['threads']} threads)")
    if "viscosity" in m:
        eta = m["viscosity"]
        print(f"viscosity eta = {eta['value']:.5g} ± {eta['stderr']:.2g} {eta['units']}  "
              f"(solvent theory {th['eta']:.5g})")
        if "relative_viscosity" in m:
            rel, sus = m["relative_viscosity"], res["suspension"]
            print(f"relative viscosity eta/eta_s = {rel['value']:.4f} ± {rel['stderr']:.4f} at "
                  f"phi = {sus['phi']:.4f} ({sus['colloids']} colloids); Einstein–Batchelor "
                  f"{sus['einstein_batchelor']:.4f}, Krieger–Dougherty (phi_c 0.58–0.64) "
                  f"{sus['krieger_dougherty_0.64']:.4f}–{sus['krieger_dougherty_0.58']:.4f}")
            if "pair_share" in m:
                pair, share = sus["pair_relative_viscosity"], m["pair_share"]
                print(f"  of which the colloids' pair forces: {pair['value']:.4f} ± "
                      f"{pair['stderr']:.4f} ({100 * share['value']:.1f} ± "
                      f"{100 * share['stderr']:.1f} % of eta)")
        else:
            ratio = m["viscosity_over_theory"]
            print(f"eta / theory = {ratio['value']:.4f} ± {ratio['stderr']:.4f}")
        g = m["shear_rate"]
        print(f"shear rate {g['value']:.4g} ± {g['stderr']:.2g} {g['units']}, "
              f"{m['blocks']} blocks")
    h = res["health"]
    print(f"status {res['status']}; checks cost {100 * h.get('cost_share', 0.0):.2f} % of the "
          "wall time")
    health_lines(h)
