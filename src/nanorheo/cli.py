"""Command line: ``nanorheo run | theory | design | bench | validate | study``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from nanorheo.core.errors import NanorheoError, SimulationError, require
from nanorheo.io.paths import describe, input_dir, input_file, output_dir

#: exit codes: bad input, path or machine fault (one-line error); a run stopped by its
#: health checks or another physical inconsistency (its last checkpoint kept)
EXIT_INPUT, EXIT_STOPPED = 2, 3


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="nanorheo", description=__doc__)
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command")

    r = sub.add_parser("run", help="run a simulation from a TOML file (or the built-in default)")
    r.add_argument("config", nargs="?", help="TOML input; omitted: the built-in default")
    r.add_argument("--out", default=None, help="output directory (default: runs/<config name>)")
    r.add_argument("--threads", type=int, default=None, help="numba threads")
    r.add_argument("--quiet", action="store_true", help="no progress bar, summary only")
    r.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                   help="write a checkpoint every N steps (overrides run.checkpoint_every)")
    r.add_argument("--fresh", action="store_true",
                   help="ignore an existing checkpoint in --out and start again")
    r.add_argument("--print-config", action="store_true",
                   help="print the full validated input as TOML and exit")
    r.add_argument("--max-steps", type=int, default=None, metavar="N",
                   help="stop after N steps (a quick look; status 'partial', the same command "
                        "again continues)")

    t = sub.add_parser("theory", help="transport theory")
    tsub = t.add_subparsers(dest="solver", required=True)
    ts = tsub.add_parser("srd", help="SRD transport coefficients (3D, random grid shift)")
    ts.add_argument("--M", type=float, default=5.0, help="mean particles per cell")
    ts.add_argument("--alpha", type=float, default=90.0, help="rotation angle [degrees]")
    ts.add_argument("--dt", type=float, default=0.1, help="collision time step [tau]")
    ts.add_argument("--rule", choices=["srd", "random-axis", "lammps"], default="srd",
                    help="srd/random-axis: angle alpha about a random axis; lammps: fix srd")
    ts.add_argument("--kT", type=float, default=1.0)
    ts.add_argument("--mass", type=float, default=1.0)
    ts.add_argument("--a0", type=float, default=1.0)
    ts.add_argument("--angular-momentum", action="store_true",
                    help="the angular-momentum-conserving collision SRD+a (Monte Carlo averages)")
    ts.add_argument("--json", action="store_true")

    b = sub.add_parser("bench", help="throughput benchmarks (JSON), LAMMPS side by side")
    bsub = b.add_subparsers(dest="solver", required=True)
    bs = bsub.add_parser("srd", help="pure SRD fluid in a cubic box")
    bs.add_argument("--cells", type=int, default=40, help="cells per box edge")
    bs.add_argument("--density", type=float, default=5.0, help="particles per cell M")
    bs.add_argument("--steps", type=int, default=200)
    bs.add_argument("--lam", type=float, default=0.1, help="mean free path / a0")
    bs.add_argument("--threads", type=int, default=None)
    bs.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    bs.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS run")
    bs.add_argument("--json", action="store_true")
    bc = bsub.add_parser("srd-colloid", help="343 colloids in SRD (the report's metric)")
    bc.add_argument("--srd-steps", type=int, default=20)
    bc.add_argument("--threads", type=int, default=None)
    bc.add_argument("--repeats", type=int, default=3)
    bc.add_argument("--no-lammps", action="store_true")
    bc.add_argument("--no-virtual", action="store_true",
                    help="no virtual particles in colloid-cut cells (as LAMMPS fix srd)")
    bc.add_argument("--json", action="store_true")

    bf = bsub.add_parser("fem", help="FEM drag cell c = 0.125: unknowns, memory, time")
    bf.add_argument("--levels", type=int, default=3, help="uniform refinement levels")
    bf.add_argument("--maxh", type=float, default=0.2, help="mesh size of level 0")
    bf.add_argument("--threads", default="1,2", help="comma-separated thread counts")
    bf.add_argument("--methods", default="coupled,projection",
                    help="comma-separated: coupled, projection")
    bf.add_argument("--velocity-solver", dest="velocity_solver", default="amg",
                    choices=["amg", "cholesky"])
    bf.add_argument("--json", action="store_true")

    d = sub.add_parser("design", help="map a real suspension onto solver parameters")
    dsub = d.add_subparsers(dest="solver", required=True)
    ds = dsub.add_parser("srd", help="SRD parameters by the report's rules (a0 = R/2, ...)")
    ds.add_argument("config", nargs="?", help="TOML file with a [suspension] table")
    ds.add_argument("--radius", help="colloid radius, e.g. 195nm")
    ds.add_argument("--diameter", help="colloid diameter, e.g. 390nm")
    ds.add_argument("--solvent", help="tabulated solvent (water)")
    ds.add_argument("--temperature", help="e.g. 298K")
    ds.add_argument("--phi", type=float, help="volume fraction")
    ds.add_argument("--zeta", help="surface (zeta) potential, e.g. 33mV")
    ds.add_argument("--debye-length", dest="debye_length", help="e.g. 4.4nm")
    ds.add_argument("--hamaker", help="Hamaker constant, e.g. 1e-20J")
    ds.add_argument("--solvent-viscosity", dest="solvent_viscosity", help="e.g. 0.89mPa*s")
    ds.add_argument("--solvent-density", dest="solvent_density", help="e.g. 997kg/m^3")
    ds.add_argument("--shear-rate", dest="shear_rates", type=float, nargs="+",
                    help="shear rates [1/s]")
    ds.add_argument("--M", type=float, default=5.0, help="SRD particles per cell (3..6)")
    ds.add_argument("--lambda", dest="mean_free_path", type=float, default=0.6,
                    help="mean free path / a0 (report: 0.6)")
    ds.add_argument("--rule", choices=["srd", "random-axis", "lammps"], default="srd")
    ds.add_argument("--slip", action="store_true", help="match slip Stokes-Einstein (4 pi)")
    ds.add_argument("--resolution", type=float, default=2.0,
                    help="colloid radius in cells, R/a0 (report: 2; 3 gives eta(phi) the "
                         "Krieger–Dougherty form at 11x the work per physical time)")
    ds.add_argument("--json", action="store_true")

    st = sub.add_parser("study", help="studies over a parameter (tables, plots, JSON)")
    stsub = st.add_subparsers(dest="study", required=True)
    for name, what, steps in (("viscosity-phi", "relative viscosity eta/eta_s", 120000),
                              ("diffusion-phi", "colloid self-diffusion D/D0", 50000)):
        sp = stsub.add_parser(name, help=f"{what} versus volume fraction")
        sp.add_argument("config", nargs="?",
                        help="base TOML (box, colloids, run); default: the built-in default")
        sp.add_argument("--phi", default="0.05,0.1,0.15,0.2,0.25,0.3" +
                        (",0.35" if name == "viscosity-phi" else ""),
                        help="comma-separated volume fractions")
        sp.add_argument("--steps", type=int, default=steps,
                        help="production steps per volume fraction")
        sp.add_argument("--out", default=None, help=f"output directory (default: runs/{name})")
        sp.add_argument("--threads", type=int, default=None)
        if name == "diffusion-phi":
            sp.add_argument("--window", default="10,50",
                            help="MSD fit window t_min,t_max [tau] (default 10,50: short "
                                 "time; several R^2/D0, e.g. 400,1200: long time)")
            sp.add_argument("--blocks", type=int, default=10, help="MSD blocks per run")
            sp.add_argument("--steps-dilute", dest="steps_dilute", type=int, default=None,
                            help="steps of the one-colloid D0 run (default 4 x --steps)")
            sp.add_argument("--refit", default=None, metavar="DIR",
                            help="no new run: fit the trajectories saved in DIR by an earlier "
                                 "run over --window (written to DIR/window_<t_min>-<t_max>)")

    vr = stsub.add_parser("viscosity-rate", help="relative viscosity eta/eta_s versus shear "
                                                 "rate (Lees-Edwards, Peclet number)")
    vr.add_argument("config", nargs="?",
                    help="base TOML (box, colloids, run); default: the built-in default")
    vr.add_argument("--phi", type=float, default=0.3, help="volume fraction")
    vr.add_argument("--rates", default="0.00225,0.0045,0.009,0.018",
                    help="comma-separated imposed shear rates [1/tau]")
    vr.add_argument("--steps", default="60000",
                    help="production steps: one number, or comma-separated, one per rate (the "
                         "error of eta grows as 1/rate; equal errors take steps ~ 1/rate^2)")
    vr.add_argument("--out", default=None, help="output directory (default: "
                                                "runs/viscosity-rate)")
    vr.add_argument("--threads", type=int, default=None)

    da = stsub.add_parser("drag-array", help="FEM drag K on a simple cubic array versus c "
                                             "(Zick & Homsy), and its mesh convergence")
    da.add_argument("--c", default=",".join(str(c) for c in (0.01, 0.027, 0.064, 0.125, 0.216,
                                                             0.343, 0.45)),
                    help="comma-separated volume fractions")
    da.add_argument("--maxh", type=float, default=0.07, help="mesh size (cell edges)")
    da.add_argument("--method", choices=["coupled", "projection"], default="coupled")
    da.add_argument("--convergence-levels", dest="levels", type=int, default=0,
                    help="also the refinement study at c = 0.27 with this many levels (>= 3)")
    da.add_argument("--convergence-cell", dest="conv_cell", choices=["periodic", "octant"],
                    default="periodic",
                    help="refinement study on the whole cell or its symmetry-plane octant")
    da.add_argument("--element", choices=["taylor-hood", "mini"], default="taylor-hood",
                    help="velocity/pressure pair: Taylor-Hood P2/P1 or MINI P1+bubble/P1")
    da.add_argument("--out", default=None, help="output directory (default: runs/drag-array)")
    da.add_argument("--threads", type=int, default=None)
    sd = stsub.add_parser("sphere-drag", help="FEM drag on an isolated sphere, Re = 1 ... 100 "
                                              "(steady Navier-Stokes), against correlations")
    sd.add_argument("--re", default="1,10,100", help="comma-separated Reynolds numbers (<= 200)")
    sd.add_argument("--half-width", dest="half_width", type=float, default=32.0,
                    help="box half-width in sphere diameters")
    sd.add_argument("--sphere-maxh", dest="sphere_maxh", type=float, default=0.1,
                    help="mesh size on the sphere (diameters)")
    sd.add_argument("--wake-maxh", dest="wake_maxh", type=float, default=0.4,
                    help="mesh size in the near wake (diameters)")
    sd.add_argument("--out", default=None, help="output directory (default: runs/sphere-drag)")
    sd.add_argument("--threads", type=int, default=None)
    ps = stsub.add_parser("pair-shear", help="FEM two free spheres passing in shear flow, "
                                             "re-meshed each step (Stokes reversibility)")
    ps.add_argument("--offset", type=float, default=2.0,
                    help="initial gradient-direction offset (sphere radii)")
    ps.add_argument("--separation", type=float, default=6.0,
                    help="initial and final flow-direction separation (sphere radii)")
    ps.add_argument("--dt", type=float, default=0.5, help="time step (1 / shear rate)")
    ps.add_argument("--out", default=None, help="output directory (default: runs/pair-shear)")
    ps.add_argument("--threads", type=int, default=None)
    po = stsub.add_parser("poiseuille", help="FEM plane Poiseuille flow: exactness and "
                                             "time-step independence")
    po.add_argument("--maxh", type=float, default=0.3)
    po.add_argument("--threads", type=int, default=None)

    vk = stsub.add_parser("viscosity-k", help="eta(k) of an SRD fluid at rest (transverse "
                                              "current autocorrelation), against theory")
    vk.add_argument("--cells", type=int, default=32, help="cubic box edge [a0]")
    vk.add_argument("--density", type=float, default=5.0, help="M, particles per cell")
    vk.add_argument("--lam", type=float, default=0.1, help="mean free path [a0]")
    vk.add_argument("--steps", type=int, default=40000, help="recorded steps (one per step)")
    vk.add_argument("--angular-momentum", dest="angular_momentum", action="store_true",
                    help="SRD+a collision (thermostat mbs unless --thermostat)")
    vk.add_argument("--thermostat", default=None, choices=["none", "mbs", "rescale"])
    vk.add_argument("--n-max", dest="n_max", type=int, default=8,
                    help="wavevectors k = 2 pi n / L, n = 1..n_max")
    vk.add_argument("--seed", type=int, default=1)
    vk.add_argument("--threads", type=int, default=None)
    vk.add_argument("--json", action="store_true")

    sq = stsub.add_parser("pair-squeeze", help="two colloids driven together and apart in SRD: "
                                               "force versus gap against Stokes' resistance")
    sq.add_argument("--steps", type=int, default=200000, help="SRD steps")
    sq.add_argument("--speed", type=float, default=0.05, help="each colloid's speed [a0/tau]")
    sq.add_argument("--radius", type=float, default=2.0, help="colloid radius [a0]")
    sq.add_argument("--cells", type=int, default=16, help="box L [a0]; the box is 1.5L x L x L")
    sq.add_argument("--gaps", default="0.1,5", help="turning gaps min,max [a0]")
    sq.add_argument("--virtual-density-ratio", dest="virtual_density_ratio", type=float,
                    default=None, help="virtual particles / M in cut cells (default 3)")
    sq.add_argument("--seed", type=int, default=1)
    sq.add_argument("--threads", type=int, default=None)
    sq.add_argument("--json", action="store_true")

    v = sub.add_parser("validate", help="physics validation suites")
    vsub = v.add_subparsers(dest="solver", required=True)
    vs = vsub.add_parser("srd", help="SRD: conservation, Maxwell-Boltzmann, viscosity, ...")
    vs.add_argument("--threads", type=int, default=None)
    vs.add_argument("--only", default=None, help="comma-separated check names")
    vs.add_argument("--json", action="store_true")
    vf = vsub.add_parser("fem", help="FEM: Poiseuille, Zick & Homsy drag, projection, torque")
    vf.add_argument("--threads", type=int, default=None)
    vf.add_argument("--only", default=None, help="comma-separated check names")
    vf.add_argument("--json", action="store_true")
    vc = vsub.add_parser("srd-colloid", help="SRD-colloid: conservation, diffusion, drag, ...")
    vc.add_argument("--threads", type=int, default=None)
    vc.add_argument("--only", default=None, help="comma-separated check names")
    vc.add_argument("--long", action="store_true",
                    help="also the volume-fraction studies (D(phi), eta(phi); hours)")
    vc.add_argument("--json", action="store_true")
    return p


def _cmd_run(args) -> int:
    from nanorheo.io import config as cfg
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
        res = srd_shear.run(config, out, threads=args.threads, progress=progress,
                            fresh=args.fresh, checkpoint_every=args.checkpoint_every,
                            max_steps=args.max_steps)
    except KeyboardInterrupt:
        print(f"\ninterrupted: checkpoint and partial results in {out}/ "
              "(run the same command again to resume)", file=sys.stderr)
        return 130
    _summary(res)
    return 0


def _summary(res: dict) -> None:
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
    _health_lines(h)


def _cmd_theory(args) -> int:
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


#: set in the environment of a benchmark re-launched with its own numba thread pool
_BENCH_CHILD = "NANORHEO_BENCH_CHILD"


def _cmd_bench(args) -> int:
    import os
    import subprocess

    import numba

    if args.solver == "fem":  # NGSolve's pool; each case runs in its own process
        return _bench_fem(args)
    if (args.threads is not None and numba.config.NUMBA_NUM_THREADS != args.threads
            and os.environ.get(_BENCH_CHILD) != "1"):
        # numba's idle pool threads spin; a pool larger than --threads would take a core (or
        # a hyperthread) from the measured threads, so the benchmark runs in a process whose
        # pool is exactly --threads
        env = {**os.environ, "NUMBA_NUM_THREADS": str(args.threads), _BENCH_CHILD: "1"}
        return subprocess.call([sys.executable, "-m", "nanorheo.cli", *args.argv], env=env)
    from nanorheo.bench import srd as bench

    if args.solver == "srd-colloid":
        res = bench.srd_colloid(args.srd_steps, args.threads, args.repeats,
                                lammps=not args.no_lammps, virtual=not args.no_virtual)
    else:
        res = bench.srd(args.cells, args.density, args.steps, args.lam, args.threads,
                        args.repeats, lammps=not args.no_lammps)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for k, v in res.items():
            print(f"{k:28s} {v}")
    return 0


def _numbers(text: str, field: str, kind=float) -> list:
    """Comma-separated numbers of a CLI option, or a one-line error naming it."""
    try:
        return [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise NanorheoError(f"{field} = {text!r}: must be comma-separated "
                            f"{'integers' if kind is int else 'numbers'}") from None


def _int_list(text: str, field: str) -> list[int]:
    values = _numbers(text, field, int)
    if not values or min(values) < 1:
        raise NanorheoError(f"{field} = {text!r}: must be positive integers")
    return values


def _bench_fem(args) -> int:
    from nanorheo.bench import fem as bench_fem

    methods = [m for m in args.methods.split(",") if m]
    for m in methods:
        if m not in ("coupled", "projection"):
            raise NanorheoError(f"--methods = {args.methods!r}: must be among coupled, projection")
    res = bench_fem.fem(args.levels, args.maxh, _int_list(args.threads, "--threads"), methods,
                        args.velocity_solver,
                        echo=(lambda line: print(line, file=sys.stderr)) if args.json else print)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        for s in res["summary"]:
            first = s["first_within_1pct"]
            growth = ", ".join(f"{g:.2f}" for g in s["time_per_unknown_growth_per_doubling"])
            print(f"{s['method']:10s} {s['threads']} thread(s): time/unknown growth per "
                  f"doubling [{growth}]; first within 1 %: "
                  + (f"{first['unknowns']} unknowns in {first['wall_s']:.1f} s" if first
                     else "none"))
    return 0


def _cmd_design(args) -> int:
    import tomllib

    from nanorheo.design import report
    from nanorheo.design.physical import QUANTITIES, parse_suspension
    from nanorheo.design.srd import design

    table: dict = {}
    if args.config:
        path = input_file(args.config, "config")
        try:
            table = tomllib.loads(path.read_bytes().decode("utf-8")).get("suspension", {})
        except UnicodeDecodeError as err:
            raise NanorheoError(f"config = {args.config!r}: is not UTF-8 text "
                                f"({err.reason})") from None
        except tomllib.TOMLDecodeError as err:
            raise NanorheoError(f"config = {args.config!r}: malformed TOML: {err}") from None
        if not isinstance(table, dict):
            raise NanorheoError(f"config = {args.config!r}: [suspension] must be a table")
        table = dict(table)
    for key in (*QUANTITIES, "solvent", "phi", "shear_rates"):
        value = getattr(args, key, None)
        if value is not None:
            table[key] = value
    if "radius" in table and "diameter" in table and args.radius:
        table.pop("diameter")
    shear_rates = table.pop("shear_rates", ())
    sus = parse_suspension(table)
    d = design(sus, M=args.M, mean_free_path=args.mean_free_path,
               rule="lammps" if args.rule == "lammps" else "random-axis",
               no_slip=not args.slip, shear_rates=shear_rates, resolution=args.resolution)
    if args.json:
        print(json.dumps(d.to_dict(), indent=2))
    else:
        print(report.srd_text(d))
    return 0


def _cmd_validate(args) -> int:
    from nanorheo.validate import srd as validate_srd
    from nanorheo.validate import srd_colloid as validate_srd_colloid

    only = args.only.split(",") if args.only else None
    echo = None if args.json else print
    if args.solver == "fem":
        from nanorheo.validate import fem as validate_fem

        checks = validate_fem.run_all(threads=args.threads, only=only, echo=echo)
    elif args.solver == "srd-colloid":
        checks = validate_srd_colloid.run_all(threads=args.threads, only=only, long=args.long,
                                              echo=echo)
    else:
        checks = validate_srd.run_all(threads=args.threads, only=only, echo=echo)
    if args.json:
        print(json.dumps([c.to_dict() for c in checks], indent=2))
    failed = [c for c in checks if not c.passed]
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed", file=sys.stderr)
    return 1 if failed else 0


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
        _health_lines(res["health"])
        print(f"trajectory table, plot and JSON in {out}/", file=sys.stderr)
        return 0
    if args.study == "sphere-drag":
        reynolds = _numbers(args.re, "--re")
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
    fractions = _numbers(args.c, "--c")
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


def _base_config(path: str | None) -> dict | None:
    """A study's base TOML as a config dict, or None (the study's built-in default)."""
    from nanorheo.io import config as cfg

    return cfg.load(path).model_dump(mode="json", exclude_none=True) if path else None


def _study_rate(args) -> int:
    from nanorheo.studies import suspension

    rates = _numbers(args.rates, "--rates")
    require(len(rates) >= 2, "--rates", args.rates, "needs at least 2 shear rates")
    steps = _numbers(args.steps, "--steps", int)
    require(len(steps) in (1, len(rates)), "--steps", args.steps,
            f"must be one number or one per rate ({len(rates)})")
    require(min(steps) >= 1000, "--steps", args.steps, "must be >= 1000")
    base = _base_config(args.config)
    out = output_dir(args.out or Path("runs") / args.study, "--out")
    res = suspension.viscosity_vs_rate(rates, args.phi, base,
                                       steps[0] if len(steps) == 1 else steps, out, args.threads)
    print(f"{'rate':>9s} {'Pe':>7s} {'eta/eta_s':>10s} {'stderr':>8s} {'pair':>8s} "
          f"{'stderr':>8s} {'steps':>8s}")
    for r in res["points"]:
        print(f"{r['shear_rate']:9.5f} {r['peclet']:7.3f} {r['eta_r']:10.4f} "
              f"{r['eta_r_err']:8.4f} {r['eta_r_pair']:8.4f} {r['eta_r_pair_err']:8.4f} "
              f"{r['steps']:8d}")
    _point_health(res["points"], "shear_rate")
    t = res["shear_thinning"]
    print(f"phi = {res['points'][0]['phi']:.4f}: d(eta/eta_s)/d log10(Pe) = "
          f"{t['slope_per_decade']:.3f} ± {t['slope_per_decade_err']:.3f} (< 0: shear thinning)")
    print(f"tables, plots and JSON in {out}/", file=sys.stderr)
    return 0


def _health_lines(health: dict) -> None:
    """The health status and one line per check that is not ok."""
    from nanorheo.health import warning_line

    print(f"health {health['status']}: {len(health['checks'])} checks (docs/health.md)")
    for c in health["checks"]:
        if c["status"] != "ok":
            print(warning_line(c))


def _point_health(points: list[dict], key: str) -> None:
    """One WARNING line per study point whose run's health is not ok."""
    for p in points:
        for line in p.get("health_warnings", []):
            print(f"{key} {p[key]:.4g}: {line}")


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

    gaps = _numbers(args.gaps, "--gaps")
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


