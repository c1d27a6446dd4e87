"""Process plumbing of the LAMMPS backend: the shared libraries of the pip ``lammps`` and
``mpich`` wheels, the ``mpiexec`` launcher, opening a LAMMPS instance, and starting, timing out
and reading the worker process (``python -m nanorheo.backends.lammps``; it prints its result as
one JSON line).

:mod:`lammps` itself is only imported inside the worker process.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
from pathlib import Path

_MODULE = "nanorheo.backends.lammps"
_SRC_DIR = Path(__file__).resolve().parents[3]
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
# opening LAMMPS (inside the worker process, possibly under mpiexec)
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


# ----------------------------------------------------------------------------
# launching the worker (driver side)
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
