"""The explicit-solvent MD benchmarks run by the LAMMPS executable: the standard LJ melt and
nanoparticles of ``pair_style colloid`` in an LJ solvent (the problems of the shared inputs
``in.lj``, ``in.colloid_explicit_build`` and ``in.colloid_explicit``), each at a chosen
accelerator setting (plain, ``-sf opt``, ``-sf omp``; MPI ranks and OpenMP threads).

Each run does a warm-up and then ``repeats`` timed ``run`` commands in one process; the rate is
atoms x steps / "Loop time" (setup excluded), the median of the timed runs.
"""

from __future__ import annotations

import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from nanorheo.backends.lammps.process import _kill_group, _launch_prefix, lammps_env

_LOOP = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_MEMORY = re.compile(r"Per MPI rank memory allocation \(min/avg/max\) = "
                     r"([0-9.]+) \| ([0-9.]+) \| ([0-9.]+) Mbytes")
_BUILDS = re.compile(r"Neighbor list builds = (\d+)")
_DANGEROUS = re.compile(r"Dangerous builds = (\d+)")

#: the LJ melt (LAMMPS bench/in.lj): fcc at rho* = 0.8442, lj/cut 2.5, skin 0.3, NVE from T 3
LJ_DENSITY, LJ_CUT, LJ_SKIN, LJ_T0, LJ_EVERY = 0.8442, 2.5, 0.3, 3.0, 20

#: the nanoparticle system: radius, volume fraction, solvent lattice density, NP count (fcc
#: 2 x 2 x 2 cells), solvent atoms closer than a + 0.7 to a centre deleted, and the
#: ``pair_style colloid`` coefficients (A, sigma, cutoff) per type pair
NP_RADIUS, NP_PHI, NP_SOLVENT_DENSITY, NP_COUNT, NP_DELETE_GAP = 5.0, 0.25, 0.8, 32, 0.7
NP_COEFFS = {("solvent", "solvent"): (144.0, 1.0, 3.0),
             ("solvent", "np"): (72.0, 1.0, NP_RADIUS + 4.0),
             ("np", "np"): (1.0, 1.0, 2 * NP_RADIUS + 2.5)}
NP_SKIN, NP_DT, NP_TDAMP = 1.0, 0.005, 0.5


def np_box_length(radius: float = NP_RADIUS, phi: float = NP_PHI,
                  count: int = NP_COUNT) -> float:
    """Edge of the cubic box holding ``count`` spheres at volume fraction ``phi``."""
    return (count * 4.0 / 3.0 * math.pi * radius**3 / phi) ** (1.0 / 3.0)


@dataclass(frozen=True)
class Setting:
    """One way to run LAMMPS on the cores: ``ranks`` MPI ranks of ``threads`` OpenMP threads,
    accelerator ``suffix`` (None, "opt" or "omp")."""

    ranks: int = 1
    threads: int = 1
    suffix: str | None = None

    @property
    def label(self) -> str:
        acc = {None: "plain", "opt": "-sf opt", "omp": f"-sf omp ({self.threads} thr)"}
        return f"{self.ranks} rank{'s' if self.ranks > 1 else ''} {acc[self.suffix]}"

    def args(self) -> list[str]:
        if self.suffix == "omp":
            return ["-pk", "omp", str(self.threads), "-sf", "omp"]
        return ["-sf", self.suffix] if self.suffix else []


def settings_for(cores: int) -> list[Setting]:
    """The settings to scan on ``cores`` cores: plain, opt and omp, ranks against threads."""
    out = [Setting(cores, 1, None), Setting(cores, 1, "opt"), Setting(cores, 1, "omp")]
    if cores > 1:
        out.append(Setting(1, cores, "omp"))
    return out


def _repeat_block(steps: int, warmup: int, repeats: int) -> list[str]:
    return [f"run {warmup}"] + [f"run {steps}"] * repeats


