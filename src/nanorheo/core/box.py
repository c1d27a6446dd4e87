"""Orthorhombic periodic simulation box, with room for a Lees–Edwards offset."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nanorheo.core.errors import require


@dataclass
class Box:
    """Periodic box ``[0, Lx) x [0, Ly) x [0, Lz)`` [length units of the solver].

    Parameters
    ----------
    Lx, Ly, Lz
        Edge lengths, > 0.
    shear_offset
        Lees–Edwards displacement along x of the image above in z [length]; 0 for a plain
        periodic box. Kept here so sheared boxes share one type (Lees & Edwards, J. Phys. C 5,
        1921 (1972)).
    """

    Lx: float
    Ly: float
    Lz: float
    shear_offset: float = 0.0

    def __post_init__(self) -> None:
        for name in ("Lx", "Ly", "Lz"):
            value = getattr(self, name)
            require(np.isfinite(value) and value > 0, f"box.{name}", value, "must be > 0")
            setattr(self, name, float(value))

    @property
    def lengths(self) -> np.ndarray:
        """Edge lengths as an array of shape (3,)."""
        return np.array([self.Lx, self.Ly, self.Lz])

    @property
    def volume(self) -> float:
        return self.Lx * self.Ly * self.Lz

    def wrap(self, positions: np.ndarray, images: np.ndarray | None = None) -> None:
        """Wrap positions (N, 3) into the box in place, counting crossings in ``images``."""
        L = self.lengths
        shift = np.floor(positions / L)
        positions -= shift * L
        # a tiny negative x rounds to x + L == L: fold that onto 0, one image up
        edge = positions >= L
        positions[edge] = 0.0
        shift += edge
        if images is not None:
            images += shift.astype(images.dtype)

    def unwrap(self, positions: np.ndarray, images: np.ndarray) -> np.ndarray:
        """Unwrapped positions ``x + n L`` (N, 3) [length]."""
        return positions + images * self.lengths

    def to_dict(self) -> dict:
        return {"Lx": self.Lx, "Ly": self.Ly, "Lz": self.Lz, "shear_offset": self.shear_offset}
