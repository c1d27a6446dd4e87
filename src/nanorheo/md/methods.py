"""Integration methods of the particle engine, each acting on the particles of a filter."""

from __future__ import annotations

import numpy as np

from nanorheo.core.filter import All


class NVE:
    """Velocity Verlet in the microcanonical ensemble (Swope et al., J. Chem. Phys. 76, 637
    (1982)): half a kick, a drift, (the forces at the new positions), half a kick."""

    def __init__(self, filter=None):
        self.filter = All() if filter is None else filter
        self._select = None

    def attach(self, state) -> None:
        sel = self.filter(state)
        self._select = sel
        m = state.masses if isinstance(sel, slice) else state.masses[sel]
        self._inv_m = 1.0 / m[:, None]

    def first_half(self, state, forces: np.ndarray, dt: float) -> None:
        """v += (dt/2) F/m, x += dt v."""
        sel = self._select
        if isinstance(sel, slice):  # all particles: in place, no copies
            state.velocities += 0.5 * dt * forces * self._inv_m
            state.positions += dt * state.velocities
        else:
            state.velocities[sel] += 0.5 * dt * forces[sel] * self._inv_m
            state.positions[sel] += dt * state.velocities[sel]

    def second_half(self, state, forces: np.ndarray, dt: float) -> None:
        """v += (dt/2) F/m with the forces at the new positions."""
        sel = self._select
        if isinstance(sel, slice):
            state.velocities += 0.5 * dt * forces * self._inv_m
        else:
            state.velocities[sel] += 0.5 * dt * forces[sel] * self._inv_m
