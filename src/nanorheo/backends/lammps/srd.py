"""The pure-SRD fluid benchmark run by LAMMPS ``fix srd``: input commands, log parsing, the
worker-side run and the driver :func:`run_srd_pure`.

Pure SRD problem definition (LAMMPS ``units lj``; all quantities reduced by the SRD
cell size ``a0``, the particle mass ``m`` and the thermal energy ``kT``):

* cubic, fully periodic box of ``cells**3`` SRD cells of edge ``a0 = 1``
  (box length ``L = cells``);
* ``N = round(density * cells**3)`` point particles of mass ``m = 1``, placed
  uniformly at random (``create_atoms ... random``);
* Maxwell-Boltzmann velocities at ``kT = 1`` with zero total momentum
  (``velocity ... dist gaussian mom yes``; LAMMPS scales them so that the
  instantaneous temperature with ``3N - 3`` degrees of freedom is exactly 1);
* time step ``dt = lam`` so that the mean free path
  ``lambda = dt * sqrt(kT/m) = lam`` (in units of ``a0``);
* one SRD collision (rotation) per step (``fix srd`` with ``N = 1``), random
  grid shift on (``shift yes``) unless disabled, no thermostat
  (``tstat no``) and no velocity capping during rotations (``rescale no``);
* no pair interactions at all: there is no ``pair_style``, hence no neighbour
  lists and a zero communication cut-off (no ghost atoms); ``fix srd`` both
  streams and collides the particles, so no time-integration fix is defined.

Notes on LAMMPS behaviour that matter for cross-checks
------------------------------------------------------
* The rotation is by 90 degrees about one of the six signed Cartesian axes
  (+-x, +-y, +-z), chosen uniformly per cell.
* ``fix srd`` clips any initial speed above ``vmax = 4 * lambda / dt`` (i.e.
  ``4 sqrt(kT/m)``) to ``vmax`` in its ``init()`` even with ``rescale no``;
  this affects ~0.1 % of the particles once per ``run`` command and is
  reported as ``initial_rescaled``.
* The first step of every ``run`` performs streaming only (the rotation of a
  step is scheduled by the previous step).  The benchmark therefore uses a
  single ``run warmup+steps`` and times the window ``(warmup, warmup+steps]``
  with LAMMPS's own wall-clock timer, so every timed step streams *and*
  collides when ``warmup >= 1``.
"""

from __future__ import annotations

import argparse
import json
import random
import re
import time

from nanorheo.backends.lammps.process import _SEED_MAX, _benchmark, _lammps_worker

#: Interval (in steps) of LAMMPS's spatial re-sorting of atoms in memory.  Sorting
#: by SRD cell keeps the per-cell linked lists of ``fix srd`` cache friendly; 50
#: was the fastest of 10/20/50/100/1000/never on a 40^3 x 5 system.
SORT_EVERY = 50
#: Bin size (in units of ``a0``) used for the spatial sort.
SORT_BINSIZE = 1.0

_MIN_LAMBDA_NO_SHIFT = 0.6  # fix srd refuses lambda < 0.6 a0 without grid shifting


def _derived_seeds(seed: int) -> dict[str, int]:
    """Independent positive LAMMPS seeds (positions, velocities, rotation, shift)."""
    rng = random.Random(int(seed))
    return {k: rng.randint(1, _SEED_MAX) for k in ("create", "velocity", "srd", "shift")}


