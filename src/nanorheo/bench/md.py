"""Throughput of the explicit-solvent MD engine beside LAMMPS on the same two problems
(:mod:`nanorheo.backends.lammps.md`): the LJ melt and 32 nanoparticles of ``pair_style colloid``
in ~35 000 solvent atoms (nanorheo reads the data file LAMMPS built, so both run the same
configuration). LAMMPS runs at each accelerator setting for the cores; the fastest counts.
"""

from __future__ import annotations

import statistics

from nanorheo.backends.lammps import md as ref
from nanorheo.bench.srd import _layer, _peak_rss, _rss_now, _timed_runs
from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.core.state import Species, State
from nanorheo.io.md_config import SKIN_SUSPENSION
from nanorheo.simulation import Simulation, set_threads

PROBLEMS = ("lj", "colloid")
WARMUP_STEPS = 50


def lj_simulation(cells: int = 20, seed: int = 1) -> Simulation:
    """The LJ melt: fcc at 0.8442, 4 cells^3 atoms from kT 3, lj/cut 2.5 unshifted, skin 0.3,
    NVE at dt = 0.005."""
    from nanorheo import force, md, nlist
    from nanorheo.md.build import lj_liquid

    state = lj_liquid(ref.LJ_DENSITY, (cells, cells, cells), ref.LJ_T0, seed=seed)
    lj = force.LJ(nlist.Multi(buffer=ref.LJ_SKIN), default_r_cut=ref.LJ_CUT, mode="none")
    lj.params[("lj", "lj")] = dict(epsilon=1.0, sigma=1.0)
    sim = Simulation(state, seed=seed)
    sim.operations.integrator = md.Integrator(0.005, methods=[md.methods.NVE()], forces=[lj])
    return sim


def colloid_simulation(seed: int = 1) -> Simulation:
    """The nanoparticle system from LAMMPS' data file: ``pair_style colloid`` per type pair
    (shifted), the size-disparate list with our skin (:data:`nanorheo.io.md_config.
    SKIN_SUSPENSION`; LAMMPS' input has 1.0), Nosé–Hoover at T = 1 (tau 0.5), dt 0.005."""
    from nanorheo import force, md, nlist
    from nanorheo.backends.lammps.data import read_data

    data = read_data(ref.np_data_file())
    species = [Species("solvent", mass=data["masses"][1]),
               Species("np", mass=data["masses"][2], radius=ref.NP_RADIUS)]
    state = State(Box(*data["lengths"]), data["positions"], data["velocities"], species=species,
                  images=data["images"], typeid=(data["types"] - 1).astype("int32"))
    col = force.Colloid(nlist.Multi(buffer=SKIN_SUSPENSION), mode="shift")
    for pair, (A, sigma, rc) in ref.NP_COEFFS.items():
        col.params[pair] = dict(A=A, sigma=sigma)
        col.r_cut[pair] = rc
    sim = Simulation(state, seed=seed)
    sim.operations.integrator = md.Integrator(
        ref.NP_DT, methods=[md.methods.NoseHoover(kT=1.0, tau=ref.NP_TDAMP)], forces=[col])
    return sim


def md(problem: str = "lj", steps: int = 200, threads: int | None = None, repeats: int = 3,
       cells: int = 20, lammps: bool = True) -> dict:
    """Atom-steps per second of ``problem`` (median of ``repeats`` timed runs after a warm-up),
    and LAMMPS' fastest setting on as many cores beside it; for the melt also that setting with
    the input's list rule checked (its dangerous builds: pairs missed) and with the exact rule
    (a rebuild when a particle moved half the skin, checked every step: ours)."""
    require(problem in PROBLEMS, "--problem", problem, f"must be one of {list(PROBLEMS)}")
    require(int(steps) >= 1, "--steps", steps, "must be an integer >= 1")
    require(int(repeats) >= 1, "--repeats", repeats, "must be an integer >= 1")
    require(int(cells) >= 3, "--cells", cells, "must be an integer >= 3")
    threads = set_threads(threads)
    lj_simulation(4).run(20, progress=False)  # compile the kernels: JIT memory is not the run's
    baseline = _rss_now()
    sim = lj_simulation(cells) if problem == "lj" else colloid_simulation()
    walls = _timed_runs(sim, WARMUP_STEPS, steps, repeats)
    n = sim.state.N
    rates = [n * steps / w for w in walls]
    integ = sim.operations.integrator
    out = {"problem": problem, "atoms": n, "steps": steps, "threads": threads,
           "atom_steps_per_s": statistics.median(rates), "all_atom_steps_per_s": rates,
           "neighbour_builds": integ.nlist.builds, "repeats": repeats,
           "numba_threading_layer": _layer(),
           "bytes_per_atom": max(_peak_rss() - baseline, 0) / n}
    if lammps:
        out.update(_lammps_side(problem, threads, steps, repeats, cells,
                                out["atom_steps_per_s"]))
    return out


def _lammps_side(problem, cores, steps, repeats, cells, ours) -> dict:
    from nanorheo.backends.lammps import lammps_available

    if not lammps_available():
        return {"lammps": "not installed (pip install lammps mpich)"}
    skins = ref.NP_SKINS if problem == "colloid" else (None,)
    runs = [(s, ref.benchmark(problem, s, steps, repeats, cells, skin))
            for s in ref.settings_for(cores) for skin in skins]
    fastest, best = max(runs, key=lambda run: run[1]["atom_steps_per_s"])
    runs = [r for _, r in runs]
    exact = {}
    if problem == "lj":  # the input's list rule with LAMMPS' check, and the exact rule (ours)
        shipped = ref.benchmark(problem, fastest, steps, repeats, cells,
                                rebuild=(ref.LJ_EVERY, True))
        checked = ref.benchmark(problem, fastest, steps, repeats, cells, rebuild=(1, True))
        exact = {"lammps_input_dangerous_builds": shipped["dangerous_builds"],
                 "lammps_input_builds": shipped["builds"],
                 "lammps_exact_atom_steps_per_s": checked["atom_steps_per_s"],
                 "lammps_exact_builds": checked["builds"],
                 "ratio_vs_lammps_exact": ours / checked["atom_steps_per_s"]}
    return {**exact, "lammps_atom_steps_per_s": best["atom_steps_per_s"],
            "lammps_best_setting": best["setting"],
            "lammps_settings": {r["setting"]: r["atom_steps_per_s"] for r in runs},
            "lammps_memory_mib_per_rank": best["memory_mib_per_rank"],
            "lammps_bytes_per_atom": (best["memory_mib_per_rank"] or 0) * 2**20
            * best["ranks"] / best["atoms"],
            "ratio_vs_lammps": ours / best["atom_steps_per_s"]}
