"""A colloid dragged through the SRD solvent at constant velocity: its hydrodynamic drag.

After every step the colloid's velocity is set back to the imposed ``velocity``; the momentum
the fluid gave it during the step is the drag impulse. The same momentum is added back to the
solvent as a uniform body force, so total momentum stays constant (a periodic array of spheres
held against a uniform pressure gradient: the setting of Hasimoto, J. Fluid Mech. 5, 317
(1959)). The drag is compared with the velocity relative to the mean solvent velocity.
"""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import require
from nanorheo.operation import Operation


class PulledColloid(Operation):
    """Hold colloid ``index`` of the integrator's colloids at ``velocity`` (3,) [length/time].

    ``impulse`` accumulates the momentum the fluid gave the colloid (the drag impulse,
    [mass length/time]) and ``relative`` the colloid velocity relative to the solvent mean
    times the steps, both since the last :meth:`reset`; ``steps`` counts those steps. The
    integrator treats the colloid as infinitely heavy in translation (``held``), so its
    virtual particles move with the imposed velocity.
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
        require(0 <= self.index < len(col.radius), "pull.index", self.index,
                f"must be in 0..{len(col.radius) - 1}")
        col.velocities[self.index] = self.velocity
        sim.operations.integrator.held[self.index] = True

    def act(self, sim, timestep: int) -> None:
        col = sim.operations.integrator.colloids
        st = sim.state
        j = self.index
        gained = col.mass[j] * (col.velocities[j] - self.velocity)
        col.velocities[j] = self.velocity
        # the solvent gets it back, spread evenly: a uniform body force
        st.velocities += gained / (st.N * st.species[0].mass)
        self.impulse += gained
        self.relative += self.velocity - st.velocities.mean(axis=0)
        self.steps += 1

    def state_dict(self) -> dict:
        return {"impulse": self.impulse, "relative": self.relative, "steps": self.steps}

    def load_state_dict(self, state: dict) -> None:
        self.impulse = np.array(state["impulse"], dtype=np.float64)
        self.relative = np.array(state["relative"], dtype=np.float64)
        self.steps = int(state["steps"])