def srd_pure_commands(
    cells: int,
    density: float,
    steps: int,
    lam: float,
    seed: int = 1,
    shift: bool = True,
    warmup: int = 20,
) -> list[str]:
    """LAMMPS input commands for the pure-SRD benchmark.

    Parameters
    ----------
    cells : int
        SRD cells per box edge; the box is ``cells`` a0 long in x, y and z.
    density : float
        Mean number of particles per SRD cell, ``M``.
    steps : int
        Number of timed steps.
    lam : float
        Mean free path ``lambda`` in units of ``a0``; with ``kT = m = 1`` it is
        also the time step in units of ``a0 sqrt(m/kT)``.
    seed : int, optional
        Master seed from which the LAMMPS seeds are derived.
    shift : bool, optional
        Random grid shift before every collision (``shift yes``).
    warmup : int, optional
        Untimed steps executed before the timed window in the same ``run``.

    Returns
    -------
    list of str
        Commands to pass to ``lammps.commands_list``.  Thermodynamic output
        (``step cpu temp``) is printed at steps 0, ``warmup`` and
        ``warmup + steps`` only.
    """
    n = int(round(density * cells**3))
    s = _derived_seeds(seed)
    w, total = int(warmup), int(warmup) + int(steps)
    L = float(cells)
    shift_kw = f"shift yes {s['shift']}" if shift else "shift no 1"
    return [
        "units lj",
        "dimension 3",
        "boundary p p p",
        "atom_style atomic",
        f"atom_modify sort {SORT_EVERY} {SORT_BINSIZE!r}",
        f"region box block 0 {L!r} 0 {L!r} 0 {L!r}",
        "create_box 1 box",
        f"create_atoms 1 random {n} {s['create']} NULL",
        "mass 1 1.0",
        f"velocity all create 1.0 {s['velocity']} dist gaussian mom yes rot no loop geom",
        # no pair style -> no neighbour lists, zero ghost cut-off; fix srd forces a
        # reneighbour (atom migration + PBC wrap) every SRD step anyway
        "neighbor 0.3 bin",
        "neigh_modify delay 0 every 1 check no",
        f"timestep {float(lam)!r}",
        # N=1: collide every step; groupbig NULL: pure SRD; Tsrd=1; hgrid=a0=1
        f"fix srd all srd 1 NULL 1.0 1.0 {s['srd']} {shift_kw} tstat no rescale no",
        f'variable nrh_next equal "(step<{w})*{w}+(step>={w})*(step<{total})*{total}'
        f'+(step>={total})*(step+1000000000)"',
        "thermo_style custom step cpu temp",
        "thermo_modify norm no format float %.15g",
        "thermo v_nrh_next",
        f"run {total}",
    ]


_FLOAT = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?"


def _parse_log(text: str) -> dict:
    """Extract thermo rows and SRD/loop diagnostics from a LAMMPS log."""
    out: dict = {"thermo": {}}
    m = re.search(r"^LAMMPS \((.+)\)\s*$", text, re.M)
    if m:
        out["version"] = m.group(1)
    m = re.search(rf"Loop time of ({_FLOAT}) on (\d+) procs for (\d+) steps with (\d+) atoms", text)
    if m:
        out["loop_time_s"] = float(m.group(1))
        out["loop_procs"] = int(m.group(2))
        out["loop_steps"] = int(m.group(3))
        out["atoms"] = int(m.group(4))
    for key, pat in (
        ("srd_viscosity_estimate", rf"SRD viscosity = ({_FLOAT})"),
        ("srd_per_cell", rf"SRD per actual grid cell = ({_FLOAT})"),
        ("srd_lambda", rf"SRD temperature & lamda = {_FLOAT} ({_FLOAT})"),
    ):
        m = re.search(pat, text)
        if m:
            out[key] = float(m.group(1))
    m = re.search(r"# of rescaled SRD velocities = (\d+)", text)
    if m:
        out["initial_rescaled"] = int(m.group(1))
    in_table = False
    for line in text.splitlines():
        tok = line.split()
        if tok[:2] == ["Step", "CPU"]:
            in_table = True
            continue
        if in_table:
            if len(tok) == 3 and tok[0].isdigit():
                out["thermo"][int(tok[0])] = (float(tok[1]), float(tok[2]))
            else:
                in_table = False
    return out


