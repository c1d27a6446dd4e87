"""Particle state as a structure of arrays: positions, velocities, images, ids, species."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require


@dataclass(frozen=True)
class Species:
    """A particle type. ``mass`` [mass units], ``radius`` [length] (0 for point particles)."""

    name: str
    mass: float = 1.0
    radius: float = 0.0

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
    """

    box: Box
    positions: np.ndarray
    velocities: np.ndarray
    species: list[Species] = field(default_factory=lambda: [Species("srd")])
    images: np.ndarray | None = None
    ids: np.ndarray | None = None
    typeid: np.ndarray | None = None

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
        bad = ~np.isfinite(self.positions).all(axis=1) | ~np.isfinite(self.velocities).all(axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            require(False, "positions/velocities", f"particle id {int(self.ids[i])}",
                    "must be finite")
        self.box.wrap(self.positions, self.images)

    @property
    def N(self) -> int:
        return len(self.positions)

    @property
    def masses(self) -> np.ndarray:
        """Per-particle mass (N,) [mass]."""
        return np.array([s.mass for s in self.species])[self.typeid]

    def momentum(self) -> np.ndarray:
        """Total momentum (3,) [mass length/time]."""
        return (self.masses[:, None] * self.velocities).sum(axis=0)

    def kinetic_energy(self) -> float:
        """Total kinetic energy [energy]."""
        return 0.5 * float((self.masses * (self.velocities**2).sum(axis=1)).sum())

    def temperature(self) -> float:
        """Kinetic temperature kT = 2 KE / (3N - 3) [energy] (centre-of-mass motion removed)."""
        return 2.0 * self.kinetic_energy() / max(3 * self.N - 3, 1)

    def unwrapped_positions(self) -> np.ndarray:
        return self.box.unwrap(self.positions, self.images)

    def permute(self, order: np.ndarray) -> None:
        """Reorder every per-particle array by ``order`` (a permutation of 0..N-1)."""
        for name in ("positions", "velocities", "images", "ids", "typeid"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))

    def order_by_id(self) -> np.ndarray:
        """Indices that put the particles in id order (for output)."""
        return np.argsort(self.ids, kind="stable")
