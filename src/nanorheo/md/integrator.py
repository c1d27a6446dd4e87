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
    SimulationError when a pair comes closer than this fraction of a_i + a_j, or for a
    hard-core force (:class:`nanorheo.force.Colloid`) at or inside a_i + a_j, naming the step
    and both particle ids (None: never).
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
        self._virial_sum = np.zeros(6)
        self._virial_fresh = False  # computed with the last forces
        self._every_step = False    # a method reads the virial in every step (NPT)
        #: z windows (W, 3) of (lo, hi, weight) for the pair stress, or None for the whole box
        self.stress_windows: np.ndarray | None = None
        self.closest = np.inf
        self.potential_energy = 0.0
        self.virial_xz = 0.0
        self._state = None
        self._seed = 0
        self._timestep = 0
        self._pending: dict[int, dict] = {}

    @property
    def virial(self) -> np.ndarray:
        """sum over pairs of r_ij,a F_ij,b (6,) [energy] at the current positions: computed
        with the forces when a method needs it every step (NPT), else on first request after a
        step (the forces recomputed at the same positions, the same list: the same bits), so
        steps nobody samples skip the tensor."""
        if self._tensor is not None and not self._virial_fresh and self._state is not None:
            self.compute_forces(self._state, self._timestep, tensor=True)
        return self._virial_sum

    @property
    def nlist(self):
        """The neighbour list of the first force (None without forces)."""
        return self.force_list[0].nlist if self.force_list else None

    def attach(self, sim) -> None:
        self.bind(sim.state, sim.timestep, sim.seed)

    def bind(self, state, timestep: int = 0, seed: int | None = None) -> None:
        """Allocate for ``state``, let the methods select their particles (stochastic ones
        drawing from ``seed``), compute the forces, restore a checkpoint's method states."""
        if seed is not None:
            self._seed = int(seed)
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
        for k, saved in self._pending.items():
            self.methods[k].load_state_dict(saved)
        self._pending = {}

    def select(self, state) -> None:
        """Let the methods select their particles (and their masses) afresh."""
        self._every_step = False
        for m in self.methods:
            m.attach(state, self._seed)
            if getattr(m, "needs_virial", False):
                require(self.virial_tensor, f"md.methods.{m.label}", "virial_tensor=False",
                        "needs md.Integrator(virial_tensor=True) for the pressure")
                m.integrator = self
                self._every_step = True

    @property
    def dof(self) -> int:
        """Degrees of freedom of the methods' particles (3 N - 3 for momentum-conserving
        methods on every particle, 3 N under a bath)."""
        return max(int(sum(m.dof for m in self.methods)), 1)

    def discard_method_states(self) -> None:
        """Forget the method states a checkpoint brought (they belong to other methods)."""
        self._pending = {}

    def reservoir_energy(self) -> float:
        """The thermostats' and barostats' energy [energy]: kinetic + potential + this is
        conserved by the deterministic methods."""
        return float(sum(m.energy() for m in self.methods))

    def _lists(self) -> list:
        """The distinct neighbour lists of the forces that keep a state."""
        out = []
        for f in self.force_list:
            if hasattr(f.nlist, "state_dict") and all(f.nlist is not o for o in out):
                out.append(f.nlist)
        return out

    def state_dict(self) -> dict:
        if self._state is None:  # not bound yet: the states a checkpoint brought, as they came
            out = {f"method{k}/{name}": v for k, saved in self._pending.items()
                   for name, v in saved.items()}
        else:
            out = {f"method{k}/{name}": v for k, m in enumerate(self.methods)
                   for name, v in m.state_dict().items()}
        for k, nl in enumerate(self._lists()):
            out.update({f"nlist{k}/{name}": v for name, v in nl.state_dict().items()})
        return out

    def load_state_dict(self, state: dict) -> None:
        """Keep the methods' saved states; they are restored once the methods are bound."""
        pending: dict[int, dict] = {}
        lists: dict[int, dict] = {}
        for key, v in state.items():
            if key.startswith("nlist") and "/" in key:
                k, name = key[len("nlist"):].split("/", 1)
                lists.setdefault(int(k), {})[name] = v
            if key.startswith("method") and "/" in key:
                k, name = key[len("method"):].split("/", 1)
                pending.setdefault(int(k), {})[name] = v
        for k, nl in enumerate(self._lists()):
            if k in lists:
                nl.load_state_dict(lists[k])
        self._pending = pending
        if self._state is not None:
            for k, saved in pending.items():
                self.methods[k].load_state_dict(saved)
            self._pending = {}

    def _stop_if_not_finite(self, state, timestep: int) -> None:
        """A SimulationError naming the lowest particle id with a NaN or inf position,
        velocity or force (or the box), if there is one."""
        for label, a in (("position", state.positions), ("velocity", state.velocities),
                         ("force on", self.forces)):
            bad = ~np.isfinite(a).all(axis=1)
            if bad.any():
                raise SimulationError(
                    f"step {timestep}: non-finite {label} particle id "
                    f"{int(state.ids[bad].min())} ({int(bad.sum())} particles): the state is "
                    "lost; reduce md.dt or check the input")
        if not np.isfinite(state.box.lengths).all():
            raise SimulationError(f"step {timestep}: non-finite box edges "
                                  f"{state.box.lengths.tolist()}: the state is lost")

    def compute_forces(self, state, timestep: int = 0, tensor: bool | None = None) -> None:
        """Sum every force at the current positions, at the box's current offset, with the
        virial tensor when ``tensor`` (None: when a method needs it every step); a NaN or inf
        in the state (seen in the box or the energy, O(1)) stops the run naming the particle."""
        self._timestep = timestep
        if tensor is None:
            tensor = self._every_step
        with_tensor = self._tensor if tensor else None
        if not self.force_list:
            return
        if not np.isfinite(state.box.volume):
            self._stop_if_not_finite(state, timestep)
        x = state.positions if state.wrapped else state.box.wrapped(state.positions)
        typeid, radius = state.typeid, state.radius
        closest = np.inf
        for k, f in enumerate(self.force_list):
            closest = min(closest, f.compute(x, typeid, radius, state.species, state.box,
                                             self.forces, self._energy, self._virial,
                                             self.stress_windows, accumulate=k > 0,
                                             tensor=with_tensor))
            if f.hard_core and self.stop_overlap is not None and f.closest <= 1.0:
                i, j, r = f.closest_pair(x, radius, state.box)
                raise SimulationError(
                    f"step {timestep}: particles {int(state.ids[i])} and {int(state.ids[j])} "
                    f"inside their core: r = {r:.6g} <= a_i + a_j = {radius[i] + radius[j]:.6g}"
                    f" ({f.label}); reduce md.dt or remove the overlap")
        self.closest = min(self.closest, closest)
        self.potential_energy = float(self._energy.sum())
        if not np.isfinite(self.potential_energy):
            self._stop_if_not_finite(state, timestep)
        self.virial_xz = float(self._virial.sum())
        if with_tensor is not None:
            self._virial_sum = with_tensor.sum(axis=0)
        self._virial_fresh = with_tensor is not None
        if self.stop_overlap is not None and closest < self.stop_overlap:
            raise SimulationError(f"step {timestep}: particles overlap (centre distance "
                                  f"{closest:.3g} of the contact distance)")

    def step(self, state, time_after: float, timestep: int = 0) -> None:
        """One step of ``dt``, ending at ``time_after`` [time] (where the box's Lees–Edwards
        offset is put before the forces); stochastic methods draw the numbers of
        ``timestep``, so each step needs its own."""
        h = self.dt
        for m in self.methods:
            m.first_half(state, self.forces, h, timestep)
        if state.wrapped:
            state.box.wrap(state.positions, state.images)
        state.box.set_time(time_after)
        self.compute_forces(state, timestep)
        for m in self.methods:
            m.second_half(state, self.forces, h, timestep)

    def advance(self, sim, timestep: int) -> None:
        self.step(sim.state, (timestep + 1) * self.dt, timestep + 1)
