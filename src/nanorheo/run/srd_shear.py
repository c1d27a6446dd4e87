"""One SRD run from a Config: Müller-Plathe viscosity of the pure SRD fluid or of a colloid
suspension (``[colloids]``: relative viscosity eta / eta_s, eta_s from SRD kinetic theory).

``run(config, out)`` builds the simulation, resumes from ``out/checkpoint.npz`` when present,
runs with a progress bar, and writes log.csv, trajectory.gsd, profile.csv, profile.png and
results.json into ``out``. With ``out=None`` nothing is written and the results are returned.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

import nanorheo
from nanorheo.analysis.blocks import block_mean
from nanorheo.analysis.profiles import SlabProfile
from nanorheo.analysis.viscosity import (
    BlockViscosity,
    CouetteViscosity,
    LeesEdwardsViscosity,
    Measured,
    MullerPlatheViscosity,
    PairStressShare,
    branch_windows,
)
from nanorheo.core.box import Box
from nanorheo.force import WCAExpand
from nanorheo.health import HealthMonitor
from nanorheo.io.config import Config
from nanorheo.io.files import atomic_write_json
from nanorheo.md.build import random_packing, volume_fraction
from nanorheo.nlist import Cell
from nanorheo.run.common import execute, fingerprint, prepare_output
from nanorheo.simulation import Simulation
from nanorheo.srd import SRDIntegrator, theory
from nanorheo.srd.build import fluid_around, random_fluid
from nanorheo.srd.colloids import COLLOID_TYPE, colloid_state
from nanorheo.srd.coupled import ColloidSRDIntegrator
from nanorheo.srd.health import srd_checks
from nanorheo.srd.lees_edwards import ProfileThermostat
from nanorheo.srd.shear import MullerPlathe
from nanorheo.srd.walls import Walls
from nanorheo.theory.suspension import einstein_batchelor, krieger_dougherty


@dataclass
class ShearRun:
    """A built simulation and handles to its measuring operations."""

    config: Config
    sim: Simulation
    integrator: SRDIntegrator
    swapper: MullerPlathe | None
    profile: SlabProfile | None
    viscosity: BlockViscosity | None
    coupled: ColloidSRDIntegrator | None = None
    #: the colloids' pair forces' share of eta (sheared suspensions with a pair potential)
    pair_stress: PairStressShare | None = None
    #: the run's health checks (:mod:`nanorheo.health`)
    health: HealthMonitor | None = None

    @property
    def total_steps(self) -> int:
        r = self.config.run
        return r.equilibration_steps + r.production_steps

    @property
    def description(self) -> str:
        return "suspension shear" if self.coupled is not None else "SRD shear"

    def advance(self, steps: int, progress: bool | None = None) -> None:
        self.sim.run(steps, progress=progress, description=self.description)

    def log_writer(self, path: Path):
        from nanorheo.io.table import LogWriter

        return LogWriter(path, self.config.run.log_every, self.swapper)

    def results(self, status: str = "complete") -> dict:
        return results(self, status)

    def write_outputs(self, out: Path, res: dict) -> None:
        write_outputs(self, out, res)


def build(config: Config, threads: int | None = None) -> ShearRun:
    """Build the state, integrator and operations described by ``config``."""
    s, c, col = config.system, config.srd, config.colloids
    sheared = config.shear.method == "lees-edwards"
    box = Box(*(n * s.a0 for n in s.cells), shear_rate=config.shear.shear_rate if sheared else 0.0)
    if col is None:
        state = random_fluid(box, s.density, kT=s.kT, mass=s.mass, a0=s.a0, seed=config.seed,
                             flow=s.flow)
    else:
        centers = random_packing(box, col.radius, phi=col.volume_fraction, seed=config.seed)
        state = fluid_around(box, centers, np.full(len(centers), col.radius), s.density,
                             kT=s.kT, mass=s.mass, a0=s.a0, seed=config.seed, flow=s.flow)
    sim = Simulation(state, seed=config.seed, threads=threads)
    sh, r = config.shear, config.run
    walls = None
    if sh.method == "couette":
        walls = Walls(-0.5 * sh.wall_velocity, 0.5 * sh.wall_velocity,
                      virtual_density=round(s.density))
    cell_thermostat = "none" if c.thermostat == "profile" else c.thermostat
    integ = SRDIntegrator(dt=config.dt, a0=s.a0, rule=c.rule, alpha=c.alpha, shift=c.shift,
                          thermostat=cell_thermostat, kT=s.kT, collision_period=c.collision_period,
                          sort_every=c.sort_every, walls=walls,
                          angular_momentum=c.angular_momentum)
    coupled = None
    if col is not None:
        coupled = _colloid_integrator(config, integ, centers)
        sim.operations.integrator = coupled
    else:
        sim.operations.integrator = integ
    swapper = profile = visc = thermostat = None
    if sh.method != "none":
        profile = SlabProfile(sh.slabs, r.sample_every, r.equilibration_steps,
                              r.production_steps // r.blocks)
        sim.operations.computes.append(profile)
    if sh.method == "muller-plathe":
        swapper = MullerPlathe(sh.swap_period, sh.swaps, sh.slabs)
        visc = MullerPlatheViscosity(swapper, profile, exclude=sh.exclude)
        sim.operations.updaters.append(swapper)
    elif sh.method == "couette":
        visc = CouetteViscosity(integ, profile, exclude=sh.exclude)
    elif sh.method == "lees-edwards":
        visc = LeesEdwardsViscosity(integ, profile, r.sample_every, coupled)
        if c.thermostat == "profile":
            thermostat = ProfileThermostat(s.kT, sh.shear_rate)
            sim.operations.updaters.append(thermostat)
    if visc is not None:
        sim.operations.computes.append(visc)
    pair_stress = None
    if coupled is not None and coupled.potential is not None and sh.method in (
            "muller-plathe", "lees-edwards"):
        windows = (branch_windows(sh.slabs, sh.exclude, box.lengths)
                   if sh.method == "muller-plathe" else None)
        pair_stress = PairStressShare(coupled, visc, windows)
        sim.operations.computes.append(pair_stress)
    checks = srd_checks(integ, box, s.kT, sh.slabs if sh.method != "none" else 1,
                        r.equilibration_steps, thermostat=thermostat,
                        viscosity=visc if sh.method == "lees-edwards" else None, coupled=coupled)
    health = HealthMonitor(checks, r.health_every)
    sim.operations.computes.append(health)  # last: it reads what the others measured
    return ShearRun(config, sim, integ, swapper, profile, visc, coupled, pair_stress, health)


def _colloid_integrator(config: Config, srd: SRDIntegrator,
                        centers: np.ndarray) -> ColloidSRDIntegrator:
    """Colloids at ``centers`` at rest, mass from the density ratio, WCA of the surface gap."""
    s, col = config.system, config.colloids
    n = len(centers)
    rho = s.density * s.mass / s.a0**3  # solvent mass density
    mass = col.density_ratio * rho * 4.0 / 3.0 * math.pi * col.radius**3
    colloids = colloid_state(centers, np.zeros((n, 3)) + np.asarray(s.flow), np.zeros((n, 3)),
                        col.radius, mass)
    potential = None
    if col.potential == "wca-expand":
        reach = (2.0 ** (1.0 / 6.0) - 1.0) * col.range  # the surface gap where U reaches 0
        potential = WCAExpand(Cell(buffer=0.3 * col.radius))
        potential.params[(COLLOID_TYPE, COLLOID_TYPE)] = dict(epsilon=col.epsilon * s.kT,
                                                              sigma=col.range)
        potential.r_cut[(COLLOID_TYPE, COLLOID_TYPE)] = 2.0 * col.radius + reach
    return ColloidSRDIntegrator(srd, colloids, potential, md_steps=col.md_steps, rule=col.rule,
                                inside=col.inside, virtual=col.virtual,
                                virtual_density_ratio=col.virtual_density_ratio)


def relative_viscosity_theory(phi: float) -> dict:
    """Reference eta/eta_s of hard spheres (:mod:`nanorheo.theory.suspension`):
    Einstein–Batchelor, and Krieger–Dougherty for phi_c = 0.58 and 0.64."""
    return {"einstein_batchelor": einstein_batchelor(phi),
            "krieger_dougherty_0.58": float(krieger_dougherty(phi, 0.58)),
            "krieger_dougherty_0.64": float(krieger_dougherty(phi, 0.64))}


def srd_theory(config: Config) -> theory.SRDTransport:
    s, c = config.system, config.srd
    return theory.transport(s.density, config.dt * c.collision_period, alpha=c.alpha,
                            rule=c.rule, a0=s.a0, kT=s.kT, mass=s.mass,
                            angular_momentum=c.angular_momentum)


def results(job: ShearRun, status: str = "complete") -> dict:
    """Every measured quantity (value, stderr, units) plus inputs, version, seed, wall time,
    the health report; ``status`` one of :data:`nanorheo.run.common.STATUSES` ("complete"
    becomes "warning" when a health check warns)."""
    sim, cfg = job.sim, job.config
    th = srd_theory(cfg)
    health = job.health.report(sim) if job.health is not None else None
    if status == "complete" and health is not None and health["status"] != "ok":
        status = "warning"
    out = {
        "status": status,
        "fingerprint": fingerprint(cfg),
        "nanorheo_version": nanorheo.__version__,
        "seed": sim.seed,
        "threads": sim.threads,
        "wall_s": sim.wall_time,
        "steps": sim.timestep,
        "particles": sim.state.N,
        "particle_steps_per_s": sim.state.N * sim.timestep / max(sim.wall_time, 1e-12),
        "dt": cfg.dt,
        "inputs": cfg.model_dump(mode="json"),
        "theory": th.to_dict(),
        "final_state": {"kT": sim.state.temperature(),
                        "momentum": sim.state.momentum().tolist(), "hash": state_hash(job)},
        "health": health,
        "measured": {},
    }
    if job.coupled is not None:
        c = job.coupled
        out["final_state"].update({
            "momentum": (sim.state.momentum() + c.colloids.momentum()).tolist(),
            "colloid_kT": c.colloids.translational_temperature(), "bounces": c.bounces,
            "pushed_out": c.pushed})
    if job.viscosity is not None and len(job.viscosity.flux) >= 2:
        v = job.viscosity
        eta = v.viscosity()
        rate = Measured(*block_mean(v.shear_rate), "1/tau")
        flux = Measured(*block_mean(v.flux), "m/(a0 tau^2)")
        out["measured"].update({
            "viscosity": eta.to_dict(),
            "shear_rate": rate.to_dict(),
            "momentum_flux": flux.to_dict(),
            "blocks": len(v.flux),
        })
        if job.swapper is not None:
            out["swaps"] = {"events": job.swapper.events, "missed": job.swapper.missed}
        rel = Measured(eta.value / th.eta, eta.stderr / th.eta, "").to_dict()
        if job.coupled is None:
            out["measured"]["viscosity_over_theory"] = rel
        else:
            phi = volume_fraction(sim.state.box, job.coupled.colloids.radius)
            out["measured"]["relative_viscosity"] = rel
            out["suspension"] = {"phi": phi, "colloids": len(job.coupled.colloids.radius),
                                 "eta_solvent_theory": th.eta,
                                 **relative_viscosity_theory(phi)}
        if job.pair_stress is not None:
            pair = job.pair_stress.viscosity()
            out["measured"]["pair_viscosity"] = pair.to_dict()
            out["measured"]["pair_share"] = job.pair_stress.share().to_dict()
            out["suspension"]["pair_relative_viscosity"] = Measured(
                pair.value / th.eta, pair.stderr / th.eta, "").to_dict()
        if isinstance(v, LeesEdwardsViscosity):
            out["measured"].update({k: q.to_dict() for k, q in v.parts().items()})
            slope = [np.polyfit(job.profile.centers, b, 1)[0] for b in job.profile.blocks]
            out["measured"]["profile_shear_rate"] = Measured(*block_mean(slope),
                                                             "1/tau").to_dict()
        if isinstance(v, CouetteViscosity):
            for side in ("slip_bottom", "slip_top"):
                out["measured"][side] = Measured(*block_mean(getattr(v, side)),
                                                 "a0/tau").to_dict()
    return out


def write_outputs(job: ShearRun, out: Path, res: dict) -> None:
    """profile.csv, profile.png and results.json (atomic)."""
    from nanorheo.analysis.plots import profile_plot
    from nanorheo.io.table import write_table

    if job.profile is not None and job.profile.blocks:
        z = job.profile.centers
        v, err = job.profile.mean_profile()
        write_table(out / "profile.csv", {"z": z, "v_x": v, "stderr": err})
        n, h, ex = len(v), len(v) // 2, job.config.shear.exclude
        if job.config.shear.method == "couette":
            fits = [np.arange(ex, n - ex)]
        elif job.config.shear.method == "lees-edwards":
            fits = [np.arange(n)]
        else:
            fits = [np.arange(1 + ex, h - ex), np.arange(h + 1 + ex, n - ex)]
        lines = []
        for idx in fits:
            p = np.polyfit(z[idx], v[idx], 1)
            lines.append((z[idx], np.polyval(p, z[idx])))
        m = res["measured"].get("viscosity")
        title = (f"eta = {m['value']:.4g} ± {m['stderr']:.2g} (theory {res['theory']['eta']:.4g})"
                 if m else "velocity profile")
        rel = res["measured"].get("relative_viscosity")
        if rel:
            sus = res["suspension"]
            title = (f"phi = {sus['phi']:.3f}: eta/eta_s = {rel['value']:.3f} ± "
                     f"{rel['stderr']:.2g} (Einstein–Batchelor {sus['einstein_batchelor']:.3f})")
        profile_plot(out / "profile.png", z, v, err, title, lines)
    atomic_write_json(out / "results.json", res)


def state_hash(job: ShearRun) -> str:
    """sha256 (16 hex digits) of the state in id order (SRD positions, velocities, images;
    colloid positions, velocities, angular velocities) and the step: equal hashes, equal runs."""
    st = job.sim.state
    order = st.order_by_id()
    h = hashlib.sha256()
    arrays = [st.positions[order], st.velocities[order], st.images[order]]
    if job.coupled is not None:
        c = job.coupled.colloids
        arrays += [c.positions, c.velocities, c.angular_velocities]
    for a in arrays:
        h.update(np.ascontiguousarray(a).tobytes())
    h.update(str(job.sim.timestep).encode())
    return h.hexdigest()[:16]


def run(config: Config, out: str | Path | None = None, threads: int | None = None,
        progress: bool | None = None, fresh: bool = False,
        checkpoint_every: int | None = None, max_steps: int | None = None) -> dict:
    """Run the measurement; resume from ``out/checkpoint.npz`` unless ``fresh``.

    ``max_steps``: stop after that many steps of this call (status ``partial``; the same call
    again continues). Health warnings go to stderr (the progress line) and ``out/run.log``; a
    check past its stop bound ends the run with :class:`~nanorheo.core.errors.SimulationError`
    and keeps the last checkpoint (:func:`nanorheo.run.common.execute`).
    """
    fp = fingerprint(config)
    out = prepare_output(out, fp, fresh)
    job = build(config, threads)
    return execute(job, config.run, out, fp, config.seed, progress=progress, fresh=fresh,
                   checkpoint_every=checkpoint_every, max_steps=max_steps)
