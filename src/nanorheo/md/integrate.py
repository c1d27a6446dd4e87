"""Velocity-Verlet integration of colloids under pair forces (Swope et al., J. Chem. Phys. 76,
637 (1982)); the building block of the coupled SRD–colloid method."""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import SimulationError, require
from nanorheo.md.nlist import NeighborList
from nanorheo.md.potential import PairPotential
from nanorheo.operation import Integrator


class VelocityVerlet(Integrator):
    """NVE velocity Verlet for all particles of ``state`` with a pair potential.

    Overlapping colloids (r < 0.5 (a_i + a_j)) are reported as a SimulationError with the step.
    ``potential_energy`` after each step [energy].
    """

    def __init__(self, dt: float, potential: PairPotential, skin: float = 0.3):
        require(dt > 0, "md.dt", dt, "must be > 0")
        self.dt, self.potential = float(dt), potential
        self.nlist = NeighborList(potential.rcut, skin)
        self.potential_energy = 0.0

    def attach(self, sim) -> None:
        st = sim.state
        self._radius = np.array([s.radius for s in st.species])[st.typeid]
        self._inv_m = 1.0 / st.masses[:, None]
        self._f = np.zeros_like(st.positions)
        self._e = np.zeros(st.N)
        self._forces(st, sim.timestep)

    def _forces(self, st, timestep: int) -> None:
        closest = self.potential.compute(st.positions, self._radius, st.box, self.nlist,
                                         self._f, self._e)
        if closest < 0.5:
            raise SimulationError(f"step {timestep}: colloids overlap (centre distance "
                                  f"{closest:.3g} of the contact distance)")
        self.potential_energy = float(self._e.sum())

    def advance(self, sim, timestep: int) -> None:
        st, h = sim.state, 0.5 * self.dt
        st.velocities += h * self._f * self._inv_m
        st.positions += self.dt * st.velocities
        st.box.wrap(st.positions, st.images)
        self._forces(st, timestep + 1)
        st.velocities += h * self._f * self._inv_m
