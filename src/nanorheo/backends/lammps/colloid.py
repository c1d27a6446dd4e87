"""The SRD-colloid benchmark run by LAMMPS ``fix srd``: 343 WCA colloids in an SRD solvent
(LAMMPS ``units lj``, kT = m_srd = sigma = 1; geometry and SRD parameters in ``COLLOID_*``), its
input commands, log parsing, the worker-side run and the driver :func:`run_srd_colloid`.
"""

from __future__ import annotations

import argparse
import json
import math
import random
import re
import time

from nanorheo.backends.lammps.process import _SEED_MAX, _benchmark, _lammps_worker
from nanorheo.backends.lammps.srd import _FLOAT, _parse_log

#: Colloid benchmark constants (LAMMPS ``units lj``; kT = m_srd = sigma = 1).
COLLOID_BOX = 10.0  # cubic periodic box edge
COLLOID_LATTICE = 7  # 7x7x7 simple-cubic lattice of colloids -> 343 colloids
COLLOID_DIAMETER = 1.0  # colloid (and WCA) diameter sigma
COLLOID_A0 = 0.25  # SRD cell size (hgrid)
COLLOID_M = 5.0  # mean SRD particles per cell of the colloid-free volume
COLLOID_LAMBDA = 0.15  # SRD mean free path = 0.6 a0 -> dt_srd = 0.15
COLLOID_NEVERY = 10  # MD steps per SRD collision (fix srd N)
_WCA_CUT = 2.0 ** (1.0 / 6.0)


def _colloid_seeds(seed: int) -> dict[str, int]:
    """Independent positive LAMMPS seeds for the colloid benchmark."""
    rng = random.Random(f"colloid-{int(seed)}")
    keys = ("create", "vbig", "vsrd", "srd", "shift")
    return {k: rng.randint(1, _SEED_MAX) for k in keys}


