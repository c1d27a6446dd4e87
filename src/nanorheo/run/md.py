"""One explicit-solvent MD run from an ``[md]`` input (:mod:`nanorheo.io.md_config`): an LJ
liquid, or the report's nanoparticle suspension in explicit LJ solvent or its implicit twin.

Phases, in steps: relax (capped Langevin), NPT (explicit suspensions: T = 1, P = 0.1), the
equilibration and the production with ``md.method``. The production measures block means of
the thermodynamics, the nanoparticles' MSD and D (Yeh–Hummer corrected with eta_s), g_nn(r) and
g_ns(r) (or the solvent's g(r)), and on request the Green–Kubo viscosity. ``run(config, out)``
writes log.csv, trajectory.gsd (nanoparticle diameters 2a), rdf.csv, msd.csv and results.json.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import nanorheo
from nanorheo import force, md, nlist
from nanorheo.analysis.blocks import block_mean
from nanorheo.analysis.msd import diffusion_from_msd, msd
from nanorheo.analysis.rdf import first_peak, rdf_frame
from nanorheo.health import HealthMonitor
from nanorheo.io.files import atomic_write_json
from nanorheo.io.md_config import (
    NPT_TAU,
    NPT_TAU_P,
    REPORT_SOLVENT_VISCOSITY,
    SKIN_LJ,
    SKIN_SUSPENSION,
    MDConfig,
)
from nanorheo.md.build import lj_liquid, suspension
from nanorheo.md.health import md_checks
from nanorheo.md.thermo import StressCorrelation, thermo
from nanorheo.operation import Operation
from nanorheo.run.common import execute, fingerprint, prepare_output
from nanorheo.simulation import Simulation
from nanorheo.theory.periodic import yeh_hummer
from nanorheo.trigger import Periodic

#: Langevin damping of the relax phase [tau] (LAMMPS' shared build input: 0.5)
RELAX_DAMP = 0.5
#: the LJ solvent's A_ss in pair_style colloid: A / 36 = 4 epsilon
SOLVENT_HAMAKER = 144.0
#: GSD diameter of an LJ atom [sigma]
LJ_DIAMETER = 1.0
#: the reach of g_ns beyond the radius [sigma]
G_NS_REACH = 10.0


def build_state(config: MDConfig):
    m = config.md
    if not config.suspension:
        s = m.solvent
        return lj_liquid(s.density, (s.cells,) * 3, m.kT, seed=config.seed)
    n = m.nanoparticles
    density = None if config.implicit else m.solvent.density
    return suspension(n.radius, n.count, n.volume_fraction, density, m.kT, seed=config.seed)


def build_forces(config: MDConfig) -> list:
    """LJ (pure solvent) or pair_style colloid per type pair (nanoparticles), shifted."""
    m = config.md
    s = m.solvent
    mode = "shift" if s.shift else "none"
    if not config.suspension:
        lj = force.LJ(nlist.Multi(buffer=SKIN_LJ), default_r_cut=s.r_cut, mode=mode,
                      tail=s.tail)
        lj.params[("lj", "lj")] = dict(epsilon=1.0, sigma=1.0)
        return [lj]
    n = m.nanoparticles
    col = force.Colloid(nlist.Multi(buffer=SKIN_SUSPENSION), mode=mode)
    col.params[("np", "np")] = dict(A=n.A_nn, sigma=1.0)
    col.r_cut[("np", "np")] = n.pair_cut
    if not config.implicit:
        col.params[("solvent", "solvent")] = dict(A=SOLVENT_HAMAKER, sigma=1.0)
        col.r_cut[("solvent", "solvent")] = s.r_cut
        col.params[("solvent", "np")] = dict(A=n.A_ns, sigma=1.0)
        col.r_cut[("solvent", "np")] = n.solvent_cut
    return [col]


def phases(config: MDConfig) -> list[tuple[str, int]]:
    """(name, first step) of each phase: relax, npt, run (the equilibration and the
    production, both with ``md.method``)."""
    relax = config.md.prepare.relax_steps
    return [("relax", 0), ("npt", relax), ("run", relax + config.npt_steps)]


def phase_methods(config: MDConfig, phase: str) -> list:
    m = config.md
    damp = m.nanoparticles.stokes_damp if config.implicit else RELAX_DAMP
    if phase == "relax":
        return [md.methods.Langevin(m.kT, damp, limit=m.prepare.limit)]
    if phase == "npt":
        return [md.methods.NPT(m.kT, m.prepare.pressure, NPT_TAU, NPT_TAU_P)]
    k = m.method
    if config.implicit:
        cls = md.methods.BAOAB if k.kind == "baoab" else md.methods.Langevin
        return [cls(m.kT, m.nanoparticles.stokes_damp)]
    return {"langevin": lambda: [md.methods.Langevin(m.kT, k.damp)],
            "baoab": lambda: [md.methods.BAOAB(m.kT, k.damp)],
            "nose-hoover": lambda: [md.methods.NoseHoover(m.kT, k.tau)],
            "nve": lambda: [md.methods.NVE()]}[k.kind]()


class Production(Operation):
    """The production's samples: thermodynamics every ``sample_every`` steps into block sums;
    the nanoparticles' unwrapped positions every ``msd_every`` (with explicit solvent relative
    to the whole system's centre of mass, which a Langevin bath on every atom lets wander:
    its MSD grows as 3 kT t^2 / M, then 6 kT damp t / M, i.e. 0.008 sigma^2/tau for 12 000
    atoms at damp 100, as large as the nanoparticles' D); g(r) frames every
    ``rdf_every`` summed per block, with the closest nanoparticle pair seen. Keeps the phase
    whose method states the integrator holds (see :meth:`MDRun.advance`)."""

    name = "production"

    def __init__(self, config: MDConfig, start: int):
        r, ms = config.run, config.md.measure
        self.every = math.gcd(r.sample_every, ms.msd_every, ms.rdf_every)
        super().__init__(Periodic(self.every, start))
        self.config, self.start = config, int(start)
        self.block_steps = r.production_steps // r.blocks
        self.thermo_sums = np.zeros((r.blocks, 4))  # T, U/N, P, samples
        self.rdf_sums: np.ndarray | None = None     # (blocks, 2, bins), frames per block
        self.rdf_frames = np.zeros(r.blocks)
        self.r = None
        self.positions: list[np.ndarray] = []       # nanoparticles, unwrapped, in id order
        self.closest = math.inf
        self.phase = -1

    def _block(self, timestep: int) -> int:
        return min((timestep - self.start - 1) // self.block_steps, len(self.rdf_frames) - 1)

    def act(self, sim, timestep: int) -> None:
        if timestep == self.start:
            return  # the production's samples are of its steps
        r, ms, st = self.config.run, self.config.md.measure, sim.state
        b = self._block(timestep)
        since = timestep - self.start
        if since % r.sample_every == 0:
            t = thermo(st, sim.operations.integrator)
            self.thermo_sums[b] += (t["temperature"], t["potential_energy"] / st.N,
                                    t["pressure"], 1.0)
        nps = np.flatnonzero(st.typeid == _np_type(st)) if self.config.suspension else None
        if nps is not None and since % ms.msd_every == 0:
            order = nps[np.argsort(st.ids[nps])]
            x = st.unwrapped_positions()
            sample = x[order]
            if not self.config.implicit:  # relative to the centre of mass: a bath on every
                m = st.masses             # atom lets the whole system drift (D = kT damp/M)
                sample = sample - (m @ x) / m.sum()
            self.positions.append(sample)
        if since % ms.rdf_every == 0:
            self._rdf(st, nps, b)

    def _rdf(self, st, nps, b: int) -> None:
        box, bins = st.box, self.config.md.measure.rdf_bins
        x = st.box.wrapped(st.positions)
        half = 0.4999 * min(box.lengths)
        if nps is None:
            self.r, g = rdf_frame(x, box, half, bins)
            gs = [g, np.zeros_like(g)]
        else:
            xn = x[nps]
            self.r, g_nn = rdf_frame(xn, box, half, bins)
            solvent = np.flatnonzero(st.typeid != _np_type(st))
            g_ns = np.zeros_like(g_nn)
            if len(solvent):
                reach = min(half, self.config.md.nanoparticles.radius + G_NS_REACH)
                r_ns, g_part = rdf_frame(x[solvent], box, reach, bins, query=xn)
                g_ns = np.interp(self.r, r_ns, g_part, right=np.nan)
            gs = [g_nn, g_ns]
            d = xn[:, None, :] - xn[None, :, :]
            d -= box.lengths * np.round(d / box.lengths)
            r2 = (d * d).sum(axis=2)
            np.fill_diagonal(r2, np.inf)
            self.closest = min(self.closest, float(np.sqrt(r2.min())))
        if self.rdf_sums is None:
            self.rdf_sums = np.zeros((len(self.rdf_frames), 2, bins))
        self.rdf_sums[b] += np.nan_to_num(np.array(gs), nan=0.0)
        self.rdf_frames[b] += 1

    def state_dict(self) -> dict:
        out = {"thermo_sums": self.thermo_sums, "rdf_frames": self.rdf_frames,
               "closest": self.closest, "phase": self.phase,
               "positions": np.array(self.positions) if self.positions else np.zeros(0)}
        if self.rdf_sums is not None:
            out.update({"rdf_sums": self.rdf_sums, "r": self.r})
        return out

    def load_state_dict(self, state: dict) -> None:
        self.thermo_sums = np.array(state["thermo_sums"], dtype=np.float64)
        self.rdf_frames = np.array(state["rdf_frames"], dtype=np.float64)
        self.closest, self.phase = float(state["closest"]), int(state["phase"])
        pos = np.asarray(state["positions"])
        self.positions = list(pos) if pos.size else []
        if "rdf_sums" in state:
            self.rdf_sums = np.array(state["rdf_sums"], dtype=np.float64)
            self.r = np.array(state["r"], dtype=np.float64)


def _np_type(state) -> int:
    return next(k for k, s in enumerate(state.species) if s.name == "np")


@dataclass
class MDRun:
    """A built MD run and handles to its measuring operations."""

    config: MDConfig
    sim: Simulation
    integrator: md.Integrator
    production: Production
    health: HealthMonitor
    stress: StressCorrelation | None = None
    phase_starts: list = field(default_factory=list)
    point_diameter: float = LJ_DIAMETER
    description: str = "MD"

    @property
    def total_steps(self) -> int:
        return self.production.start + self.config.run.production_steps

    def phase_at(self, timestep: int) -> int:
        """Index of the phase step ``timestep + 1`` belongs to (the step about to be made)."""
        k = 0
        for i, (_, start) in enumerate(self.phase_starts):
            if timestep >= start:
                k = i
        return k

    def _enter(self, k: int) -> None:
        integ = self.integrator
        integ.methods = phase_methods(self.config, self.phase_starts[k][0])
        if self.production.phase != k:
            integ.discard_method_states()  # the checkpoint's are of another phase
        if integ._state is not None:
            integ.select(self.sim.state)
        self.production.phase = k

    def advance(self, steps: int, progress: bool | None = None) -> None:
        """``steps`` steps through the phases, each with its own methods (none: the
        integrator is bound all the same, so the results read a computed state)."""
        sim, end = self.sim, self.sim.timestep + steps
        if steps == 0:
            self._enter(self.phase_at(sim.timestep))
            sim.run(0, progress=False)
        while sim.timestep < end:
            k = self.phase_at(sim.timestep)
            if k != self.production.phase or self.integrator._state is None:
                self._enter(k)
            nxt = (self.phase_starts[k + 1][1] if k + 1 < len(self.phase_starts)
                   else self.total_steps)
            n = min(end, max(nxt, sim.timestep + 1)) - sim.timestep
            sim.run(n, progress=progress,
                    description=f"{self.description}: {self.phase_starts[k][0]}")

    def log_writer(self, path: Path):
        from nanorheo.io.table import ThermoLog

        return ThermoLog(path, self.config.run.log_every)

    def results(self, status: str = "complete") -> dict:
        return results(self, status)

    def write_outputs(self, out: Path, res: dict) -> None:
        write_outputs(self, out, res)


def build(config: MDConfig, threads: int | None = None) -> MDRun:
    """The state, forces, integrator and measuring operations of ``config``."""
    state = build_state(config)
    starts, r = phases(config), config.run
    integ = md.Integrator(config.dt, methods=phase_methods(config, "relax"),
                          forces=build_forces(config), virial_tensor=True)
    sim = Simulation(state, seed=config.seed, threads=threads)
    sim.operations.integrator = integ
    start = starts[-1][1] + r.equilibration_steps
    production = Production(config, start)
    sim.operations.computes.append(production)
    stress = None
    ms = config.md.measure
    if ms.green_kubo:
        stress = StressCorrelation(integ, ms.green_kubo_every, r.production_steps // r.blocks,
                                   start=start + ms.green_kubo_every)
        sim.operations.computes.append(stress)
    kind = config.md.method.kind
    checks = md_checks(integ, config.md.kT, start,
                       thermostatted=config.implicit or kind != "nve",
                       conserving=not config.implicit and kind in ("nve", "nose-hoover"))
    health = HealthMonitor(checks, r.health_every)
    sim.operations.computes.append(health)
    what = ("implicit-solvent suspension" if config.implicit else
            "suspension" if config.suspension else "LJ liquid")
    return MDRun(config, sim, integ, production, health, stress, starts, description=what)


def state_hash(job: MDRun) -> str:
    """sha256 (16 hex digits) of positions, velocities, images in id order, the box and the
    step: equal hashes, equal runs."""
    st = job.sim.state
    order = st.order_by_id()
    h = hashlib.sha256()
    for a in (st.positions[order], st.velocities[order], st.images[order], st.box.lengths):
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(str(job.sim.timestep).encode())
    return h.hexdigest()[:16]


def _measured(value: float, stderr: float, units: str) -> dict:
    return {"value": float(value), "stderr": float(stderr), "units": units}


def results(job: MDRun, status: str = "complete") -> dict:
    """Inputs, version, seed, wall time, the health report and every measured quantity
    (value, stderr over blocks, units)."""
    sim, cfg, prod = job.sim, job.config, job.production
    health = job.health.report(sim)
    if status == "complete" and health["status"] != "ok":
        status = "warning"
    st = sim.state
    out = {"status": status, "fingerprint": fingerprint(cfg),
           "nanorheo_version": nanorheo.__version__, "seed": sim.seed, "threads": sim.threads,
           "wall_s": sim.wall_time, "steps": sim.timestep, "particles": st.N,
           "particle_steps_per_s": st.N * sim.timestep / max(sim.wall_time, 1e-12),
           "dt": cfg.dt, "inputs": cfg.model_dump(mode="json"),
           "phases": {name: s for name, s in job.phase_starts},
           "final_state": {"temperature": st.temperature(), "box": st.box.lengths.tolist(),
                           "momentum": st.momentum().tolist(), "hash": state_hash(job),
                           "neighbour_builds": getattr(job.integrator.nlist, "builds", 0)},
           "health": health, "measured": {}}
    m = out["measured"]
    done = prod.thermo_sums[:, 3] > 0
    if done.sum() >= 2:
        means = prod.thermo_sums[done, :3] / prod.thermo_sums[done, 3:4]
        for k, (name, units) in enumerate((("temperature", "epsilon"),
                                           ("potential_energy_per_particle", "epsilon"),
                                           ("pressure", "epsilon/sigma^3"))):
            m[name] = _measured(*block_mean(means[:, k]), units)
        m["blocks"] = int(done.sum())
    volume = st.box.volume
    n_solvent = int((st.typeid != _np_type(st)).sum()) if cfg.suspension else st.N
    m["solvent_density"] = _measured(n_solvent / volume, 0.0, "1/sigma^3")
    if cfg.suspension:
        _suspension_results(job, out)
    elif job.stress is not None and len(job.stress.blocks) >= 2:
        eta = job.stress.viscosity(volume, cfg.md.kT, cfg.md.measure.green_kubo_t_max)
        m["viscosity_green_kubo"] = _measured(*eta, "m/(sigma tau)")
    if prod.rdf_sums is not None:
        peaks = _peaks(prod)
        m.update(peaks)
    return out


def _peaks(prod: Production) -> dict:
    """First-peak position and height of each g(r), with block errors."""
    used = prod.rdf_frames > 0
    g = prod.rdf_sums[used] / prod.rdf_frames[used, None, None]
    names = ("g_nn", "g_ns") if prod.config.suspension else ("g", None)
    out = {}
    for k, name in enumerate(names):
        if name is None or not g[:, k].any():
            continue
        per_block = np.array([first_peak(prod.r, gb) for gb in g[:, k]])
        whole = first_peak(prod.r, g[:, k].mean(axis=0))
        err_r = block_mean(per_block[:, 0])[1] if len(g) >= 2 else float("nan")
        err_h = block_mean(per_block[:, 1])[1] if len(g) >= 2 else float("nan")
        out[f"{name}_peak_position"] = _measured(whole[0], err_r, "sigma")
        out[f"{name}_peak_height"] = _measured(whole[1], err_h, "")
    return out


def _suspension_results(job: MDRun, out: dict) -> None:
    cfg, prod, st = job.config, job.production, job.sim.state
    n = cfg.md.nanoparticles
    kT = cfg.md.kT
    L = float(st.box.Lx)
    phi = n.count * 4.0 / 3.0 * math.pi * n.radius**3 / st.box.volume
    eta = REPORT_SOLVENT_VISCOSITY
    d0 = kT / (6.0 * math.pi * eta * n.radius)
    out["suspension"] = {"volume_fraction": phi, "nanoparticles": n.count, "box_edge": L,
                         "stokes_einstein_no_slip": d0,
                         "stokes_einstein_slip": 1.5 * d0,
                         "solvent_viscosity_reference": eta,
                         "closest_pair": prod.closest}
    m = out["measured"]
    m["closest_pair_distance"] = _measured(prod.closest, 0.0, "sigma")
    x = np.array(prod.positions)
    r = cfg.run
    frames_per_block = r.production_steps // r.blocks // cfg.md.measure.msd_every
    blocks = len(x) // max(frames_per_block, 1)
    if blocks >= 2 and frames_per_block >= 10:
        dt = cfg.md.measure.msd_every * cfg.dt
        lo, hi = cfg.md.measure.msd_fit
        lags = np.arange(frames_per_block) * dt
        t_min, t_max = lo * lags[-1], hi * lags[-1]
        values = []
        for b in range(blocks):
            part = x[b * frames_per_block:(b + 1) * frames_per_block]
            max_lag = int(math.ceil(t_max / dt))
            values.append(diffusion_from_msd(lags[:max_lag + 1], msd(part, max_lag), t_min,
                                             t_max))
        d, err = block_mean(values)
        m["diffusion"] = _measured(d, err, "sigma^2/tau")
        m["diffusion_fit_window"] = _measured(t_min, t_max, "tau (value: t_min, stderr: t_max)")
        if not cfg.implicit:
            corrected = yeh_hummer(d, kT, eta, L)
            m["diffusion_yeh_hummer"] = _measured(corrected, err, "sigma^2/tau")
            m["diffusion_over_stokes_einstein"] = _measured(corrected / d0, err / d0, "")
        else:
            m["diffusion_over_stokes_einstein"] = _measured(d / d0, err / d0, "")


def write_outputs(job: MDRun, out: Path, res: dict) -> None:
    """rdf.csv, msd.csv and results.json (atomic)."""
    from nanorheo.io.table import write_table

    prod = job.production
    if prod.rdf_sums is not None and prod.rdf_frames.sum() > 0:
        used = prod.rdf_frames > 0
        g = prod.rdf_sums[used] / prod.rdf_frames[used, None, None]
        mean = g.mean(axis=0)
        err = (g.std(axis=0, ddof=1) / math.sqrt(len(g)) if len(g) >= 2
               else np.full_like(mean, np.nan))
        if job.config.suspension:  # g_ns is measured out to radius + G_NS_REACH only
            beyond = prod.r > job.config.md.nanoparticles.radius + G_NS_REACH
            mean[1, beyond] = err[1, beyond] = np.nan
        cols = ({"r": prod.r, "g_nn": mean[0], "g_nn_stderr": err[0], "g_ns": mean[1],
                 "g_ns_stderr": err[1]} if job.config.suspension else
                {"r": prod.r, "g": mean[0], "g_stderr": err[0]})
        write_table(out / "rdf.csv", cols)
    if len(prod.positions) >= 3:
        x = np.array(prod.positions)
        lags = min(len(x) - 1, 2 * job.config.run.production_steps // job.config.run.blocks
                   // job.config.md.measure.msd_every)
        write_table(out / "msd.csv", {"t": np.arange(lags + 1) * job.config.md.measure.msd_every
                                      * job.config.dt, "msd": msd(x, lags)})
    atomic_write_json(out / "results.json", res)


def run(config: MDConfig, out: str | Path | None = None, threads: int | None = None,
        progress: bool | None = None, fresh: bool = False,
        checkpoint_every: int | None = None, max_steps: int | None = None) -> dict:
    """Run ``config`` into ``out`` (resuming from its checkpoint unless ``fresh``): see
    :func:`nanorheo.run.common.execute`."""
    fp = fingerprint(config)
    out = prepare_output(out, fp, fresh)
    job = build(config, threads)
    return execute(job, config.run, out, fp, config.seed, progress=progress, fresh=fresh,
                   checkpoint_every=checkpoint_every, max_steps=max_steps)
