"""A colloid dragged through the SRD solvent at constant velocity: its hydrodynamic drag.

After every step the colloid's velocity is set back to the imposed ``velocity``; the momentum
the fluid gave it during the step is the drag impulse. The same momentum is added back to the
solvent as a uniform body force, so total momentum stays constant (a periodic array of spheres
held against a uniform pressure gradient: the setting of Hasimoto, J. Fluid Mech. 5, 317
(1959)). The drag is compared with the colloid's velocity relative to the mean solvent
velocity.

A held colloid is made heavy (:data:`HELD_MASS_FACTOR` x its mass). Within a step it moves
with the velocity its collision and bounce impulses leave it, a fraction ~F dt / (M U) below
the imposed speed U (F the drag, M its mass), while its virtual particles move at the imposed
speed (the implicit exchange treats it as infinitely heavy); heavy, it follows the imposed path
and hardly rotates (a translating sphere feels no mean torque), so the drag does not depend on
which of the two speeds divides it (docs/colloids.md, "A held colloid must be heavy").
"""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import require
from nanorheo.core.state import Species
from nanorheo.operation import Operation

#: the held colloid's mass is multiplied by this at attach (module docstring)
HELD_MASS_FACTOR = 1000.0


class PulledColloid(Operation):
    """Hold colloid ``index`` of the integrator's colloids at ``velocity`` (3,) [length/time].

    ``impulse`` accumulates the momentum the fluid gave the colloid (the drag impulse,
    [mass length/time]) and ``relative`` the colloid's mean velocity over each step (its
    displacement / dt) relative to the solvent mean, times the steps, both since the last
    :meth:`reset`; ``steps`` counts those steps. Periodic boxes only (a Lees–Edwards remap
    would break the displacement). The integrator treats the colloid as infinitely heavy in
    its implicit exchange (``held``), so its virtual particles move with the imposed velocity,
    and its mass is raised :data:`HELD_MASS_FACTOR`-fold, so its path does too.
    """

    name = "pull"

    def __init__(self, index: int, velocity):
        super().__init__(1)
        self.index = int(index)
        self.velocity = np.asarray(velocity, dtype=np.float64)
        require(self.velocity.shape == (3,), "pull.velocity", self.velocity.tolist(),
                "must be a 3-vector")
        self.reset()

    def reset(self) -> None:
        self.impulse = np.zeros(3)
        self.relative = np.zeros(3)
        self.steps = 0

    def attach(self, sim) -> None:
        col = sim.operations.integrator.colloids
        require(not sim.state.box.sheared, "pull", self.index,
                "needs a periodic box without Lees–Edwards shear")
        require(0 <= self.index < col.N, "pull.index", self.index,
                f"must be in 0..{col.N - 1}")
        col.velocities[self.index] = self.velocity
        free = col.species[col.typeid[self.index]]
        if not free.name.endswith("-held"):  # a restart re-attaches: hold once
            col.retype(self.index, Species(f"{free.name}-held", free.mass * HELD_MASS_FACTOR,
                                           free.radius))
        sim.operations.integrator.held[self.index] = True
        if not hasattr(self, "_last"):  # a checkpoint may have restored it
            self._last = col.positions[self.index].copy()

    def act(self, sim, timestep: int) -> None:
        col = sim.operations.integrator.colloids
        st = sim.state
        j = self.index
        gained = col.masses[j] * (col.velocities[j] - self.velocity)
        col.velocities[j] = self.velocity
        # the solvent gets it back, spread evenly: a uniform body force
        st.velocities += gained / (st.N * st.species[0].mass)
        self.impulse += gained
        moved = (col.positions[j] - self._last) / sim.operations.integrator.dt
        self._last = col.positions[j].copy()
        self.relative += moved - st.velocities.mean(axis=0)
        self.steps += 1

    def state_dict(self) -> dict:
        return {"impulse": self.impulse, "relative": self.relative, "steps": self.steps,
                "last_position": self._last}

    def load_state_dict(self, state: dict) -> None:
        self.impulse = np.array(state["impulse"], dtype=np.float64)
        self.relative = np.array(state["relative"], dtype=np.float64)
        self.steps = int(state["steps"])
        self._last = np.array(state["last_position"], dtype=np.float64)