def lj_commands(cells: int, steps: int, warmup: int = 50, repeats: int = 3,
                every: int = LJ_EVERY, check: bool = False) -> list[str]:
    """The LJ melt of ``4 cells^3`` atoms (the shared ``in.lj``: a list rebuilt ``every`` 20
    steps without a ``check``; every 1 with the check is the exact rule, ours)."""
    return ["units lj", "atom_style atomic", f"lattice fcc {LJ_DENSITY}",
            f"region box block 0 {cells} 0 {cells} 0 {cells}", "create_box 1 box",
            "create_atoms 1 box", "mass 1 1.0", f"velocity all create {LJ_T0} 87287 loop geom",
            f"pair_style lj/cut {LJ_CUT}", f"pair_coeff 1 1 1.0 1.0 {LJ_CUT}",
            f"neighbor {LJ_SKIN} bin",
            f"neigh_modify delay 0 every {every} check {'yes' if check else 'no'}",
            "fix 1 all nve", "thermo 100", *_repeat_block(steps, warmup, repeats)]


def _colloid_pair_commands(skin: float = NP_SKIN) -> list[str]:
    d = 2 * NP_RADIUS
    diam = {"solvent": 0.0, "np": d}
    num = {"solvent": 1, "np": 2}
    out = [f"pair_style colloid {NP_COEFFS[('np', 'np')][2]}"]
    for (a, b), (A, sigma, rc) in NP_COEFFS.items():
        out.append(f"pair_coeff {num[a]} {num[b]} {A} {sigma} {diam[a]} {diam[b]} {rc}")
    return out + ["pair_modify shift yes", f"neighbor {skin} multi",
                  "neigh_modify delay 0 every 1 check yes one 5000", "comm_modify mode multi"]


def np_build_commands(data: str, seed: int = 9137, equilibrate: int = 1000) -> list[str]:
    """Build the nanoparticle system (the shared ``in.colloid_explicit_build``): NPs on an fcc
    lattice, solvent on an fcc lattice with the atoms near an NP deleted, a capped Langevin
    start, NVT at T = 1; written to the data file ``data``."""
    L = np_box_length()
    vol = 4.0 / 3.0 * math.pi * NP_RADIUS**3
    return ["units lj", "atom_style atomic", "dimension 3", "boundary p p p",
            f"region box block 0 {L!r} 0 {L!r} 0 {L!r}", "create_box 2 box",
            f"lattice fcc {4.0 / (L / 2.0) ** 3!r} origin 0.25 0.25 0.25", "create_atoms 2 box",
            f"lattice fcc {NP_SOLVENT_DENSITY}", "create_atoms 1 box", "mass 1 1.0",
            f"mass 2 {vol!r}", "group sol type 1", "group np type 2",
            *_colloid_pair_commands(),
            f"delete_atoms overlap {NP_RADIUS + NP_DELETE_GAP} sol np",
            f"velocity all create 1.0 {seed} dist gaussian mom yes loop geom",
            f"timestep {NP_DT}", "fix lim all nve/limit 0.05",
            f"fix lang all langevin 1.0 1.0 0.5 {seed}", "thermo 200", "run 200", "unfix lim",
            "unfix lang", f"fix 1 all nvt temp 1.0 1.0 {NP_TDAMP}", f"run {equilibrate}",
            "reset_timestep 0", f"write_data {data} nocoeff"]


def np_run_commands(data: str, steps: int, warmup: int = 50, repeats: int = 3,
                    skin: float = NP_SKIN) -> list[str]:
    """Run the built nanoparticle system (the shared ``in.colloid_explicit``, its skin 1.0
    or ``skin``): NVT at T = 1."""
    return ["units lj", "atom_style atomic", "dimension 3", f"read_data {data}",
            *_colloid_pair_commands(skin), f"timestep {NP_DT}",
            f"fix 1 all nvt temp 1.0 1.0 {NP_TDAMP}", "thermo 100",
            *_repeat_block(steps, warmup, repeats)]


def lmp_executable() -> str:
    """The ``lmp`` of the pip ``lammps`` wheel (beside the interpreter), else on PATH."""
    here = Path(sys.executable).parent / "lmp"
    return str(here) if here.is_file() else "lmp"


