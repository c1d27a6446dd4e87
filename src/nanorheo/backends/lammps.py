"""LAMMPS ``fix srd`` reference backend: the pure SRD fluid and the SRD-colloid benchmark
system (``COLLOID_*``, ``run_srd_colloid``).

This module runs LAMMPS (through its Python wrapper, always in a separate
process, optionally under ``mpiexec``) on exactly the problems that
:mod:`nanorheo` solves natively, so that throughput and physics can be compared
side by side.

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

The module is import-light: :mod:`lammps` is only imported inside the worker
process.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import random
import re
import shlex
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

__all__ = [
    "SORT_BINSIZE",
    "SORT_EVERY",
    "find_mpiexec",
    "lammps_available",
    "lammps_env",
    "library_dirs",
    "pair_table",
    "run_srd_colloid",
    "run_srd_pure",
    "srd_colloid_commands",
    "srd_pure_commands",
]

#: Interval (in steps) of LAMMPS's spatial re-sorting of atoms in memory.  Sorting
#: by SRD cell keeps the per-cell linked lists of ``fix srd`` cache friendly; 50
#: was the fastest of 10/20/50/100/1000/never on a 40^3 x 5 system.
SORT_EVERY = 50
#: Bin size (in units of ``a0``) used for the spatial sort.
SORT_BINSIZE = 1.0

_MODULE = "nanorheo.backends.lammps"
_SRC_DIR = Path(__file__).resolve().parents[2]
_MIN_LAMBDA_NO_SHIFT = 0.6  # fix srd refuses lambda < 0.6 a0 without grid shifting
_SEED_MAX = 800_000_000  # RanMars requires 0 < seed (+ rank) < 900000000


# ----------------------------------------------------------------------------
# environment discovery
# ----------------------------------------------------------------------------


def _lammps_package_dir() -> Path | None:
    """Directory of the installed :mod:`lammps` package, found without importing it."""
    import importlib.util

    try:
        spec = importlib.util.find_spec("lammps")
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.origin:
        return None
    return Path(spec.origin).resolve().parent


@functools.lru_cache(maxsize=1)
def library_dirs() -> tuple[str, ...]:
    """Directories holding the shared libraries the pip LAMMPS wheel needs.

    ``liblammps.so`` from the ``lammps`` wheel links against ``libmpi.so.12``,
    which the ``mpich`` wheel installs into ``<sys.prefix>/lib`` -- a directory
    that is not on the default loader path.  This collects every candidate
    directory that actually contains ``libmpi*.so*`` or ``liblammps*.so*``.

    Returns
    -------
    tuple of str
        Existing directories, most specific first, without duplicates.
    """
    candidates: list[Path] = []
    try:
        from importlib import metadata

        for dist in ("mpich", "lammps"):
            try:
                files = metadata.files(dist) or []
            except metadata.PackageNotFoundError:
                continue
            for f in files:
                name = f.name
                if (name.startswith("libmpi") or name.startswith("liblammps")) and ".so" in name:
                    candidates.append(Path(str(f.locate())).resolve().parent)
    except Exception:  # pragma: no cover - metadata is best effort
        pass
    libdir = sysconfig.get_config_var("LIBDIR")
    candidates += [Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"]
    if libdir:
        candidates.append(Path(libdir))
    pkg = _lammps_package_dir()
    if pkg is not None:
        candidates += [pkg, pkg.parent / "lammps.libs"]

    out: list[str] = []
    for d in candidates:
        try:
            if not d.is_dir():
                continue
            if not any(
                p.name.startswith(("libmpi", "liblammps")) and ".so" in p.name for p in d.iterdir()
            ):
                continue
        except OSError:
            continue
        s = str(d)
        if s not in out:
            out.append(s)
    return tuple(out)


def lammps_env(base: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for a LAMMPS worker process.

    Parameters
    ----------
    base : dict, optional
        Starting environment; defaults to a copy of :data:`os.environ`.

    Returns
    -------
    dict
        ``base`` with :func:`library_dirs` prepended to ``LD_LIBRARY_PATH``,
        this package's ``src`` directory prepended to ``PYTHONPATH`` (so the
        worker module is importable without installation), and
        ``OMP_NUM_THREADS=1`` (one OpenMP thread per MPI rank; likewise for
        common BLAS libraries).
    """
    env = dict(os.environ if base is None else base)
    old = [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p]
    libs = list(library_dirs())
    env["LD_LIBRARY_PATH"] = os.pathsep.join(libs + [p for p in old if p not in libs])
    if (_SRC_DIR / "nanorheo").is_dir():
        oldpy = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
        src = str(_SRC_DIR)
        env["PYTHONPATH"] = os.pathsep.join([src] + [p for p in oldpy if p != src])
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        env[var] = "1"
    return env