def _worker_run(args: argparse.Namespace) -> int:
    """Build and run the benchmark; rank 0 prints one JSON line."""
    cmds = srd_pure_commands(
        args.cells, args.density, args.steps, args.lam, args.seed, not args.no_shift,
        args.warmup
    )

    def run(lmp) -> dict:
        t0 = time.perf_counter()
        lmp.commands_list(cmds)
        return {"run_wall": time.perf_counter() - t0, "natoms": int(lmp.get_natoms())}

    rank, size, text, ex = _lammps_worker(args, run)
    if rank != 0:
        return 0
    natoms, run_wall, version_int = ex["natoms"], ex["run_wall"], ex["version_int"]
    info = _parse_log(text)
    w, total = args.warmup, args.warmup + args.steps
    th = info["thermo"]
    if w not in th or total not in th:
        raise RuntimeError(f"thermo rows for steps {w} and {total} missing in LAMMPS log")
    wall = th[total][0] - th[w][0]
    result = {
        "particles": natoms,
        "steps": args.steps,
        "wall_s": wall,
        "particle_steps_per_s": natoms * args.steps / wall if wall > 0 else float("inf"),
        "ranks": size,
        "lammps_version": info.get("version", str(version_int)),
        "cells": args.cells,
        "density": args.density,
        "lam": args.lam,
        "shift": not args.no_shift,
        "seed": args.seed,
        "warmup": w,
        "timer": "LAMMPS Timer::TOTAL wall clock (thermo 'cpu', rank 0), warmup..warmup+steps",
        "loop_time_s": info.get("loop_time_s"),
        "run_wall_s": run_wall,
        "temperature_start": th[w][1],
        "temperature_end": th[total][1],
        "initial_rescaled": info.get("initial_rescaled"),
        "srd_viscosity_estimate": info.get("srd_viscosity_estimate"),
        "srd_per_cell": info.get("srd_per_cell"),
        "srd_lambda": info.get("srd_lambda"),
    }
    print(json.dumps(result), flush=True)
    return 0


def run_srd_pure(
    cells: int,
    density: float,
    steps: int,
    lam: float,
    ranks: int = 1,
    seed: int = 1,
    shift: bool = True,
    warmup: int = 20,
    timeout: float = 1800,
) -> dict:
    """Benchmark a pure SRD fluid with LAMMPS ``fix srd``.

    Runs ``[mpiexec -n ranks -bind-to core] python -m nanorheo.backends.lammps
    ...`` in a fresh process group with one OpenMP thread per rank, performs
    ``warmup`` untimed steps followed by ``steps`` timed steps in a single
    LAMMPS ``run``, and returns the JSON record printed by rank 0.

    Parameters
    ----------
    cells : int
        SRD cells per box edge (box length ``cells * a0`` with ``a0 = 1``).
    density : float
        Mean particles per cell ``M``; ``N = round(M * cells**3)``.
    steps : int
        Timed steps (each = one streaming + one collision step).
    lam : float
        Mean free path in units of ``a0``; equals the time step in units of
        ``a0 sqrt(m/kT)`` because ``kT = m = 1``.
    ranks : int, optional
        Number of MPI ranks (one core each).
    seed : int, optional
        Master seed for positions, velocities, rotations and shifts.
    shift : bool, optional
        Random grid shift before each collision.  LAMMPS requires it when
        ``lam < 0.6``.
    warmup : int, optional
        Untimed steps before the timed window (>= 1 guarantees that every timed
        step includes a collision).
    timeout : float, optional
        Wall-clock limit for the whole subprocess in seconds.

    Returns
    -------
    dict
        At least ``particles``, ``steps``, ``wall_s`` (seconds for the timed
        steps, LAMMPS wall-clock timer on rank 0), ``particle_steps_per_s``,
        ``ranks`` and ``lammps_version``; additionally diagnostics such as
        ``loop_time_s`` (whole run), ``temperature_start``/``temperature_end``
        (kT units, 3N-3 degrees of freedom), ``initial_rescaled``,
        ``srd_viscosity_estimate`` (LAMMPS's kinematic-viscosity estimate) and
        the launch ``command``.

    Raises
    ------
    ValueError
        For invalid parameters (including ``shift=False`` with ``lam < 0.6``,
        which ``fix srd`` rejects).
    RuntimeError
        If the worker fails or prints no result.
    TimeoutError
        If the worker exceeds ``timeout`` (its whole process group is killed).
    """
    if int(cells) < 1 or float(density) <= 0 or int(steps) < 1 or float(lam) <= 0:
        raise ValueError("need cells >= 1, density > 0, steps >= 1, lam > 0")
    if int(ranks) < 1 or int(warmup) < 0:
        raise ValueError("need ranks >= 1 and warmup >= 0")
    if not shift and float(lam) < _MIN_LAMBDA_NO_SHIFT:
        raise ValueError(f"LAMMPS fix srd needs shift=True when lam < {_MIN_LAMBDA_NO_SHIFT}")
    args = ["--cells", str(int(cells)), "--density", repr(float(density)), "--steps",
            str(int(steps)), "--lam", repr(float(lam)), "--seed", str(int(seed)), "--warmup",
            str(int(warmup))] + ([] if shift else ["--no-shift"])
    return _benchmark(int(ranks), args, timeout, "particle_steps_per_s")