def run_commands(commands: list[str], setting: Setting, workdir: str | Path,
                 timeout: float = 3600) -> str:
    """Run ``commands`` with ``setting`` in ``workdir``; returns the log text."""
    workdir = Path(workdir)
    (workdir / "in.nanorheo").write_text("\n".join(commands) + "\n")
    # one rank runs without mpiexec: its core binding would put all OpenMP threads on one core
    prefix = _launch_prefix(setting.ranks) if setting.ranks > 1 else []
    cmd = (prefix + [lmp_executable(), "-in", "in.nanorheo", "-log",
                     "log.lammps", "-screen", "none", "-nocite", *setting.args()])
    env = lammps_env()
    env["OMP_NUM_THREADS"] = str(setting.threads)
    proc = subprocess.Popen(cmd, cwd=workdir, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, stdin=subprocess.DEVNULL, text=True,
                            start_new_session=True)
    try:
        _, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        _kill_group(proc)
        raise TimeoutError(f"LAMMPS exceeded {timeout} s: {' '.join(cmd)}") from None
    log = (workdir / "log.lammps").read_text() if (workdir / "log.lammps").exists() else ""
    if proc.returncode != 0:
        tail = "\n".join(log.splitlines()[-15:])
        raise RuntimeError(f"LAMMPS failed (rc={proc.returncode}): {' '.join(cmd)}\n{tail}\n"
                           f"{err[-2000:]}")
    return log


def timed_rates(log: str) -> dict:
    """From a log of a warm-up run and timed runs: the median atom-steps/s of the timed runs,
    all of them, the atom count and the largest per-rank memory [MiB]."""
    loops = [(float(t), int(p), int(s), int(n)) for t, p, s, n in _LOOP.findall(log)]
    if len(loops) < 2:
        raise RuntimeError("LAMMPS log has no timed runs")
    rates = [n * s / t for t, _, s, n in loops[1:]]
    memory = [float(m[2]) for m in _MEMORY.findall(log)]
    builds = [int(b) for b in _BUILDS.findall(log)]
    dangerous = [int(b) for b in _DANGEROUS.findall(log)]
    return {"atom_steps_per_s": statistics.median(rates), "all_atom_steps_per_s": rates,
            "builds": builds[-1] if builds else None,
            "dangerous_builds": dangerous[-1] if dangerous else None,
            "atoms": loops[-1][3], "memory_mib_per_rank": max(memory) if memory else None,
            "ranks": loops[-1][1]}


def np_data_file(cache: str | Path | None = None) -> Path:
    """The built nanoparticle data file, made once (about a minute) and cached."""
    folder = Path(cache or os.environ.get("NANORHEO_CACHE",
                                          Path.home() / ".cache" / "nanorheo")) / "lammps"
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "data.colloid_explicit"
    if not path.exists():
        with tempfile.TemporaryDirectory(prefix="nanorheo-lammps-") as tmp:
            run_commands(np_build_commands("data.colloid_explicit"), Setting(1, 1, None), tmp)
            (Path(tmp) / "data.colloid_explicit").replace(path)
    return path


#: the skins LAMMPS runs the nanoparticle system at (its input's and ours): its fastest counts
NP_SKINS = (NP_SKIN, 0.6)


def benchmark(problem: str, setting: Setting, steps: int, repeats: int = 3,
              cells: int = 20, skin: float | None = None, rebuild: tuple | None = None) -> dict:
    """Time ``problem`` ("lj": the melt of 4 cells^3 atoms; "colloid": the nanoparticle
    system, at ``skin`` or its input's) at ``setting``; the rate and memory of
    :func:`timed_rates`; ``rebuild`` (every, check): the melt's list rule instead of the
    input's."""
    with tempfile.TemporaryDirectory(prefix="nanorheo-lammps-") as tmp:
        if problem == "lj":
            every, check = rebuild or (LJ_EVERY, False)
            commands = lj_commands(cells, steps, repeats=repeats, every=every, check=check)
        else:
            commands = np_run_commands(str(np_data_file()), steps, repeats=repeats,
                                       skin=NP_SKIN if skin is None else skin)
        out = timed_rates(run_commands(commands, setting, tmp))
    label = setting.label if skin is None else f"{setting.label}, skin {skin:g}"
    return {**out, "setting": label}


