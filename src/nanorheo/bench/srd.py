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

from nanorheo.backends.lammps import colloid as problem
from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.simulation import Simulation, set_threads
from nanorheo.srd import SRDIntegrator
from nanorheo.srd.build import random_fluid

WARMUP_STEPS = 20


def srd(cells: int, density: float, steps: int, lam: float = 0.1, threads: int | None = None,
        repeats: int = 3, lammps: bool = True) -> dict:
    """Particle-steps per second of the pure SRD fluid (median of ``repeats``)."""
    require(int(cells) >= 1, "--cells", cells, "must be an integer >= 1")
    require(int(steps) >= 1, "--steps", steps, "must be an integer >= 1")
    require(int(repeats) >= 1, "--repeats", repeats, "must be an integer >= 1")
    require(lam > 0, "--lam", lam, "must be > 0")
    threads = set_threads(threads)
    _warm_up_kernels(lam)
    baseline = _rss_now()
    state = random_fluid(Box(cells, cells, cells), density, seed=1)
    sim = Simulation(state, seed=1)
    sim.operations.integrator = SRDIntegrator(dt=lam)
    walls = _timed_runs(sim, WARMUP_STEPS, steps, repeats)
    wall = statistics.median(walls)
    out = {
        "particles": state.N, "steps": steps, "wall_s": wall,
        "particle_steps_per_s": state.N * steps / wall, "threads": threads,
        "repeats": repeats, "all_wall_s": walls, "numba_threading_layer": _layer(),
        "peak_rss_mib": _peak_rss() / 2**20,
        # peak above the baseline; statm and getrusage differ by ~100 kB, so this is
        # meaningful for large systems only (clamped at 0 for tiny ones)
        "bytes_per_particle": max(_peak_rss() - baseline, 0) / state.N,
    }
    if lammps:
        out.update(_lammps_side(cells, density, steps, lam, threads, repeats,
                                out["particle_steps_per_s"]))
    return out


def _timed_runs(sim: Simulation, warmup: int, steps: int, repeats: int) -> list[float]:
    """Wall times [s] of ``repeats`` runs of ``steps`` after ``warmup`` untimed steps."""
    sim.run(warmup, progress=False)  # compiles and warms the caches
    walls = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.run(steps, progress=False)
        walls.append(time.perf_counter() - t0)
    return walls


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




def build_srd_colloid(seed: int = 1, md_steps: int = problem.COLLOID_NEVERY,
                      virtual: bool = True):
    """The benchmark system as a Simulation (SRD fluid + ColloidSRDIntegrator), the one LAMMPS
    runs (:mod:`nanorheo.backends.lammps`, ``COLLOID_*``): colloids of diameter 1 in a 10^3
    box on a 7^3 lattice (phi ~ 0.18), a0 = 0.25, M = 5, lambda = 0.6 a0, no-slip, WCA
    colloids, 10 MD steps per SRD collision, colloid mass density-matched."""
    import math

    import numpy as np

    from nanorheo.core.state import Species, State
    from nanorheo.force import WCA
    from nanorheo.md.build import solvent_outside
    from nanorheo.nlist import Cell
    from nanorheo.srd.colloids import COLLOID_TYPE, colloid_state
    from nanorheo.srd.coupled import ColloidSRDIntegrator

    box = Box(problem.COLLOID_BOX, problem.COLLOID_BOX, problem.COLLOID_BOX)
    h = problem.COLLOID_BOX / problem.COLLOID_LATTICE
    g = (np.arange(problem.COLLOID_LATTICE) + 0.5) * h
    c = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T.copy()
    radius = 0.5 * problem.COLLOID_DIAMETER
    x = solvent_outside(box, c, np.full(len(c), radius), problem.COLLOID_M,
                        a0=problem.COLLOID_A0, seed=seed)
    rg = np.random.default_rng(seed)
    v = rg.normal(0.0, 1.0, (len(x), 3))
    v -= v.mean(axis=0)
    state = State(box, x, v, species=[Species("srd")])
    rho = problem.COLLOID_M / problem.COLLOID_A0**3
    colloids = colloid_state(c, rg.normal(0.0, math.sqrt(1.0 / (rho * math.pi / 6)), (len(c), 3)),
                             np.zeros((len(c), 3)), radius, rho * math.pi / 6)
    sim = Simulation(state, seed=seed)
    wca = WCA(Cell(buffer=0.3 * radius), default_r_cut=2 ** (1 / 6) * 2 * radius + 1e-9)
    wca.params[(COLLOID_TYPE, COLLOID_TYPE)] = dict(epsilon=1.0, sigma_add=0.0)
    sim.operations.integrator = ColloidSRDIntegrator(
        SRDIntegrator(dt=problem.COLLOID_LAMBDA, a0=problem.COLLOID_A0), colloids, wca,
        md_steps=md_steps, rule="no-slip", virtual=virtual)
    return sim