def srd_colloid_commands(
    srd_steps: int,
    seed: int = 1,
    warmup_srd_steps: int = 2,
    overlap: bool = True,
) -> list[str]:
    """LAMMPS input commands for the SRD + colloid benchmark.

    The system: ``units lj``, periodic cube of edge 10; 343 colloids of
    diameter 1 on a 7x7x7 simple-cubic lattice (spacing 10/7, offset by half a
    spacing; volume fraction ``phi = 343 pi / 6000 = 0.1796``), interacting
    via WCA (``lj/cut`` with sigma = epsilon = 1, cut-off ``2**(1/6)``,
    ``pair_modify shift yes``) and integrated by ``fix nve/sphere``; mass
    density-matched to the solvent, ``m = rho pi/6`` with ``rho = M m_srd /
    a0**3 = 320``.  SRD solvent: exactly ``round(M (L/a0)**3 (1 - phi)) =
    262530`` particles of mass 1 at kT = 1, placed uniformly at random outside
    all colloids (``create_atoms random`` into the intersection of 343
    ``region sphere ... side out``).
    ``fix srd`` with ``N = 10``, ``hgrid = a0 = 0.25``, ``Tsrd = 1`` (hence
    ``lambda = N dt sqrt(kT/m) = 0.15 = 0.6 a0``, MD step ``dt = 0.015``),
    ``collision noslip``, ``shift yes``, ``tstat no``, ``rescale no`` (as in
    :func:`srd_pure_commands`: no speed capping at ``vmax = 4`` after
    rotations or collisions; ``fix srd`` still caps the initial speeds once
    per ``run``), ``inside warn``, ``overlap yes``, ``search 0.25`` and
    ``cubic error 0.01``.  SRD particles have no pair interactions: the neighbour list holds
    big particles only (``atom_modify first big``, ``neigh_modify include
    big``) and only big particles are ghost-communicated (``comm_modify
    group big vel yes``).

    Parameters
    ----------
    srd_steps : int
        Timed SRD collision steps (``10 * srd_steps`` MD steps).
    seed : int, optional
        Master seed from which all LAMMPS seeds are derived.
    warmup_srd_steps : int, optional
        Untimed SRD steps at the start of the same ``run``.
    overlap : bool, optional
        ``fix srd ... overlap yes`` (exact, multi-colloid collision search).
        WCA colloids at kT = 1 do come closer than one diameter, so ``yes``
        is the correct setting; ``no`` is only offered for timing studies.

    Returns
    -------
    list of str
        Commands for ``lammps.commands_list``.  Thermo output (columns
        ``step cpu`` followed by fix srd diagnostics, see
        :data:`_COLLOID_THERMO`) is printed at MD steps 0,
        ``10 * warmup_srd_steps`` and ``10 * (warmup_srd_steps + srd_steps)``.
    """
    s = _colloid_seeds(seed)
    L, n = COLLOID_BOX, COLLOID_LATTICE
    ncells = int(round(L / COLLOID_A0)) ** 3
    rho = COLLOID_M * 1.0 / COLLOID_A0**3
    m_big = rho * math.pi / 6.0 * COLLOID_DIAMETER**3
    dt = COLLOID_LAMBDA / COLLOID_NEVERY  # kT = m = 1 -> dt_srd = lambda
    w = int(warmup_srd_steps) * COLLOID_NEVERY
    total = w + int(srd_steps) * COLLOID_NEVERY
    md = total - w
    radius = 0.5 * COLLOID_DIAMETER
    spacing = L / n
    centres = [(i + 0.5) * spacing for i in range(n)]
    regions = [
        f"region nrh_c{k} sphere {x!r} {y!r} {z!r} {radius!r} side out units box"
        for k, (x, y, z) in enumerate(
            (x, y, z) for z in centres for y in centres for x in centres
        )
    ]
    phi = n**3 * math.pi / 6.0 * COLLOID_DIAMETER**3 / L**3
    n_srd = int(round(COLLOID_M * ncells * (1.0 - phi)))
    return [
        "units lj",
        "dimension 3",
        "boundary p p p",
        "atom_style sphere",
        "atom_modify first big",  # big particles first in memory (group defined below)
        f"region box block 0 {L!r} 0 {L!r} 0 {L!r} units box",
        "create_box 2 box",
        # sc lattice of reduced density (n/L)^3 -> spacing L/n, origin at half a spacing
        f"lattice sc {(n / L) ** 3!r} origin 0.5 0.5 0.5",
        "create_atoms 1 box",
        "group big type 1",
        f"set type 1 diameter {COLLOID_DIAMETER!r}",
        f"set type 1 mass {m_big!r}",
        # SRD particles uniformly at random in the colloid-free volume: the region is
        # the intersection of the outsides of all colloid spheres (none of them
        # crosses the box boundary, so no periodic images are needed)
        *regions,
        f"region nrh_fluid intersect {len(regions)} "
        + " ".join(f"nrh_c{i}" for i in range(len(regions))),
        f"create_atoms 2 random {n_srd} {s['create']} nrh_fluid",
        "group srd type 2",
        "set type 2 diameter 0.0",
        "set type 2 mass 1.0",
        # WCA between colloids only; no SRD-colloid or SRD-SRD pair interactions
        f"pair_style lj/cut {_WCA_CUT!r}",
        f"pair_coeff 1 1 1.0 {COLLOID_DIAMETER!r} {_WCA_CUT * COLLOID_DIAMETER!r}",
        "pair_coeff 1 2 0.0 1.0 0.0",
        "pair_coeff 2 2 0.0 1.0 0.0",
        "pair_modify shift yes",
        "neighbor 0.3 bin",
        "neigh_modify delay 0 every 1 check yes include big",
        "comm_modify mode single group big vel yes",
        f"velocity big create 1.0 {s['vbig']} dist gaussian mom yes rot no loop geom",
        f"velocity srd create 1.0 {s['vsrd']} dist gaussian mom yes rot no loop geom",
        f"timestep {dt!r}",
        "fix nrh_nve big nve/sphere",
        f"fix srd srd srd {COLLOID_NEVERY} big 1.0 {COLLOID_A0!r} {s['srd']}"
        f" collision noslip overlap {'yes' if overlap else 'no'} inside warn"
        f" search {COLLOID_A0!r} cubic error 0.01 shift yes {s['shift']} tstat no rescale no",
        # per-step fix srd counters averaged over exactly the timed MD steps w+1..total
        f"fix nrh_avg all ave/time 1 {md} {total} f_srd[1] f_srd[2] f_srd[3] f_srd[4]",
        "compute nrh_tbig big temp",
        "variable nrh_nbig equal count(big)",
        "variable nrh_nsrd equal count(srd)",
        f'variable nrh_next equal "(step<{w})*{w}+(step>={w})*(step<{total})*{total}'
        f'+(step>={total})*(step+1000000000)"',
        "thermo_style custom " + " ".join(_COLLOID_THERMO),
        "thermo_modify norm no format float %.15g lost error",
        "thermo v_nrh_next",
        f"run {total}",
    ]


#: Thermo columns of :func:`srd_colloid_commands` (``f_srd[k]`` as documented for
#: ``fix srd``; 5, 10, 11, 12 are cumulative since the start of the run, the
#: others refer to the current step; ``f_nrh_avg[k]`` = mean of ``f_srd[k]``,
#: k = 1..4, over the timed MD steps).
_COLLOID_THERMO = (
    "step", "cpu", "temp", "c_nrh_tbig",
    *(f"f_srd[{k}]" for k in range(1, 13)),
    *(f"f_nrh_avg[{k}]" for k in range(1, 5)),
)


