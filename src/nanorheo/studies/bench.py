"""Throughput benchmarks, with LAMMPS run on the same problem when it is installed.

Both codes get the same system (cubic periodic box of ``cells``^3 cells, a0 = 1, M particles
per cell, kT = m = 1, lambda = dt, random grid shift, a collision every step, no thermostat),
the same warm-up exclusion, and the median of ``repeats`` timed runs. ``bytes_per_particle`` is
the peak resident memory above the baseline (interpreter, numba, compiled kernels) per particle.
"""

from __future__ import annotations

import os
import resource
import statistics
import time

import numba

from nanorheo.core.box import Box
from nanorheo.simulation import Simulation, set_threads
from nanorheo.srd import SRDIntegrator
from nanorheo.srd.build import random_fluid

WARMUP_STEPS = 20


def srd(cells: int, density: float, steps: int, lam: float = 0.1, threads: int | None = None,
        repeats: int = 3, lammps: bool = True) -> dict:
    """Particle-steps per second of the pure SRD fluid (median of ``repeats``)."""
    threads = set_threads(threads)
    _warm_up_kernels(lam)
    baseline = _rss_now()
    state = random_fluid(Box(cells, cells, cells), density, seed=1)
    sim = Simulation(state, seed=1)
    sim.operations.integrator = SRDIntegrator(dt=lam)
    sim.run(WARMUP_STEPS, progress=False)  # compiles and warms the caches
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.run(steps, progress=False)
        walls.append(time.perf_counter() - t0)
    wall = statistics.median(walls)
    out = {
        "particles": state.N, "steps": steps, "wall_s": wall,
        "particle_steps_per_s": state.N * steps / wall, "threads": threads,
        "repeats": repeats, "all_wall_s": walls, "numba_threading_layer": _layer(),
        "peak_rss_mib": _peak_rss() / 2**20,
        "bytes_per_particle": (_peak_rss() - baseline) / state.N,
    }
    if lammps:
        out.update(_lammps_side(cells, density, steps, lam, threads, repeats,
                                out["particle_steps_per_s"]))
    return out


def _warm_up_kernels(lam: float) -> None:
    """Compile (or load) every kernel on a tiny system, so JIT memory is in the baseline."""
    tiny = random_fluid(Box(4, 4, 4), 5.0, seed=0)
    sim = Simulation(tiny, seed=0)
    sim.operations.integrator = SRDIntegrator(dt=lam)
    sim.run(WARMUP_STEPS + 2, progress=False)


def _rss_now() -> int:
    """Current resident set size [bytes] (Linux /proc), 0 where unavailable."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        return 0


def _peak_rss() -> int:
    """Peak resident set size of this process so far [bytes]."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024


def _layer() -> str:
    try:
        return numba.threading_layer()
    except ValueError:
        return "not initialised"


def _lammps_side(cells, density, steps, lam, ranks, repeats, ours) -> dict:
    from nanorheo.backends import lammps as lmp

    if not lmp.lammps_available():
        return {"lammps": "not installed (pip install lammps mpich)"}
    runs = [lmp.run_srd_pure(cells, density, steps, lam, ranks=ranks, seed=1 + k,
                             warmup=WARMUP_STEPS) for k in range(repeats)]
    rates = [r["particle_steps_per_s"] for r in runs]
    med = statistics.median(rates)
    return {"lammps_particle_steps_per_s": med, "lammps_ranks": ranks,
            "lammps_all_particle_steps_per_s": rates,
            "lammps_version": runs[0].get("lammps_version"), "ratio_vs_lammps": ours / med}