def health_cost(sim: Simulation, step_wall_s: float, samples: int = 20) -> dict:
    """The run-health checks of this system (``nanorheo.srd.health``) timed directly: wall
    seconds per sample (median of ``samples``) and their share of the run at the default
    sampling period, one sample per ``HEALTH_EVERY`` steps of ``step_wall_s``."""
    from nanorheo.health import HEALTH_EVERY, HealthMonitor
    from nanorheo.srd.health import srd_checks

    integ = sim.operations.integrator
    monitor = HealthMonitor(srd_checks(integ.srd, sim.state.box, integ.srd.kT, 1, 0,
                                       coupled=integ))
    monitor.attach(sim)
    times = []
    for _ in range(samples):
        t0 = time.perf_counter()
        monitor.act(sim, sim.timestep)
        times.append(time.perf_counter() - t0)
    per_sample = statistics.median(times)
    return {"health_s_per_sample": per_sample, "health_every": HEALTH_EVERY,
            "health_share": per_sample / (HEALTH_EVERY * step_wall_s)}


def srd_colloid(srd_steps: int = 20, threads: int | None = None, repeats: int = 3,
                lammps: bool = True, virtual: bool = True) -> dict:
    """CPU seconds per colloid per MD step of the coupled SRD–colloid method (the report's
    metric), median of ``repeats``, LAMMPS ``fix srd`` on the same system when installed."""
    require(int(srd_steps) >= 1, "--srd-steps", srd_steps, "must be an integer >= 1")
    require(int(repeats) >= 1, "--repeats", repeats, "must be an integer >= 1")
    threads = set_threads(threads)
    sim = build_srd_colloid(virtual=virtual)
    integ = sim.operations.integrator
    walls = _timed_runs(sim, 2, srd_steps, repeats)
    wall = statistics.median(walls)
    n_col = len(integ.colloids.radius)
    md_steps = srd_steps * integ.md_steps
    out = {"colloids": n_col, "srd_particles": sim.state.N, "srd_steps": srd_steps,
           "virtual_particles": virtual,
           "md_steps": md_steps, "wall_s": wall, "threads": threads,
           "cpu_s_per_colloid_step": wall * threads / (n_col * md_steps),
           "all_wall_s": walls, "bounces_per_srd_step": integ.bounces / sim.timestep,
           "pushed_per_srd_step": integ.pushed / sim.timestep,
           **health_cost(sim, wall / srd_steps)}
    if lammps:
        from nanorheo.backends import lammps as lmp

        if not lmp.lammps_available() or not hasattr(lmp, "run_srd_colloid"):
            out["lammps"] = "not available"
        else:
            runs = [lmp.run_srd_colloid(srd_steps=srd_steps, ranks=threads, seed=1 + k)
                    for k in range(repeats)]
            ref = statistics.median(r["cpu_s_per_colloid_step"] for r in runs)
            out.update({"lammps_cpu_s_per_colloid_step": ref, "lammps_ranks": threads,
                        "lammps_all": [r["cpu_s_per_colloid_step"] for r in runs],
                        "speedup_vs_lammps": ref / out["cpu_s_per_colloid_step"]})
    return out
