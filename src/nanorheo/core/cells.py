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
    (3,) and sorts the particles by cell (counting sort): afterwards ``order[start[c]:start[c+1]]``
    lists the particles in cell ``c`` (flat index ``(kz * ny + ky) * nx + kx``).
    """

    def __init__(self, box: Box, a0: float):
        require(a0 > 0, "a0", a0, "must be > 0")
        dims = []
        for name, L in zip(("Lx", "Ly", "Lz"), box.lengths, strict=True):
            n = int(round(L / a0))
            require(n >= 1 and abs(n * a0 - L) <= 1e-9 * L, f"box.{name}", L,
                    f"must be a whole number of cells of size a0 = {a0}")
            dims.append(n)
        self.box, self.a0 = box, float(a0)
        self.shape = tuple(dims)
        self.ncells = dims[0] * dims[1] * dims[2]
        self.cell = np.empty(0, dtype=np.int32)
        self.order = np.empty(0, dtype=np.int32)
        self.start = np.zeros(self.ncells + 1, dtype=np.int32)
        self._chunks = _kernels.new_chunk_counts(numba.get_num_threads(), self.ncells)

    def ensure(self, n: int) -> None:
        """Size the per-particle arrays for ``n`` particles."""
        if self.cell.shape[0] != n:
            require(n < 2**31, "particles", n, "must be < 2**31")
            self.cell = np.empty(n, dtype=np.int32)
            self.order = np.empty(n, dtype=np.int32)
        if self._chunks.shape[0] != numba.get_num_threads():
            self._chunks = _kernels.new_chunk_counts(numba.get_num_threads(), self.ncells)

    def bin(self, positions: np.ndarray, shift: np.ndarray | None = None) -> None:
        """Bin and sort ``positions`` (N, 3) into the grid shifted by ``shift``."""
        self.ensure(len(positions))
        s = np.zeros(3) if shift is None else np.asarray(shift, dtype=np.float64)
        nx, ny, nz = self.shape
        _kernels.bin_particles(positions, s, 1.0 / self.a0, nx, ny, nz, self.cell)
        self.sort()

    def sort(self) -> None:
        """Counting sort of the current ``cell`` array (already filled by a kernel)."""
        _kernels.counting_sort(self.cell, self.ncells, self._chunks, self.start, self.order)

    def counts(self) -> np.ndarray:
        """Particles per cell (ncells,)."""
        return np.diff(self.start)

    def members(self, c: int) -> np.ndarray:
        """Indices of the particles in cell ``c``."""
        return self.order[self.start[c]:self.start[c + 1]]
