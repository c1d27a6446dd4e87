"""The SRD integrator: stream every step, collide every ``collision_period`` steps."""

from __future__ import annotations

import math

import numpy as np

from nanorheo.core import _kernels as core_kernels
from nanorheo.core import rng
from nanorheo.core.cells import CellGrid
from nanorheo.core.errors import SimulationError, require
from nanorheo.operation import Integrator
from nanorheo.srd import _kernels

COLLISION_RULES = {"random-axis": _kernels.RULE_RANDOM_AXIS, "lammps": _kernels.RULE_LAMMPS}
THERMOSTATS = {"none": _kernels.THERMO_NONE, "mbs": _kernels.THERMO_MBS,
               "rescale": _kernels.THERMO_RESCALE}


class SRDIntegrator(Integrator):
    """Stochastic Rotation Dynamics of point particles of equal mass.

    Every ``collision_period`` steps, at the start of the step: shift the cell grid by a random
    vector in [-a0/2, a0/2)^3 (if ``shift``), and in each cell rotate the velocities relative to
    the cell mean by the collision ``rule``, then apply the cell ``thermostat``. Every step then
    streams x += v dt (collide-then-stream, as LAMMPS ``fix srd``). Every ``sort_every`` collisions the particles are reordered by cell so the
    cell sums read memory in order.

    Parameters
    ----------
    dt : streaming time step [time]; the SRD (collision) time step is ``dt * collision_period``.
    a0 : collision cell size [length]; the box must hold a whole number of cells.
    rule : ``"random-axis"`` (angle alpha about a random axis) or ``"lammps"`` (+-90 degrees
        about a random Cartesian axis, as LAMMPS ``fix srd``).
    alpha : rotation angle [degrees], random-axis rule only.
    shift : random grid shift (needed for Galilean invariance when lambda < a0/2).
    thermostat : ``"none"``, ``"mbs"`` (Maxwell–Boltzmann cell scaling), ``"rescale"``.
    kT : thermostat temperature [energy].
    """

    def __init__(self, dt: float, a0: float = 1.0, rule: str = "random-axis",
                 alpha: float = 90.0, shift: bool = True, thermostat: str = "none",
                 kT: float = 1.0, collision_period: int = 1, sort_every: int = 20):
        require(dt > 0 and math.isfinite(dt), "srd.dt", dt, "must be > 0")
        require(a0 > 0, "srd.a0", a0, "must be > 0")
        require(rule in COLLISION_RULES, "srd.rule", rule,
                f"must be one of {list(COLLISION_RULES)}")
        require(0 < alpha <= 180, "srd.alpha", alpha, "must be in (0, 180] degrees")
        require(rule != "lammps" or alpha == 90.0, "srd.alpha", alpha,
                "must be 90 for the lammps rule")
        require(thermostat in THERMOSTATS, "srd.thermostat", thermostat,
                f"must be one of {list(THERMOSTATS)}")
        require(kT > 0, "srd.kT", kT, "must be > 0")
        require(int(collision_period) >= 1, "srd.collision_period", collision_period,
                "must be an integer >= 1")
        require(int(sort_every) >= 0, "srd.sort_every", sort_every,
                "must be an integer >= 0 (0: never sort)")
        self.dt, self.a0, self.rule, self.alpha = float(dt), float(a0), rule, float(alpha)
        self.shift, self.thermostat, self.kT = bool(shift), thermostat, float(kT)
        self.collision_period, self.sort_every = int(collision_period), int(sort_every)
        self.grid: CellGrid | None = None
        self._binned_for = -1
        self.collisions = 0
        self._spare: np.ndarray | None = None

    @property
    def srd_dt(self) -> float:
        """Time between collisions [time]."""
        return self.dt * self.collision_period

    def attach(self, sim) -> None:
        state = sim.state
        self.grid = CellGrid(state.box, self.a0)
        require(len(state.species) == 1, "state.species", [s.name for s in state.species],
                "the SRD integrator needs a single species of equal masses")
        self._mass = state.species[0].mass
        self._L = state.box.lengths.copy()
        self._seed = sim.seed
        self._binned_for = -1  # the step whose collision cells grid.cell holds

    def grid_shift(self, timestep: int) -> np.ndarray:
        """The grid shift [length] (3,) of the collision at the start of step ``timestep``."""
        if not self.shift:
            return np.zeros(3)
        u = np.empty(3)
        rng.fill_uniform(self._seed, timestep, rng.STREAM_GRID_SHIFT, u)
        return (u - 0.5) * self.a0

    def collides(self, timestep: int) -> bool:
        """Whether step ``timestep`` starts with a collision."""
        return timestep % self.collision_period == 0

    def advance(self, sim, timestep: int) -> None:
        """Step ``timestep``: collide (if due), then stream; bin for the next collision.

        The cells of a collision are those of the positions at the start of the step in the grid
        shifted by ``grid_shift(timestep)``; they are computed while streaming the step before
        (fused kernel), or afresh when positions changed in between (start, sort, restart).
        """
        st, g = sim.state, self.grid
        g.ensure(st.N)
        nx, ny, nz = g.shape
        inv_a0 = 1.0 / self.a0
        next_shift = self.grid_shift(timestep + 1) if self.collides(timestep + 1) else None
        if not self.collides(timestep):
            if next_shift is None:
                _kernels.stream(st.positions, st.velocities, st.images, self.dt, self._L)
            else:
                _kernels.stream_and_bin(st.positions, st.velocities, st.images, self.dt,
                                        self._L, next_shift, inv_a0, nx, ny, nz, g.cell)
                self._binned_for = timestep + 1
            return
        if self._binned_for != timestep:
            g.bin(st.positions, self.grid_shift(timestep))
        else:
            g.sort()
        a = math.radians(self.alpha)
        _kernels.collide_stream_bin(
            st.positions, st.velocities, st.images, g.order, g.start,
            rng.key(self._seed, timestep, rng.STREAM_ROTATION),
            rng.key(self._seed, timestep, rng.STREAM_THERMOSTAT),
            COLLISION_RULES[self.rule], math.cos(a), math.sin(a), THERMOSTATS[self.thermostat],
            self.kT / self._mass, self.dt, self._L,
            np.zeros(3) if next_shift is None else next_shift, inv_a0, nx, ny, nz, g.cell)
        self._binned_for = timestep + 1 if next_shift is not None else -1
        self.collisions += 1
        if self.sort_every and self.collisions % self.sort_every == 0:
            self.sort_by_cell(st)
            self._binned_for = -1

    def sort_by_cell(self, state) -> None:
        """Reorder particles by their current cell (``grid.order``) for memory locality."""
        order = self.grid.order
        if self._spare is None or self._spare.shape != state.positions.shape:
            self._spare = np.empty_like(state.positions)
        for name in ("positions", "velocities"):
            old = getattr(state, name)
            core_kernels.gather_rows(old, order, self._spare)
            setattr(state, name, self._spare)
            self._spare = old
        for name in ("images", "ids", "typeid"):
            setattr(state, name, np.ascontiguousarray(getattr(state, name)[order]))

    def check(self, state, timestep: int) -> None:
        """Raise SimulationError naming step and particle id if a velocity is not finite."""
        bad = ~np.isfinite(state.velocities).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise SimulationError(f"step {timestep}: non-finite velocity of particle id "
                                  f"{int(state.ids[i])}")

    def state_dict(self) -> dict:
        return {"collisions": self.collisions}

    def load_state_dict(self, state: dict) -> None:
        self.collisions = int(state["collisions"])