#: the lines :func:`green_kubo_commands` prints per block: the trapezoid integrals of the three
#: off-diagonal stress autocorrelations [(energy/length^3)^2 time], the block's mean temperature
#: and the volume
_GK_BLOCK = re.compile(r"GK_BLOCK ([-0-9.eE+]+) ([-0-9.eE+]+) ([-0-9.eE+]+) ([0-9.eE+-]+) "
                       r"([0-9.eE+-]+)")


def green_kubo_commands(density: float, kT: float, r_cut: float, cells: int = 6,
                        seed: int = 4928, equilibrate: int = 10_000, blocks: int = 10,
                        block_steps: int = 50_000, every: int = 5, t_max: float = 2.0,
                        dt: float = 0.005) -> list[str]:
    """The Green–Kubo viscosity of an LJ liquid in LAMMPS (after its examples/VISCOSITY/in.gk):
    fcc at ``density`` (4 cells^3 atoms), lj/cut ``r_cut`` shifted, Nosé–Hoover at ``kT``
    (tau 0.5) for ``equilibrate`` steps, then NVE; per block a fresh ``fix ave/correlate`` of
    pxy, pxz, pyz every ``every`` steps to lags ``t_max``, its trapezoid integrals printed with
    the block's temperature and the volume (``GK_BLOCK`` lines)."""
    lags = int(round(t_max / (every * dt))) + 1
    out = ["units lj", "atom_style atomic", f"lattice fcc {density}",
           f"region box block 0 {cells} 0 {cells} 0 {cells}", "create_box 1 box",
           "create_atoms 1 box", "mass 1 1.0",
           f"velocity all create {2.0 * kT} {seed} mom yes dist gaussian loop geom",
           f"pair_style lj/cut {r_cut}", f"pair_coeff 1 1 1.0 1.0 {r_cut}",
           "pair_modify shift yes", "neighbor 0.3 bin", "neigh_modify delay 0 every 1 check yes",
           f"timestep {dt}", f"fix nvt all nvt temp {kT} {kT} 0.5", "thermo 10000",
           f"run {equilibrate}", "unfix nvt", "fix nve all nve",
           "variable pxy equal pxy", "variable pxz equal pxz", "variable pyz equal pyz",
           "variable t equal temp", "variable v equal vol"]
    for b in range(blocks):
        out += ["reset_timestep 0",  # the fixes' output steps are multiples of block_steps
                f"fix SS{b} all ave/correlate {every} {lags} {block_steps} v_pxy v_pxz v_pyz "
                "type auto ave one",
                f"fix TT{b} all ave/time 10 {block_steps // 10} {block_steps} v_t",
                f"run {block_steps}",
                f"print \"GK_BLOCK $(trap(f_SS{b}[3]):%.10e) $(trap(f_SS{b}[4]):%.10e) "
                f"$(trap(f_SS{b}[5]):%.10e) $(f_TT{b}:%.8f) $(v_v:%.8f)\"",
                f"unfix SS{b}", f"unfix TT{b}"]
    return out


def green_kubo(density: float, kT: float, r_cut: float, dt: float = 0.005, every: int = 5,
               **kwargs) -> list[float]:
    """eta of each block of :func:`green_kubo_commands` [m/(sigma tau)]: V / (kT_block)
    x (every dt) x the mean of the three integrals (trap sums lags in units of the sampling
    interval)."""
    with tempfile.TemporaryDirectory(prefix="nanorheo-lammps-gk-") as tmp:
        log = run_commands(green_kubo_commands(density, kT, r_cut, dt=dt, every=every,
                                               **kwargs), Setting(1, 1, None), tmp,
                           timeout=7200)
    etas = []
    for line in log.splitlines():
        m = _GK_BLOCK.match(line.strip())
        if m:
            sxy, sxz, syz, temp, vol = (float(g) for g in m.groups())
            etas.append(vol / temp * every * dt * (sxy + sxz + syz) / 3.0)
    return etas
