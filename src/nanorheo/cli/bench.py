"""``nanorheo bench srd | srd-colloid | md | fem``."""

from __future__ import annotations

import json
import sys

from nanorheo.cli.common import int_list
from nanorheo.core.errors import NanorheoError

#: set in the environment of a benchmark re-launched with its own numba thread pool
_BENCH_CHILD = "NANORHEO_BENCH_CHILD"


def command(args) -> int:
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

    if args.solver == "md":
        from nanorheo.bench import md as bench_md

        res = bench_md.md(args.problem, args.steps, args.threads, args.repeats, args.cells,
                          lammps=not args.no_lammps)
    elif args.solver == "srd-colloid":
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


def _bench_fem(args) -> int:
    from nanorheo.bench import fem as bench_fem

    methods = [m for m in args.methods.split(",") if m]
    for m in methods:
        if m not in ("coupled", "projection"):
            raise NanorheoError(f"--methods = {args.methods!r}: must be among coupled, projection")
    res = bench_fem.fem(args.levels, args.maxh, int_list(args.threads, "--threads"), methods,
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
