"""Particle state as a structure of arrays: positions, velocities, images, ids, types.

One class holds every particle kind; a kind is a :class:`Species` (a type) with a mass and a
radius, so colloids are particles of a type with radius > 0. The SRD solvent of a suspension is
its own State beside the colloids' (as hoomd-blue keeps its MPCD solvent apart from the MD
particles): the two are stepped by different methods and never share a neighbour list.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require


@dataclass(frozen=True)
class Species:
    """A particle type: ``mass`` [mass units], ``radius`` [length] (0 for point particles).

    Spheres rotate with the moment of inertia of a uniform solid sphere, (2/5) m a^2; other
    shapes (ellipsoids) will add their semi-axes here.
    """

    name: str
    mass: float = 1.0
    radius: float = 0.0

    @property
    def inertia(self) -> float:
        """Moment of inertia (2/5) m a^2 [mass length^2]."""
        return 0.4 * self.mass * (self.radius * self.radius)

    def __post_init__(self) -> None:
        require(self.mass > 0, f"species[{self.name}].mass", self.mass, "must be > 0")
        require(self.radius >= 0, f"species[{self.name}].radius", self.radius, "must be >= 0")


@dataclass
class State:
    """Particles in a box.

    Arrays are float64/int, C-contiguous, shape (N, 3) for vectors. Particle order may change
    (sorting for locality); ``ids`` always name the particles, ``order_by_id()`` restores them.

    Attributes
    ----------
    positions : (N, 3) float64, wrapped into the box [length]
    velocities : (N, 3) float64 [length/time]
    images : (N, 3) int32, periodic crossings, so ``box.unwrap(positions, images)`` is continuous
    ids : (N,) int64, unique particle tags 0..N-1
    typeid : (N,) int32, index into ``species``
    angular_velocities : (N, 3) float64 [1/time], or None for particles that do not rotate
    wrapped : positions are kept in the box (True), or continuous through its faces (False:
        the colloids of an SRD suspension, whose bounce geometry uses continuous paths; then
        ``box.wrapped(positions)`` gives them in the box and ``box`` may be set later)
    """

    box: Box | None
    positions: np.ndarray
    velocities: np.ndarray
    species: list[Species] = field(default_factory=lambda: [Species("srd")])
    images: np.ndarray | None = None
    ids: np.ndarray | None = None
    typeid: np.ndarray | None = None
    angular_velocities: np.ndarray | None = None
    wrapped: bool = True

    def __post_init__(self) -> None:
        self.positions = np.ascontiguousarray(self.positions, dtype=np.float64)
        self.velocities = np.ascontiguousarray(self.velocities, dtype=np.float64)
        n = len(self.positions)
        require(self.positions.shape == (n, 3), "positions.shape", self.positions.shape,
                "must be (N, 3)")
        require(self.velocities.shape == (n, 3), "velocities.shape", self.velocities.shape,
                f"must equal positions.shape ({n}, 3)")
        if self.images is None:
            self.images = np.zeros((n, 3), dtype=np.int32)
        if self.ids is None:
            self.ids = np.arange(n, dtype=np.int64)
        if self.typeid is None:
            self.typeid = np.zeros(n, dtype=np.int32)
        self.images = np.ascontiguousarray(self.images, dtype=np.int32)
        self.ids = np.ascontiguousarray(self.ids, dtype=np.int64)
        self.typeid = np.ascontiguousarray(self.typeid, dtype=np.int32)
        require(bool(((self.typeid >= 0) & (self.typeid < len(self.species))).all()),
                "typeid", "out of range", f"must index the {len(self.species)} species")
        if self.angular_velocities is not None:
            self.angular_velocities = np.ascontiguousarray(self.angular_velocities,
                                                           dtype=np.float64)
            require(self.angular_velocities.shape == (n, 3), "angular_velocities.shape",
                    self.angular_velocities.shape, f"must be ({n}, 3)")
        bad = ~np.isfinite(self.positions).all(axis=1) | ~np.isfinite(self.velocities).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            require(False, "positions/velocities", f"particle id {int(self.ids[i])}",
                    "must be finite")
        if self.wrapped:
            require(self.box is not None, "state.box", None, "must be given for wrapped positions")
            self.box.wrap(self.positions, self.images)

    @property
    def N(self) -> int:
        return len(self.positions)

    @property
    def masses(self) -> np.ndarray:
        """Per-particle mass (N,) [mass]."""
        return np.array([s.mass for s in self.species])[self.typeid]

    @property
    def radius(self) -> np.ndarray:
        """Per-particle radius (N,) [length]."""
        return np.array([s.radius for s in self.species])[self.typeid]

    @property
    def inertia(self) -> np.ndarray:
        """Per-particle moment of inertia (N,) [mass length^2]."""
        return np.array([s.inertia for s in self.species])[self.typeid]

    def retype(self, index: int, species: Species) -> None:
        """Give particle ``index`` the type ``species`` (added to the list if new)."""
        if species not in self.species:
            self.species = [*self.species, species]
        self.typeid[index] = self.species.index(species)

    def momentum(self) -> np.ndarray:
        """Total momentum (3,) [mass length/time]."""
        return (self.masses[:, None] * self.velocities).sum(axis=0)

    def kinetic_energy(self) -> float:
        """Total kinetic energy [energy]."""
        return 0.5 * float((self.masses * (self.velocities**2).sum(axis=1)).sum())

    def temperature(self) -> float:
        """Kinetic temperature kT = 2 KE / (3N - 3) [energy] (centre-of-mass motion removed)."""
        return 2.0 * self.kinetic_energy() / max(3 * self.N - 3, 1)

    def translational_temperature(self) -> float:
        """sum m v^2 / (3N) [energy]: the temperature of particles that exchange momentum with
        a solvent (no degrees of freedom removed)."""
        n = self.N
        return float((self.masses[:, None] * self.velocities**2).sum() / (3 * n)) if n else 0.0

    def angular_momentum(self) -> np.ndarray:
        """sum x × m v + I omega about the origin [mass length^2/time] (continuous positions)."""
        m = self.masses
        orbital = np.cross(self.positions, m[:, None] * self.velocities).sum(axis=0)
        if self.angular_velocities is None:
            return orbital
        return orbital + (self.inertia[:, None] * self.angular_velocities).sum(axis=0)

    def unwrapped_positions(self) -> np.ndarray:
        return self.box.unwrap(self.positions, self.images)

    def permute(self, order: np.ndarray) -> None:
        """Reorder every per-particle array by ``order`` (a permutation of 0..N-1)."""
        for name in ("positions", "velocities", "images", "ids", "typeid", "angular_velocities"):
            if getattr(self, name) is not None:
                setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))

    def order_by_id(self) -> np.ndarray:
        """Indices that put the particles in id order (for output)."""
        return np.argsort(self.ids, kind="stable")
