"""Entry point of the LAMMPS worker process (``python -m nanorheo.backends.lammps``, under
``mpiexec`` for more than one rank): the availability probe ``--check``, the pure-SRD run and
the SRD-colloid run ``--colloid``; rank 0 prints the result as one JSON line.
"""

from __future__ import annotations

import argparse
import json

from nanorheo.backends.lammps.colloid import _worker_colloid
from nanorheo.backends.lammps.process import _MODULE, _open_lammps
from nanorheo.backends.lammps.srd import _worker_run, srd_pure_commands


def _worker_check() -> int:
    """Availability probe: SRD package present and a tiny fix srd run works."""
    lmp = _open_lammps(["-log", "none", "-screen", "none", "-nocite"])
    ok = bool(lmp.has_package("SRD")) and bool(lmp.has_style("fix", "srd"))
    if ok:
        lmp.commands_list(srd_pure_commands(2, 5.0, 2, 0.1, seed=1, shift=True, warmup=1))
        ok = int(lmp.get_natoms()) == 40
    info = {"ok": ok, "lammps_version": str(lmp.version())}
    rank = lmp.extract_setting("world_rank")
    lmp.close()
    lmp.finalize()
    if rank == 0:
        print(json.dumps(info), flush=True)
    return 0 if ok else 1


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog=f"python -m {_MODULE}",
        description="Pure-SRD benchmark with LAMMPS fix srd (run under mpiexec for >1 rank).",
    )
    p.add_argument("--check", action="store_true", help="only probe LAMMPS + SRD availability")
    p.add_argument("--cells", type=int, help="SRD cells per box edge (a0 = 1)")
    p.add_argument("--density", type=float, help="mean particles per SRD cell")
    p.add_argument("--steps", type=int, help="timed steps")
    p.add_argument("--lam", type=float, help="mean free path lambda = dt (units of a0)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-shift", action="store_true", help="disable random grid shift")
    p.add_argument("--warmup", type=int, default=20, help="untimed steps before the timed ones")
    p.add_argument("--workdir", default=None, help="LAMMPS log directory (same on all ranks)")
    p.add_argument("--colloid", action="store_true", help="run the SRD + 343-colloid benchmark")
    p.add_argument("--srd-steps", type=int, default=20, help="colloid: timed SRD steps")
    p.add_argument("--warmup-srd-steps", type=int, default=2, help="colloid: untimed SRD steps")
    p.add_argument("--overlap", choices=("yes", "no"), default="yes",
                   help="colloid: fix srd 'overlap' setting")
    return p


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point of the worker process.

    Parameters
    ----------
    argv : list of str, optional
        Arguments (defaults to ``sys.argv[1:]``); see ``--help``.

    Returns
    -------
    int
        Process exit status.
    """
    args = _parser().parse_args(argv)
    if args.check:
        return _worker_check()
    if args.colloid:
        return _worker_colloid(args)
    missing = [k for k in ("cells", "density", "steps", "lam") if getattr(args, k) is None]
    if missing:
        _parser().error("missing required arguments: " + ", ".join("--" + k for k in missing))
    return _worker_run(args)