@functools.lru_cache(maxsize=1)
def find_mpiexec() -> str | None:
    """Locate an ``mpiexec`` matching the Python environment.

    The search order is: ``$NANORHEO_MPIEXEC``; ``mpiexec``/``mpirun``/
    ``mpiexec.hydra`` next to :data:`sys.executable` (where the ``mpich`` wheel
    installs them); the interpreter's ``scripts`` directory; then ``PATH``.

    Returns
    -------
    str or None
        Absolute path of the launcher, or ``None`` if none was found.
    """
    names = ("mpiexec", "mpirun", "mpiexec.hydra")
    cands: list[Path] = []
    user = os.environ.get("NANORHEO_MPIEXEC")
    if user:
        cands.append(Path(user))
    dirs = [Path(sys.executable).parent]
    scripts = sysconfig.get_path("scripts")
    if scripts:
        dirs.append(Path(scripts))
    cands += [d / n for d in dirs for n in names]
    for c in cands:
        if c.is_file() and os.access(c, os.X_OK):
            return str(c)
    for n in names:
        w = shutil.which(n)
        if w:
            return w
    return None


@functools.lru_cache(maxsize=8)
def _mpiexec_flavor(exe: str) -> str:
    """Return ``"hydra"`` (MPICH), ``"openmpi"`` or ``"unknown"`` for a launcher."""
    try:
        res = subprocess.run(
            [exe, "--version"], capture_output=True, text=True, timeout=20, check=False
        )
        txt = (res.stdout + res.stderr).lower()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    if "hydra" in txt or "mpich" in txt:
        return "hydra"
    if "open mpi" in txt or "open-mpi" in txt or "openrte" in txt:
        return "openmpi"
    return "unknown"


def _launch_prefix(ranks: int) -> list[str]:
    """Launcher argv prefix for ``ranks`` MPI ranks, one per core, bound to cores."""
    exe = find_mpiexec()
    if exe is None:
        if ranks == 1:
            return []
        raise RuntimeError("no mpiexec found; install the 'mpich' wheel or set NANORHEO_MPIEXEC")
    prefix = [exe, "-n", str(ranks)]
    if ranks <= (os.cpu_count() or 1):  # binding only makes sense without oversubscription
        flavor = _mpiexec_flavor(exe)
        if flavor == "hydra":
            prefix += ["-bind-to", "core"]
        elif flavor == "openmpi":
            prefix += ["--bind-to", "core"]
    return prefix


# ----------------------------------------------------------------------------
# input generation (pure functions, no LAMMPS needed)
# ----------------------------------------------------------------------------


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


# ----------------------------------------------------------------------------
# worker side (runs inside the LAMMPS process, possibly under mpiexec)
# ----------------------------------------------------------------------------


def _preload_mpi() -> bool:
    """``dlopen`` libmpi globally so ``liblammps.so`` resolves it without LD_LIBRARY_PATH."""
    import ctypes

    for d in library_dirs():
        for name in ("libmpi.so.12", "libmpi.so"):
            p = Path(d) / name
            if p.exists():
                try:
                    ctypes.CDLL(str(p), mode=ctypes.RTLD_GLOBAL)
                    return True
                except OSError:
                    continue
    return False


def _open_lammps(cmdargs: list[str]):
    """Create a :class:`lammps.lammps` instance (imported lazily)."""
    import lammps

    try:
        return lammps.lammps(cmdargs=cmdargs)
    except OSError:
        if not _preload_mpi():
            raise
        return lammps.lammps(cmdargs=cmdargs)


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


def _lammps_worker(args: argparse.Namespace, run) -> tuple[int, int, str | None, dict]:
    """Open LAMMPS logging into the work folder, ``extras = run(lmp)``, close LAMMPS.

    Returns (rank, number of ranks, the log text on rank 0 (None elsewhere), extras with
    ``version_int`` added); a work folder the worker made itself is removed afterwards.
    """
    own_dir = args.workdir is None
    workdir = Path(tempfile.mkdtemp(prefix="nanorheo-lammps-")) if own_dir else Path(args.workdir)
    log = workdir / "log.lammps"
    try:
        lmp = _open_lammps(["-log", str(log), "-screen", "none", "-nocite"])
        rank = int(lmp.extract_setting("world_rank"))
        size = int(lmp.extract_setting("world_size"))
        extras = run(lmp)
        extras["version_int"] = lmp.version()
        lmp.close()  # closes (and flushes) the log file
        lmp.finalize()
        return rank, size, (log.read_text() if rank == 0 else None), extras
    finally:
        if own_dir:
            shutil.rmtree(workdir, ignore_errors=True)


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


