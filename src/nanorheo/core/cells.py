"""Cell lists: a regular grid of cubic cells over the periodic box, optionally shifted."""

from __future__ import annotations

import numba
import numpy as np

from nanorheo.core import _kernels
from nanorheo.core.box import Box
from nanorheo.core.errors import require


class CellGrid:
    """Cubic cells of edge ``a0`` tiling ``box`` exactly.

    ``bin(positions, shift)`` computes each particle's cell in the grid displaced by ``shift``
    (3,) [length], |shift| <= a0, and sorts the particles by cell (counting sort): afterwards
    ``order[start[c]:start[c+1]]`` lists the particles in cell ``c`` (flat index
    ``(kz * ny + ky) * nx + kx``), in increasing index. With ``walls_z`` the z axis is bounded
    by walls (positions in [0, Lz]) and holds ``layers[2] = nz + 2`` cell layers, kz = 0..nz + 1.
    Binning uses :func:`nanorheo.core._kernels.bin_index`, the same arithmetic as the SRD
    integrator.
    """

    def __init__(self, box: Box, a0: float, walls_z: bool = False):
        require(a0 > 0, "a0", a0, "must be > 0")
        dims = []
        for name, L in zip(("Lx", "Ly", "Lz"), box.lengths, strict=True):
            n = int(round(L / a0))
            require(n >= 1 and abs(n * a0 - L) <= 1e-9 * L, f"box.{name}", L,
                    f"must be a whole number of cells of size a0 = {a0}")
            dims.append(n)
        self.box, self.a0, self.walls_z = box, float(a0), bool(walls_z)
        self.shape = tuple(dims)
        #: cells stored per axis: with walls along z, n_z + 2 layers (the shifted grid's layers
        #: cut by the walls at z = 0 and z = Lz are separate cells, not folded together)
        self.layers = (dims[0], dims[1], dims[2] + 2 if walls_z else dims[2])
        self.ncells = self.layers[0] * self.layers[1] * self.layers[2]
        require(self.ncells < 2**31, "cells", self.ncells, "must be < 2**31")
        self.tables = _kernels.wrap_tables(self.shape, walls_z)
        self.cell = np.empty(0, dtype=np.int32)
        self.order = np.empty(0, dtype=np.int32)
        self.start = np.zeros(self.ncells + 1, dtype=np.int32)
        self._chunks = np.zeros((0, self.ncells), dtype=np.int32)

    def ensure(self, n: int) -> None:
        """Size the per-particle arrays for ``n`` particles."""
        if self.cell.shape[0] != n:
            require(n < 2**31, "particles", n, "must be < 2**31")
            self.cell = np.empty(n, dtype=np.int32)
        self._ensure_sort(n)

    def _ensure_sort(self, n: int) -> None:
        if self.order.shape[0] != n:
            require(n < 2**31, "particles", n, "must be < 2**31")
            self.order = np.empty(n, dtype=np.int32)
        if self._chunks.shape[0] != numba.get_num_threads():
            self._chunks = _kernels.new_chunk_counts(numba.get_num_threads(), self.ncells)

    def offsets(self, shift=None) -> tuple[float, float, float]:
        """Binning offsets (see :func:`nanorheo.core._kernels.bin_index`) for ``shift``."""
        if shift is None:
            return (self.a0, self.a0, self.a0)
        return _kernels.bin_offsets(shift, self.a0)

    def bin_into(self, positions: np.ndarray, shift, cell: np.ndarray) -> None:
        """cell[i] = cell of ``positions[i]`` in the grid shifted by ``shift`` (no sort)."""
        s = np.zeros(3) if shift is None else np.asarray(shift, dtype=np.float64)
        require(bool(np.all(np.abs(s) <= self.a0)), "shift", s, "must satisfy |shift| <= a0")
        ox, oy, oz = self.offsets(s)
        _kernels.bin_cells(positions, 1.0 / self.a0, ox, oy, oz, self.tables, cell)

    def bin(self, positions: np.ndarray, shift: np.ndarray | None = None) -> None:
        """Bin and sort ``positions`` (N, 3) into the grid shifted by ``shift``."""
        self.ensure(len(positions))
        self.bin_into(positions, shift, self.cell)
        self.sort()

    def sort(self) -> None:
        """Counting sort of the current ``cell`` array (already filled by a kernel)."""
        self.sort_cells(self.cell)

    def sort_cells(self, cell: np.ndarray) -> None:
        """Stable counting sort of a given cell array (N,) int32 into ``order``/``start``."""
        self._ensure_sort(len(cell))
        _kernels.counting_sort(cell, self.ncells, self._chunks, self.start, self.order)

    def counts(self) -> np.ndarray:
        """Particles per cell (ncells,)."""
        return np.diff(self.start)

    def members(self, c: int) -> np.ndarray:
        """Indices of the particles in cell ``c``."""
        return self.order[self.start[c]:self.start[c + 1]]