def _cmd_study(args) -> int:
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

    phis = _numbers(args.phi, "--phi")
    require(len(phis) >= 2, "--phi", args.phi, "needs at least 2 volume fractions")
    require(args.steps >= 1000, "--steps", args.steps, "must be >= 1000")
    base = _base_config(args.config)
    default = cfg.DEFAULT if args.study == "viscosity-phi" else suspension.DIFFUSION_BASE
    for phi in phis:  # validate every point before the first long run
        suspension.config_at(base or default, phi)
    if not getattr(args, "refit", None):
        out = output_dir(args.out or Path("runs") / args.study, "--out")
    if args.study == "viscosity-phi":
        res = suspension.viscosity_vs_phi(phis, base, args.steps, out, args.threads)
        print(f"{'phi':>7s} {'eta/eta_s':>10s} {'stderr':>8s} {'pair':>8s} {'stderr':>8s} "
              f"{'E-B':>7s}")
        for r in res["points"]:
            print(f"{r['phi']:7.4f} {r['eta_r']:10.4f} {r['eta_r_err']:8.4f} "
                  f"{r['eta_r_pair']:8.4f} {r['eta_r_pair_err']:8.4f} "
                  f"{r['einstein_batchelor']:7.4f}")
        _point_health(res["points"], "phi")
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


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    if args.version:
        from nanorheo import __version__

        print(__version__)
        return 0
    commands = {"run": _cmd_run, "theory": _cmd_theory, "bench": _cmd_bench,
                "design": _cmd_design, "validate": _cmd_validate, "study": _cmd_study}
    if args.command is None:
        _parser().print_help()
        return 2
    try:
        return commands[args.command](args)
    except SimulationError as err:  # the run left its physical state: its results are not
        print(f"nanorheo: stopped: {err}", file=sys.stderr)  # to be trusted
        return EXIT_STOPPED
    except NanorheoError as err:
        print(f"nanorheo: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as err:  # a fault of the machine during the run: disk full, lost mount
        where = f"{err.filename}: " if err.filename else ""
        print(f"nanorheo: error: {where}{describe(err)} (files are written atomically: the "
              "last checkpoint and results are intact)", file=sys.stderr)
        return EXIT_INPUT


if __name__ == "__main__":
    sys.exit(main())
