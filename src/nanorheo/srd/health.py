"""The health checks of SRD runs (solvent, colloids, Lees–Edwards energy budget).

Bounds are stated once, here and in ``docs/health.md``. Temperatures are peculiar, so an
imposed or measured shear flow is not counted as heat: the solvent's velocities relative to
their slab's mean (``slabs`` slabs along z; 3 degrees of freedom per slab removed), the
colloids' relative to the solvent's slab means averaged over every sample so far (the steady
flow: an instantaneous slab mean carries its own thermal noise, kT / (m N_slab) per
component, which would read as ~17 % of a colloid's kT in the default suspension).
"""

from __future__ import annotations

import math

import numpy as np

from nanorheo.analysis._kernels import particle_summary
from nanorheo.health import SIGMAS, Check, Conserved, Drift, Finite, Gauge, MeanNear, Reading
from nanorheo.srd.colloids import COLLOID_TYPE

#: relative deviation of a mean temperature from its target: warn, stop
TEMPERATURE_WARN, TEMPERATURE_STOP = 0.02, 0.5
#: colloid temperature (few particles, each coupled only through its surface): warn, stop
COLLOID_TEMPERATURE_WARN, COLLOID_TEMPERATURE_STOP = 0.1, 1.0
#: temperature drift over the production, relative to the target: warn, stop
DRIFT_WARN, DRIFT_STOP = 0.02, 0.5
#: total momentum change / sqrt(N m kT) (conserved to rounding): warn, stop
MOMENTUM_WARN, MOMENTUM_STOP = 1e-8, 1e-3
#: total energy change / energy (pure SRD, no thermostat: conserved to rounding): warn, stop
ENERGY_WARN, ENERGY_STOP = 1e-9, 1e-3
#: |heat the thermostat took out / work the shear did - 1| (Lees–Edwards): warn, stop (the
#: stop less SIGMAS relative errors of eta, which are large early in a run)
BUDGET_WARN, BUDGET_STOP = 0.05, 0.5
#: SRD particles pushed out of colloids per bounce: warn, stop
PUSH_OUT_WARN, PUSH_OUT_STOP = 1e-3, 0.05
#: SRD particles outside the box: stop beyond this share of all
LOST_STOP_SHARE = 1e-4
#: the largest colloid pair energy seen, above its contact value [kT]: warn, stop
PAIR_ENERGY_WARN, PAIR_ENERGY_STOP = 20.0, 1000.0


class SolventSummary:
    """What the solvent's checks read, from one pass over the particles per sample
    (:func:`nanorheo.analysis._kernels.particle_summary`), and the colloids' temperatures."""

    def __init__(self, slabs: int, coupled=None):
        self.slabs, self.coupled = int(slabs), coupled
        self.means = np.zeros((self.slabs, 3))
        #: sum over samples of the slab means, and the number of samples (the steady flow)
        self.flow_sum = np.zeros((self.slabs, 3))
        self.flow_samples = 0
        self._at = -1

    def update(self, sim) -> SolventSummary:
        if self._at == sim.timestep:
            return self
        st = sim.state
        m = st.species[0].mass
        (relative, dof, total, square, self.nonfinite, self.first_bad, self.outside,
         self.first_outside) = particle_summary(st.positions, st.velocities, st.ids,
                                                st.box.lengths, self.slabs, self.means)
        self.kT = m * relative / max(dof, 1)
        self.momentum = m * total
        self.kinetic_energy = 0.5 * m * square
        self.flow_sum += self.means
        self.flow_samples += 1
        self._at = sim.timestep
        return self

    def solvent_kT(self, sim) -> float:
        return self.update(sim).kT

    def colloid_kT(self, sim) -> float:
        """sum M |V - u(z)|^2 / (3 n) [energy], u the steady flow of the colloid's slab."""
        self.update(sim)
        col, lz = self.coupled.colloids, sim.state.box.Lz
        z = col.positions[:, 2] - lz * np.floor(col.positions[:, 2] / lz)
        k = np.clip((z * self.slabs / lz).astype(np.int64), 0, self.slabs - 1)
        rel = col.velocities - self.flow_sum[k] / self.flow_samples
        return float((col.masses[:, None] * rel**2).sum() / (3 * col.N))

    def colloid_rotational_kT(self, sim) -> float:
        """sum I |omega|^2 / (3 n) [energy] (the flow's vorticity is left in: it is small)."""
        col = self.coupled.colloids
        return float((col.inertia[:, None] * col.angular_velocities**2).sum()
                     / (3 * col.N))

    def state_dict(self) -> dict:
        return {"flow_sum": self.flow_sum.copy(), "flow_samples": self.flow_samples,
                "at": self._at}

    def load_state_dict(self, state: dict) -> None:
        self.flow_sum = np.array(state["flow_sum"], dtype=np.float64)
        self.flow_samples, self._at = int(state["flow_samples"]), int(state["at"])


