"""Orthorhombic periodic simulation box, optionally sheared by Lees–Edwards boundaries."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nanorheo.core import _kernels
from nanorheo.core.errors import require


@dataclass
class Box:
    """Periodic box ``[0, Lx) x [0, Ly) x [0, Lz)`` [length units of the solver].

    Parameters
    ----------
    Lx, Ly, Lz
        Edge lengths, > 0.
    shear_rate
        Lees–Edwards shear rate gamma_dot [1/time] (flow x, gradient z); 0 for a plain periodic
        box. The image above (z + Lz) slides along x at ``shear_velocity`` U = gamma_dot Lz and
        at time t is displaced by ``shear_offset`` delta(t) = U t mod Lx (Lees & Edwards,
        J. Phys. C 5, 1921 (1972)). :meth:`set_time` moves the offset; every solver reads it
        here. (A tilted box, LAMMPS' triclinic xz, would add a tilt factor beside the offset.)
    shear_offset
        delta [length], in [0, Lx): the offset at the box's current time.
    """

    Lx: float
    Ly: float
    Lz: float
    shear_offset: float = 0.0
    shear_rate: float = 0.0

    def __post_init__(self) -> None:
        for name in ("Lx", "Ly", "Lz"):
            value = getattr(self, name)
            require(np.isfinite(value) and value > 0, f"box.{name}", value, "must be > 0")
            setattr(self, name, float(value))
        require(math.isfinite(self.shear_rate), "shear.rate", self.shear_rate, "must be finite")
        self.shear_rate = float(self.shear_rate)
        self.shear_offset = float(self.shear_offset)

    @property
    def lengths(self) -> np.ndarray:
        """Edge lengths as an array of shape (3,)."""
        return np.array([self.Lx, self.Ly, self.Lz])

    @property
    def volume(self) -> float:
        return self.Lx * self.Ly * self.Lz

    @property
    def sheared(self) -> bool:
        """Lees–Edwards boundaries (a non-zero shear rate)."""
        return self.shear_rate != 0.0

    @property
    def shear_velocity(self) -> float:
        """U = gamma_dot Lz [length/time]: the speed of the image above relative to the box."""
        return self.shear_rate * self.Lz

    def offset_at(self, time: float) -> float:
        """delta(t) = U t mod Lx [length], in [0, Lx) (0 without shear)."""
        d = math.fmod(self.shear_velocity * time, self.Lx)
        return d + self.Lx if d < 0.0 else (0.0 if d >= self.Lx else d)

    def set_time(self, time: float) -> float:
        """Move the Lees–Edwards offset to ``time`` [time]; returns it [length]."""
        self.shear_offset = self.offset_at(time) if self.sheared else 0.0
        return self.shear_offset

    def wrap(self, positions: np.ndarray, images: np.ndarray | None = None) -> None:
        """Wrap positions (N, 3) into the box in place, counting crossings in ``images``."""
        L = self.lengths
        if images is not None and len(positions) > 0 and positions.flags.c_contiguous:
            _kernels.wrap_in_place(positions, images, L)
            return
        shift = np.floor(positions / L)
        positions -= shift * L
        # a tiny negative x rounds to x + L == L: fold that onto 0, one image up
        edge = positions >= L
        positions[edge] = 0.0
        shift += edge
        if images is not None:
            images += shift.astype(images.dtype)

    def wrapped(self, positions: np.ndarray, offset: float | None = None) -> np.ndarray:
        """A copy of continuous positions (N, 3) wrapped into the box at the current offset
        (or at ``offset`` [length]): f passes through the z boundary also move a point by
        -f delta along x."""
        L = self.lengths
        x = np.array(positions, dtype=np.float64)
        f = np.floor(x[:, 2] / L[2])
        x[:, 2] -= f * L[2]
        x[:, 0] -= f * (self.shear_offset if offset is None else offset)
        x[:, :2] -= L[:2] * np.floor(x[:, :2] / L[:2])
        return x

    def nearest_image(self, d: np.ndarray) -> np.ndarray:
        """The nearest periodic images of separations ``d`` (..., 3) [length] (through the z
        faces with the Lees–Edwards offset)."""
        d = np.array(d, dtype=np.float64)
        n = np.floor(d[..., 2] / self.Lz + 0.5)
        d[..., 0] -= n * self.shear_offset
        d[..., 2] -= n * self.Lz
        for k, length in ((0, self.Lx), (1, self.Ly)):
            d[..., k] -= length * np.floor(d[..., k] / length + 0.5)
        return d

    def unwrap(self, positions: np.ndarray, images: np.ndarray) -> np.ndarray:
        """Unwrapped positions ``x + n L`` (N, 3) [length]."""
        return positions + images * self.lengths

    def to_dict(self) -> dict:
        return {"Lx": self.Lx, "Ly": self.Ly, "Lz": self.Lz, "shear_offset": self.shear_offset,
                "shear_rate": self.shear_rate}
