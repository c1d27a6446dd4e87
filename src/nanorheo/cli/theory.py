"""``nanorheo theory srd``: SRD transport coefficients."""

from __future__ import annotations

import json


def command(args) -> int:
    from nanorheo.srd import theory

    rule = "lammps" if args.rule == "lammps" else "random-axis"
    t = theory.transport(args.M, args.dt, alpha=args.alpha, rule=rule, a0=args.a0, kT=args.kT,
                         mass=args.mass, angular_momentum=args.angular_momentum)
    if args.json:
        print(json.dumps(t.to_dict(), indent=2))
        return 0
    rows = [("rule", t.rule + (" + angular momentum (SRD+a)" if t.angular_momentum else "")),
            ("M", t.M), ("alpha [deg]", t.alpha), ("dt", t.dt),
            ("mean free path / a0", t.mean_free_path), ("nu_kin", t.nu_kin),
            ("nu_col", t.nu_col), ("nu", t.nu), ("eta_kin", t.eta_kin), ("eta_col", t.eta_col),
            ("eta", t.eta), ("D (self-diffusion)", t.D), ("Schmidt number", t.Sc),
            ("mass density", t.density), ("sound speed", t.sound_speed)]
    for name, value in rows:
        print(f"{name:22s} {value:.6g}" if isinstance(value, float) else f"{name:22s} {value}")
    return 0
