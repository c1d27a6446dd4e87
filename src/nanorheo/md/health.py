"""The health checks of explicit-solvent MD runs (bounds stated once, here and in
``docs/health.md``).

- ``finite``: no NaN or inf in positions, velocities, forces (stop at the first);
- ``temperature`` (thermostatted runs): the production mean within 2 % (+ 4 standard errors) of
  kT, stop when the last samples leave it by 50 %; ``temperature-drift`` likewise;
- ``energy-drift`` (NVE and Nosé–Hoover, whose kinetic + potential + reservoir energy is
  conserved): |E - E_0| / (N kT) since the production began, warn 1e-3 (the criterion of
  issue 23 is 1e-4 per 1e5 steps), stop 0.1;
- the hard core (a pair inside a_i + a_j) stops the run in the integrator itself, naming the
  step and both particle ids.
"""

from __future__ import annotations

from nanorheo.health import Check, Drift, Finite, Gauge, MeanNear, Reading
from nanorheo.md.thermo import thermo

#: relative deviation of the mean temperature from kT: warn, stop
TEMPERATURE_WARN, TEMPERATURE_STOP = 0.02, 0.5
#: temperature drift over the production, relative to kT: warn, stop, and the production
#: samples it waits for (a few samples of a small bath-coupled system warned falsely: 40
#: nanoparticles, 6 samples, "+0.275 of the target")
DRIFT_WARN, DRIFT_STOP, DRIFT_SAMPLES = 0.02, 0.5, 20
#: change of the conserved energy since the production began / (N kT): warn, stop
ENERGY_WARN, ENERGY_STOP = 1e-3, 0.1
#: neighbour-list builds per 100 steps beyond which the skin is too thin: warn
BUILDS_WARN = 50.0


class EnergyDrift(Check):
    """|E - E_0| / (N kT) of the conserved energy, E_0 the first sample after step ``start``
    (the preparation and equilibration change it on purpose)."""

    name = "energy-drift"
    description = "conserved energy change since the production began, per particle, in kT"

    def __init__(self, integrator, kT: float, start: int):
        super().__init__(ENERGY_WARN, ENERGY_STOP)
        self.integrator, self.kT, self.start = integrator, float(kT), int(start)
        self.initial: float | None = None

    def sample(self, sim, timestep: int) -> Reading:
        if timestep < self.start:
            return Reading(0.0, 0.0, "before the production")
        e = thermo(sim.state, self.integrator)["conserved"]
        if self.initial is None:
            self.initial = e
        change = abs(e - self.initial) / (sim.state.N * self.kT)
        return Reading(max(self.measured, change), change,
                       f"{change:.3g} kT per particle now (E = {e:.8g})")

    def state_dict(self) -> dict:
        return {**super().state_dict(),
                "initial": float("nan") if self.initial is None else self.initial}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        value = float(state["initial"])
        self.initial = None if value != value else value


def md_checks(integrator, kT: float, start: int, thermostatted: bool,
              conserving: bool) -> list[Check]:
    """The checks of an MD run under ``integrator``: ``start`` the first production step,
    ``thermostatted`` adds the temperature checks, ``conserving`` the energy drift."""

    def arrays(sim):
        st = sim.state
        return {"position of particle id": (st.positions, st.ids),
                "velocity of particle id": (st.velocities, st.ids),
                "force on particle id": (integrator.forces, st.ids)}

    checks: list[Check] = [Finite(arrays)]
    if thermostatted:
        temperature = MeanNear("temperature", "mean kinetic temperature (the methods' degrees "
                               "of freedom) against kT, relative",
                               lambda sim: 2.0 * sim.state.kinetic_energy() / integrator.dof, kT,
                               TEMPERATURE_WARN, TEMPERATURE_STOP, start)
        checks += [temperature, Drift(temperature, DRIFT_WARN, DRIFT_STOP, DRIFT_SAMPLES)]
    if conserving:
        checks.append(EnergyDrift(integrator, kT, start))
    checks.append(Gauge("neighbour-builds", "neighbour-list builds per 100 steps (a rebuild when "
                        "a particle moved half the skin)", lambda sim: _builds(sim, integrator),
                        warn=BUILDS_WARN))
    return checks


def _builds(sim, integrator) -> tuple[float, str]:
    """Builds per 100 steps so far (the first build counts against at least 100 steps)."""
    nl = integrator.nlist
    builds = getattr(nl, "builds", 0)
    return 100.0 * builds / max(sim.timestep, 100), f"{builds} builds in {sim.timestep} steps"