class _SolventTemperature(MeanNear):
    """The solvent's temperature; it also keeps the state of the summary it shares."""

    def __init__(self, summary: SolventSummary, *args):
        super().__init__(*args)
        self.summary = summary

    def warm_up(self, sim) -> None:
        particle_summary(np.zeros((1, 3)), np.zeros((1, 3)), np.zeros(1, np.int64), np.ones(3),
                         1, np.zeros((1, 3)))

    def state_dict(self) -> dict:
        return {**super().state_dict(),
                **{f"slabs_{k}": v for k, v in self.summary.state_dict().items()}}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.summary.load_state_dict({k[6:]: v for k, v in state.items()
                                      if k.startswith("slabs_")})


class EnergyBudget(Check):
    """Lees–Edwards with the profile thermostat: over the production, the heat the thermostat
    took out plus the rise of the kinetic energy equals the work of the shear,
    eta gamma_dot^2 V t (eta as measured). measure = |(Q + dE) / W - 1|; warn bound plus
    ``SIGMAS`` relative errors of eta; stop when the measure less those errors passes the stop
    bound."""

    name = "energy-budget"
    description = ("heat taken out by the thermostat + kinetic energy rise vs work of the shear "
                   "eta gamma_dot^2 V t, relative")

    def __init__(self, thermostat, viscosity, start: int, summary: SolventSummary):
        super().__init__(BUDGET_WARN, BUDGET_STOP)
        self.thermostat, self.viscosity, self.start = thermostat, viscosity, int(start)
        self.summary = summary
        self.heat0 = self.energy0 = self.time0 = None
        self._rel_err = 0.0

    def sample(self, sim, timestep: int) -> Reading:
        energy = self.summary.update(sim).kinetic_energy
        if timestep <= self.start or self.heat0 is None:
            self.heat0, self.energy0, self.time0 = self.thermostat.heat, energy, sim.time
            return Reading(0.0, 0.0, "")
        if len(self.viscosity.flux) < 2:
            return Reading(0.0, 0.0, "")
        eta = self.viscosity.viscosity()
        rate = self.thermostat.rate
        work = eta.value * rate**2 * sim.state.box.volume * (sim.time - self.time0)
        taken = self.thermostat.heat - self.heat0 + energy - self.energy0
        self._rel_err = abs(eta.stderr / eta.value) if eta.value else math.inf
        if not (work > 0 and math.isfinite(self._rel_err)):
            return Reading(0.0, 0.0, f"heat {taken:.6g}, no measured work yet")
        off = abs(taken / work - 1.0)
        return Reading(off, max(off - SIGMAS * self._rel_err, 0.0),
                       f"heat {taken:.6g} against work {work:.6g}")

    def bounds(self) -> tuple[float, float]:
        return self.warn + SIGMAS * self._rel_err, self.stop

    def state_dict(self) -> dict:
        return {**super().state_dict(), "heat0": _nan(self.heat0),
                "energy0": _nan(self.energy0), "time0": _nan(self.time0)}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        if math.isfinite(float(state["time0"])):
            self.heat0, self.energy0 = float(state["heat0"]), float(state["energy0"])
            self.time0 = float(state["time0"])


def _nan(x):
    return math.nan if x is None else float(x)


