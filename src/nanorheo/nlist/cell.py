"""A cell-list Verlet neighbour list (full lists in CSR form, with a skin)."""

from __future__ import annotations

import math

import numpy as np

from nanorheo.core._kernels import min_image
from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.nlist import _kernels


class Cell:
    """Pairs closer than ``r_cut + buffer``, rebuilt when a particle moved more than buffer/2.

    ``r_cut``: the largest cutoff of the forces using the list (``None``: each force adds its
    own with :meth:`require`). ``start``, ``neigh``: the neighbours of i are
    ``neigh[start[i]:start[i+1]]``, in increasing index. ``builds`` counts the rebuilds.
    In a sheared box pairs through the z boundary drift apart by the change of the Lees–Edwards
    offset, which counts against the buffer.
    """

    def __init__(self, buffer: float = 0.3, r_cut: float | None = None):
        require(buffer >= 0, "nlist.buffer", buffer, "must be >= 0")
        self.buffer = float(buffer)
        self.r_cut = 0.0
        if r_cut is not None:
            self.require(r_cut)
        self._x0: np.ndarray | None = None
        self._delta0 = 0.0
        self.builds = 0

    def require(self, r_cut: float, pair: tuple[str, str] | None = None) -> None:
        """Make the list reach at least ``r_cut`` [length] (a force's largest cutoff; one
        cutoff for every type ``pair``)."""
        require(r_cut > 0, "nlist.r_cut", r_cut, "must be > 0")
        if r_cut > self.r_cut:
            self.r_cut = float(r_cut)
            self._x0 = None

    def cells(self, box: Box) -> np.ndarray:
        r = self.r_cut + self.buffer
        return np.maximum(1, np.floor(box.lengths / r)).astype(np.int64)

    def update(self, x: np.ndarray, box: Box, typeid: np.ndarray | None = None, species=None,
               force: bool = False) -> bool:
        """Rebuild for wrapped positions ``x`` (N, 3) if needed (one cutoff for all types:
        ``typeid`` and ``species`` are not needed); returns whether it was rebuilt."""
        require(self.r_cut > 0, "nlist.r_cut", self.r_cut, "must be set by a force")
        delta = box.shear_offset
        if not force and self._x0 is not None and self._x0.shape == x.shape:
            moved = _kernels.max_displacement_sq(x, self._x0, box.lengths, delta)
            if delta == 0.0 and self._delta0 == 0.0:
                if moved < (0.5 * self.buffer) ** 2:
                    return False
            else:
                slide = abs(min_image(delta - self._delta0, box.Lx))
                if 2.0 * math.sqrt(moved) + slide < self.buffer:
                    return False
        self.start, self.neigh = _kernels.neighbor_list(x, box.lengths, self.r_cut + self.buffer,
                                                        self.cells(box), float(delta))
        self._x0 = x.copy()
        self._delta0 = float(delta)
        self.builds += 1
        return True

    def row(self, i: int) -> np.ndarray:
        """The neighbours of particle ``i``."""
        return self.neigh[self.start[i]:self.start[i + 1]]
