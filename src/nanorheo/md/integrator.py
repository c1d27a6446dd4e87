"""The particle engine's integrator: methods on particle filters, forces, and constraints.

::

    cell = nlist.Cell(buffer=0.3)
    wca = force.WCA(cell, default_r_cut=1.13)
    wca.params[("colloid", "colloid")] = dict(epsilon=1.0, sigma_add=0.0)
    sim.operations.integrator = md.Integrator(dt=0.002, methods=[md.methods.NVE()],
                                              forces=[wca])

Each step every method makes its first half (kick and drift), the box moves its Lees–Edwards
offset to the end of the step, the forces are summed at the new positions and every method
makes its second half. The SRD suspension embeds one of these for its colloids and calls
:meth:`Integrator.step` for its MD sub-steps.
"""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import SimulationError, require
from nanorheo.operation import Integrator as IntegratorBase


class Integrator(IntegratorBase):
    """Advance a State by ``dt`` [time] per step with ``methods`` under the sum of ``forces``.

    ``constraints`` is reserved for rigid bonds (RATTLE); ``stop_overlap``: stop with a
    SimulationError when a pair comes closer than this fraction of a_i + a_j (None: never).
    After each force computation: ``forces`` (N, 3) [force], ``potential_energy`` [energy],
    ``virial_xz`` = sum over pairs of z_ij F_x,ij [energy] (or the windowed flux with
    ``stress_windows``), ``closest`` = the smallest r / (a_i + a_j) seen so far; with
    ``virial_tensor=True`` also ``virial`` (6,) = sum over pairs of r_ij,a F_ij,b [energy]
    (xx, yy, zz, xy, xz, yz).
    """

    def __init__(self, dt: float, methods=(), forces=(), constraints=(),
                 stop_overlap: float | None = 0.5, virial_tensor: bool = False):
        require(dt > 0, "md.dt", dt, "must be > 0")
        require(len(methods) > 0, "md.methods", list(methods), "needs at least one method")
        require(len(constraints) == 0, "md.constraints", list(constraints),
                "are not supported yet")
        self.dt = float(dt)
        self.methods, self.force_list = list(methods), list(forces)
        self.constraints = list(constraints)
        self.stop_overlap = stop_overlap
        self.virial_tensor = bool(virial_tensor)
        self.virial = np.zeros(6)
        #: z windows (W, 3) of (lo, hi, weight) for the pair stress, or None for the whole box
        self.stress_windows: np.ndarray | None = None
        self.closest = np.inf
        self.potential_energy = 0.0
        self.virial_xz = 0.0
        self._state = None

    @property
    def nlist(self):
        """The neighbour list of the first force (None without forces)."""
        return self.force_list[0].nlist if self.force_list else None

    def attach(self, sim) -> None:
        self.bind(sim.state, sim.timestep)

    def bind(self, state, timestep: int = 0) -> None:
        """Allocate for ``state``, let the methods select their particles, compute the forces."""
        require(not (state.wrapped and state.box.sheared), "md.Integrator", "Lees–Edwards box",
                "is not supported for wrapped positions yet (their wrap through the sheared "
                "boundary comes with SLLOD)")
        self._state = state
        self.select(state)
        self.forces = np.zeros_like(state.positions)
        self._energy = np.zeros(state.N)
        self._virial = np.zeros(state.N)
        self._tensor = np.zeros((state.N, 6)) if self.virial_tensor else None
        self.compute_forces(state, timestep)

    def select(self, state) -> None:
        """Let the methods select their particles (and their masses) afresh."""
        for m in self.methods:
            m.attach(state)

    def compute_forces(self, state, timestep: int = 0) -> None:
        """Sum every force at the current positions, at the box's current offset."""
        if not self.force_list:
            return
        x = state.positions if state.wrapped else state.box.wrapped(state.positions)
        typeid, radius = state.typeid, state.radius
        closest = np.inf
        for k, f in enumerate(self.force_list):
            closest = min(closest, f.compute(x, typeid, radius, state.species, state.box,
                                             self.forces, self._energy, self._virial,
                                             self.stress_windows, accumulate=k > 0,
                                             tensor=self._tensor))
        self.closest = min(self.closest, closest)
        self.potential_energy = float(self._energy.sum())
        self.virial_xz = float(self._virial.sum())
        if self._tensor is not None:
            self.virial = self._tensor.sum(axis=0)
        if self.stop_overlap is not None and closest < self.stop_overlap:
            raise SimulationError(f"step {timestep}: particles overlap (centre distance "
                                  f"{closest:.3g} of the contact distance)")

    def step(self, state, time_after: float, timestep: int = 0) -> None:
        """One velocity-Verlet step of ``dt``, ending at ``time_after`` [time] (where the box's
        Lees–Edwards offset is put before the forces)."""
        h = self.dt
        for m in self.methods:
            m.first_half(state, self.forces, h)
        if state.wrapped:
            state.box.wrap(state.positions, state.images)
        state.box.set_time(time_after)
        self.compute_forces(state, timestep)
        for m in self.methods:
            m.second_half(state, self.forces, h)

    def advance(self, sim, timestep: int) -> None:
        self.step(sim.state, (timestep + 1) * self.dt, timestep + 1)
