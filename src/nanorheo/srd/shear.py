"""Müller-Plathe reverse non-equilibrium shear (Müller-Plathe, PRE 59, 4894 (1999),
doi:10.1103/PhysRevE.59.4894).

Every ``period`` steps the particle with the largest +v_flow in the slab at the bottom of the box
(0 <= x_grad < L/slabs) swaps its flow velocity with the particle of largest -v_flow in the slab
at mid-height (L/2 <= x_grad < L/2 + L/slabs). Momentum and energy are conserved exactly for equal
masses; the imposed momentum flux is j = P / (2 t A), A the area normal to the gradient.
"""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import require
from nanorheo.operation import Operation
from nanorheo.srd import _kernels

AXES = {"x": 0, "y": 1, "z": 2}
SELECT_CHUNKS = 64  # fixed, so the selection never depends on the thread count


class MullerPlathe(Operation):
    """Momentum-swap updater. ``transferred`` accumulates the swapped momentum [mass velocity].

    Parameters
    ----------
    period : steps between swap events.
    swaps : swaps per event (pairs exchanged).
    slabs : number of slabs along the gradient axis (even).
    flow_axis, gradient_axis : ``"x"``, ``"y"`` or ``"z"`` (different).
    """

    name = "muller_plathe"

    def __init__(self, period: int, swaps: int = 1, slabs: int = 20, flow_axis: str = "x",
                 gradient_axis: str = "z"):
        require(int(period) >= 1, "shear.swap_period", period, "must be an integer >= 1")
        require(int(swaps) >= 1, "shear.swaps", swaps, "must be an integer >= 1")
        require(int(slabs) >= 4 and int(slabs) % 2 == 0, "shear.slabs", slabs,
                "must be an even integer >= 4")
        require(flow_axis in AXES and gradient_axis in AXES and flow_axis != gradient_axis,
                "shear.axes", (flow_axis, gradient_axis),
                "flow and gradient axes must be two different of x, y, z")
        super().__init__(int(period))
        self.period, self.swaps, self.slabs = int(period), int(swaps), int(slabs)
        self.flow, self.grad = AXES[flow_axis], AXES[gradient_axis]
        self.transferred = 0.0
        self.events = 0
        self.missed = 0
        self._ia = np.empty(self.swaps, dtype=np.int64)
        self._ib = np.empty(self.swaps, dtype=np.int64)

    def attach(self, sim) -> None:
        L = sim.state.box.lengths[self.grad]
        self._slab_a = (0.0, L / self.slabs)
        self._slab_b = (L / 2, L / 2 + L / self.slabs)
        self._masses = np.array([s.mass for s in sim.state.species])

    def act(self, sim, timestep: int) -> None:
        st = sim.state
        _kernels.select_swap_pairs(st.positions, st.velocities, self.flow, self.grad,
                                   *self._slab_a, *self._slab_b, self.swaps, SELECT_CHUNKS,
                                   self._ia, self._ib)
        v, f = st.velocities, self.flow
        for a, b in zip(self._ia, self._ib, strict=True):
            if a < 0 or b < 0 or v[a, f] <= v[b, f]:
                self.missed += 1
                continue
            ma, mb = self._masses[st.typeid[a]], self._masses[st.typeid[b]]
            require(ma == mb, "shear.swap", (int(st.ids[a]), int(st.ids[b])),
                    "Müller-Plathe swaps need equal masses")
            self.transferred += ma * (v[a, f] - v[b, f])
            v[a, f], v[b, f] = v[b, f], v[a, f]
        self.events += 1

    def state_dict(self) -> dict:
        return {"transferred": self.transferred, "events": self.events, "missed": self.missed}

    def load_state_dict(self, state: dict) -> None:
        self.transferred = float(state["transferred"])
        self.events, self.missed = int(state["events"]), int(state["missed"])