_WARN_NUMS = re.compile(r"\b\d+\b")


def _parse_colloid_log(text: str) -> dict:
    """Thermo table (by column name), SRD info block and warnings of a colloid run."""
    out: dict = {"thermo": {}, "columns": [], "warnings": {}}
    base = _parse_log(text)
    for key in ("version", "loop_time_s", "loop_procs", "loop_steps", "atoms",
                "srd_viscosity_estimate", "srd_per_cell", "srd_lambda", "initial_rescaled"):
        if key in base:
            out[key] = base[key]
    m = re.search(rf"big/SRD mass density ratio = ({_FLOAT})", text)
    if m:
        out["big_srd_mass_density_ratio"] = float(m.group(1))
    m = re.search(r"SRD/big particles = (\d+) (\d+)", text)
    if m:
        out["srd_info_counts"] = (int(m.group(1)), int(m.group(2)))
    cols: list[str] = []
    for line in text.splitlines():
        tok = line.split()
        if line.startswith("WARNING"):
            # group warnings that differ only in atom ids / step numbers
            key = _WARN_NUMS.sub("#", line.strip())
            out["warnings"][key] = out["warnings"].get(key, 0) + 1
            continue
        if tok[:2] == ["Step", "CPU"]:
            cols = tok
            out["columns"] = [c.lower() for c in tok]
            continue
        if cols:
            if len(tok) == len(cols) and tok[0].isdigit():
                out["thermo"][int(tok[0])] = [float(t) for t in tok]
            else:
                cols = []
    return out


def _worker_colloid(args: argparse.Namespace) -> int:
    """Build and run the SRD + colloid benchmark; rank 0 prints one JSON line."""
    cmds = srd_colloid_commands(
        args.srd_steps, args.seed, args.warmup_srd_steps, overlap=args.overlap == "yes"
    )

    def run(lmp) -> dict:
        t0 = time.perf_counter()
        lmp.commands_list(cmds[:-1])
        t1 = time.perf_counter()
        lmp.command(cmds[-1])  # the single "run"
        t2 = time.perf_counter()
        return {"t0": t0, "t1": t1, "t2": t2,
                "nbig": int(round(lmp.extract_variable("nrh_nbig"))),
                "nsrd": int(round(lmp.extract_variable("nrh_nsrd")))}

    rank, size, text, ex = _lammps_worker(args, run)
    if rank != 0:
        return 0
    t0, t1, t2, nbig, nsrd = ex["t0"], ex["t1"], ex["t2"], ex["nbig"], ex["nsrd"]
    version_int = ex["version_int"]
    info = _parse_colloid_log(text)
    n = COLLOID_NEVERY
    w, total = args.warmup_srd_steps * n, (args.warmup_srd_steps + args.srd_steps) * n
    md = total - w
    th, cols = info["thermo"], info["columns"]
    if w not in th or total not in th:
        raise RuntimeError(f"thermo rows for steps {w} and {total} missing in LAMMPS log")

    def col(step: int, name: str) -> float:
        return th[step][cols.index(name)]

    wall = col(total, "cpu") - col(w, "cpu")
    inside_warnings = sum(c for k, c in info["warnings"].items() if "inside big" in k)
    result = {
        "colloids": nbig,
        "srd_particles": nsrd,
        "md_steps": md,
        "srd_steps": args.srd_steps,
        "wall_s": wall,
        "cpu_s_per_colloid_step": wall * size / (nbig * md) if nbig and md else None,
        "ranks": size,
        "lammps_version": info.get("version", str(version_int)),
        "seed": args.seed,
        "warmup_srd_steps": args.warmup_srd_steps,
        "md_steps_per_srd_step": n,
        "dt": COLLOID_LAMBDA / n,
        "dt_srd": COLLOID_LAMBDA,
        "overlap": args.overlap,
        "timer": "LAMMPS Timer::TOTAL wall clock (thermo 'cpu', rank 0), MD steps "
        "10*warmup_srd_steps..10*(warmup_srd_steps+srd_steps) of one run",
        "md_steps_per_s": md / wall if wall > 0 else float("inf"),
        "srd_particle_md_steps_per_s": nsrd * md / wall if wall > 0 else float("inf"),
        "loop_time_s": info.get("loop_time_s"),
        "setup_wall_s": t1 - t0,
        "run_wall_s": t2 - t1,
        # fix srd diagnostics over the timed window (per MD step = mean of the
        # per-step fix srd counters over MD steps w+1..total)
        "collision_checks_per_md_step": col(total, "f_nrh_avg[1]"),
        "srd_colliding_per_md_step": col(total, "f_nrh_avg[2]"),
        "bounces_per_md_step": col(total, "f_nrh_avg[3]"),
        "inside_per_md_step": col(total, "f_nrh_avg[4]"),
        "inside_events": int(round(col(total, "f_nrh_avg[4]") * md)),
        "rescaled_velocities": int(col(total, "f_srd[5]") - col(w, "f_srd[5]")),
        "max_bounces_one_step": int(col(total, "f_srd[11]")),
        "srd_move_reneighbors": int(col(total, "f_srd[12]") - col(w, "f_srd[12]")),
        "bounce_limit_hits": int(col(total, "f_srd[10]") - col(w, "f_srd[10]")),
        "search_bins": int(col(total, "f_srd[6]")),
        "rotation_bins": int(col(total, "f_srd[7]")),
        "srd_temperature_end": col(total, "f_srd[9]"),
        "temperature_all_start": col(w, "temp"),
        "temperature_all_end": col(total, "temp"),
        "temperature_big_start": col(w, "c_nrh_tbig"),
        "temperature_big_end": col(total, "c_nrh_tbig"),
        "initial_rescaled": info.get("initial_rescaled"),
        "srd_per_cell": info.get("srd_per_cell"),
        "srd_viscosity_estimate": info.get("srd_viscosity_estimate"),
        "big_srd_mass_density_ratio": info.get("big_srd_mass_density_ratio"),
        "inside_warnings_printed": inside_warnings,
        "warnings": info["warnings"],
    }
    print(json.dumps(result), flush=True)
    return 0