def srd_checks(integrator, box, kT: float, slabs: int, start: int,
               thermostat=None, viscosity=None, coupled=None) -> list[Check]:
    """The checks of an SRD run: ``integrator`` the solvent's in ``box``, ``kT`` the target,
    ``slabs`` the peculiar-temperature slabs, ``start`` the last equilibration step; ``thermostat``
    (a :class:`~nanorheo.srd.lees_edwards.ProfileThermostat`) and ``viscosity`` (the
    Lees–Edwards estimator) add the energy budget; ``coupled`` (the colloid integrator) adds
    the colloids' checks."""
    summary = SolventSummary(slabs, coupled)

    def solvent_nonfinite(sim):
        s = summary.update(sim)
        return s.nonfinite, (f"position or velocity of SRD particle id {s.first_bad} (the "
                             "lowest id)" if s.first_bad >= 0 else "")

    def colloid_arrays(sim):
        if coupled is None:
            return {}
        c = coupled.colloids
        return {"position of colloid": (c.positions, None),
                "velocity of colloid": (c.velocities, None),
                "angular velocity of colloid": (c.angular_velocities, None),
                "force on colloid": (coupled.forces, None)}

    def lost(sim):
        s = summary.update(sim)
        if not s.outside:
            return 0.0, "none"
        i = int(np.flatnonzero(sim.state.ids == s.first_outside)[0])
        return s.outside / sim.state.N, (
            f"{s.outside} particles, the lowest id {s.first_outside} at "
            f"{np.array2string(sim.state.positions[i], precision=4)}")

    solvent = _SolventTemperature(summary, "solvent-temperature", "kT of the SRD particles "
                                  "(peculiar) against the target, relative",
                                  summary.solvent_kT, kT, TEMPERATURE_WARN, TEMPERATURE_STOP,
                                  start)
    checks: list[Check] = [
        Finite(colloid_arrays, solvent_nonfinite),
        solvent, Drift(solvent, DRIFT_WARN, DRIFT_STOP),
        Gauge("lost-particles", "SRD particles outside the box, share of all", lost, 0.0,
              LOST_STOP_SHARE),
    ]
    if not box.sheared and integrator.walls is None:
        def momentum(sim):
            p = summary.update(sim).momentum
            return p + coupled.colloids.momentum() if coupled is not None else p

        checks.append(Conserved("momentum", "total momentum change / sqrt(N m kT)", momentum,
                                lambda sim: math.sqrt(sim.state.N * sim.state.species[0].mass
                                                      * kT), MOMENTUM_WARN, MOMENTUM_STOP))
        if coupled is None and integrator.thermostat == "none" and \
                not integrator.angular_momentum:
            checks.append(Conserved("energy", "total kinetic energy change / energy",
                                    lambda sim: summary.update(sim).kinetic_energy,
                                    lambda sim: 1.5 * sim.state.N * kT, ENERGY_WARN,
                                    ENERGY_STOP))
    if thermostat is not None and viscosity is not None and coupled is None:
        checks.append(EnergyBudget(thermostat, viscosity, start, summary))
    if coupled is not None:
        checks += colloid_checks(coupled, summary, kT, start)
    return checks


def colloid_checks(coupled, temps: SolventSummary, kT: float, start: int) -> list[Check]:
    """Colloid temperature (translational; rotational for no-slip surfaces) against
    equipartition, push-outs per bounce, the largest pair energy (overlap, an MD blow-up)."""
    trans = MeanNear("colloid-temperature", "translational kT of the colloids (relative to "
                     "the solvent's slab mean) against the target, relative", temps.colloid_kT,
                     kT, COLLOID_TEMPERATURE_WARN, COLLOID_TEMPERATURE_STOP, start)
    checks: list[Check] = [trans]
    if coupled.rule != "slip":
        checks.append(MeanNear("colloid-rotational-temperature", "rotational kT of the "
                               "colloids against the target, relative",
                               temps.colloid_rotational_kT, kT, COLLOID_TEMPERATURE_WARN,
                               COLLOID_TEMPERATURE_STOP, start))

    def push_outs(sim):
        b, p = coupled.bounces, coupled.pushed
        return (p / b if b else 0.0), f"{p} pushed out in {b} bounces"

    checks.append(Gauge("push-outs", "SRD particles pushed out of colloids per bounce",
                        push_outs, PUSH_OUT_WARN, PUSH_OUT_STOP))
    if coupled.potential is not None:
        def pair_energy(sim):
            """The pair energy at the closest approach of any force computation so far, above
            its value at contact r = a_i + a_j."""
            if not math.isfinite(coupled.closest):
                return 0.0, "no pair in range"
            a = float(coupled.colloids.radius.max())
            r = coupled.closest * 2.0 * a
            pot, pair = coupled.potential, (COLLOID_TYPE, COLLOID_TYPE)
            u = pot.energy(r, a, a, pair)[0] - pot.energy(2 * a, a, a, pair)[0]
            return max(u / kT, 0.0), (f"closest centre distance {r:.6g} "
                                      f"({coupled.closest:.4g} x 2a)")

        checks.append(Gauge("colloid-pair-energy", "largest colloid pair energy seen (at the "
                            "closest approach) above its contact value [kT]: an MD blow-up",
                            pair_energy, PAIR_ENERGY_WARN, PAIR_ENERGY_STOP))
    return checks