# ----------------------------------------------------------------------------
# driver side (public API)
# ----------------------------------------------------------------------------


def _kill_group(proc: subprocess.Popen) -> None:
    """Terminate the process group of a worker we started (mpiexec and its ranks)."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        try:
            os.killpg(proc.pid, sig)
        except (ProcessLookupError, PermissionError):
            return
        try:
            proc.wait(timeout=5)
            return
        except subprocess.TimeoutExpired:
            continue


def _run_worker(cmd: list[str], timeout: float, cwd: str | None = None) -> tuple[int, str, str]:
    proc = subprocess.Popen(
        cmd,
        cwd=cwd,
        env=lammps_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        text=True,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        out, err = proc.communicate()
        raise TimeoutError(
            f"LAMMPS worker exceeded {timeout} s: {shlex.join(cmd)}\n{err[-2000:]}"
        ) from None
    return proc.returncode, out, err


def _last_json(text: str) -> dict | None:
    for line in reversed(text.splitlines()):
        line = line.strip()
        if line.startswith("{"):
            try:
                return json.loads(line)
            except json.JSONDecodeError:
                continue
    return None


@functools.lru_cache(maxsize=1)
def lammps_available() -> bool:
    """Whether LAMMPS with the SRD package can be used.

    The check runs in a subprocess (``python -m nanorheo.backends.lammps
    --check`` with :func:`lammps_env`): it imports :mod:`lammps`, creates an
    instance, verifies the SRD package / ``fix srd`` style and runs a two-step
    pure-SRD system.  The result is cached for the lifetime of the process.

    Returns
    -------
    bool
        ``True`` if the probe succeeded.
    """
    if _lammps_package_dir() is None:
        return False
    try:
        rc, out, _ = _run_worker([sys.executable, "-m", _MODULE, "--check"], timeout=180)
    except Exception:
        return False
    info = _last_json(out)
    return rc == 0 and bool(info and info.get("ok"))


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


def _benchmark(ranks: int, args: list[str], timeout: float, required: str) -> dict:
    """Run the worker (``python -m nanorheo.backends.lammps ARGS --workdir TMP``) on ``ranks``
    MPI ranks and return its JSON result, which must contain ``required``."""
    with tempfile.TemporaryDirectory(prefix="nanorheo-lammps-") as tmp:
        cmd = _launch_prefix(ranks) + [sys.executable, "-m", _MODULE, *args, "--workdir", tmp]
        rc, out, err = _run_worker(cmd, timeout=timeout, cwd=tmp)
    result = _last_json(out)
    if rc != 0 or result is None or required not in result:
        raise RuntimeError(
            f"LAMMPS worker failed (rc={rc}): {shlex.join(cmd)}\n"
            f"--- stdout ---\n{out[-3000:]}\n--- stderr ---\n{err[-3000:]}"
        )
    result["command"] = shlex.join(cmd)
    return result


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



# ----------------------------------------------------------------------------
# pair potentials, tabulated by LAMMPS (for cross-checks of nanorheo.force.formulas)
# ----------------------------------------------------------------------------


def pair_table(setup: list[str], itype: int, jtype: int, r_lo: float, r_hi: float,
               n: int = 200, timeout: float = 120.0) -> dict:
    """Energy E(r) and force F(r) = -dE/dr of a pair style, tabulated by LAMMPS ``pair_write``.

    ``setup``: LAMMPS commands that define the box, types and the ``pair_style`` /
    ``pair_coeff`` of interest. Runs in a subprocess; returns arrays ``r``, ``energy``,
    ``force`` (``n`` points, r_lo..r_hi).
    """
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "pair_table.py"
        script.write_text(
            "from nanorheo.backends.lammps import _open_lammps\n"
            "lmp = _open_lammps(['-log', 'none', '-screen', 'none'])\n"
            f"for c in {list(setup)!r}:\n    lmp.command(c)\n"
            f"lmp.command('pair_write {itype} {jtype} {n} r {r_lo!r} {r_hi!r} table.txt T')\n"
            "lmp.close()\n")
        rc, out, err = _run_worker([sys.executable, str(script)], timeout, cwd=tmp)
        if rc != 0:
            raise RuntimeError(f"LAMMPS pair_write failed (rc={rc}): {err[-2000:]}")
        rows = []
        for line in (Path(tmp) / "table.txt").read_text().splitlines():
            parts = line.split()
            if len(parts) == 4 and parts[0].isdigit():
                rows.append([float(p) for p in parts[1:]])
    data = np.array(rows)
    return {"r": data[:, 0], "energy": data[:, 1], "force": data[:, 2]}


if __name__ == "__main__":
    sys.exit(main())