def run_srd_colloid(
    srd_steps: int = 20,
    ranks: int = 1,
    seed: int = 1,
    warmup_srd_steps: int = 2,
    timeout: float = 1800,
) -> dict:
    """Benchmark 343 WCA colloids in an SRD solvent with LAMMPS ``fix srd``.

    The system is the one of :func:`srd_colloid_commands` (box 10^3, 343
    density-matched colloids of diameter 1 at ``phi = 0.18``, 262530 SRD
    particles, ``a0 = 0.25``, ``M = 5``, ``lambda = 0.6 a0``, ``dt_srd =
    0.15``, 10 MD steps of ``dt = 0.015`` per SRD collision, no-slip
    SRD-colloid collisions, ``overlap yes``).  Runs ``[mpiexec -n ranks
    -bind-to core] python -m nanorheo.backends.lammps --colloid ...`` in a
    fresh process group with one OpenMP thread per rank, as
    :func:`run_srd_pure` does.  A single ``run`` of
    ``10 * (warmup_srd_steps + srd_steps)`` MD steps is timed over its last
    ``10 * srd_steps`` steps with LAMMPS's own wall clock (rank 0), so the
    window contains exactly ``srd_steps`` SRD rotations and excludes setup.

    Parameters
    ----------
    srd_steps : int, optional
        Timed SRD collision steps (``md_steps = 10 * srd_steps``).
    ranks : int, optional
        Number of MPI ranks (one core each).
    seed : int, optional
        Master seed for positions, velocities, rotations, shifts and
        collision randomness.
    warmup_srd_steps : int, optional
        Untimed SRD steps before the timed window.
    timeout : float, optional
        Wall-clock limit for the whole subprocess in seconds.

    Returns
    -------
    dict
        ``colloids``, ``srd_particles``, ``md_steps``, ``wall_s``,
        ``cpu_s_per_colloid_step`` (``wall_s * ranks / (colloids *
        md_steps)``), ``ranks``, ``lammps_version``, plus diagnostics over the
        timed window: ``bounces_per_md_step`` (SRD-colloid collisions incl.
        multiple bounces), ``srd_colliding_per_md_step``,
        ``collision_checks_per_md_step``, ``inside_events`` (SRD particles
        found inside a colloid at the start of a collision search),
        ``rescaled_velocities`` (speeds capped at ``vmax = 4``),
        ``max_bounces_one_step``, ``srd_move_reneighbors``, temperatures,
        LAMMPS's SRD info (``srd_per_cell``, ``srd_viscosity_estimate``,
        ``big_srd_mass_density_ratio``, ``initial_rescaled``), ``warnings``
        (LAMMPS warnings with numbers masked, and their counts),
        ``setup_wall_s`` and the launch ``command``.

    Raises
    ------
    ValueError
        For invalid parameters.
    RuntimeError
        If the worker fails or prints no result.
    TimeoutError
        If the worker exceeds ``timeout`` (its whole process group is killed).
    """
    if int(srd_steps) < 1 or int(ranks) < 1 or int(warmup_srd_steps) < 0:
        raise ValueError("need srd_steps >= 1, ranks >= 1 and warmup_srd_steps >= 0")
    args = ["--colloid", "--srd-steps", str(int(srd_steps)), "--warmup-srd-steps",
            str(int(warmup_srd_steps)), "--seed", str(int(seed))]
    return _benchmark(int(ranks), args, timeout, "cpu_s_per_colloid_step")
