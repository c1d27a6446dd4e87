"""A Verlet neighbour list for particles of disparate sizes (LAMMPS ``neighbor multi``)."""

from __future__ import annotations

import math

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.nlist import _kernels


class Multi:
    """Pairs closer than their type pair's cutoff + ``buffer``, each type binned in cells of its
    own size: a solvent atom's search visits small cells, a nanoparticle's search of the solvent
    visits the solvent's cells out to its larger cutoff and the solvent finds the few
    nanoparticles in their coarse grid (Shire, Hanley & Stratford, Comput. Part. Mech. 8, 1
    (2021); LAMMPS ``neighbor multi``, one collection per type). Rebuilt when a particle moved
    more than buffer/2 (``builds`` counts the rebuilds).

    Forces register the cutoff of each type pair with :meth:`require`; a type's cell size is
    the list cutoff of its own pair (or of its smallest pair if it has none). ``start``,
    ``neigh``: the neighbours of i are ``neigh[start[i]:start[i+1]]``, in increasing index.
    """

    def __init__(self, buffer: float = 0.3):
        require(buffer >= 0, "nlist.buffer", buffer, "must be >= 0")
        self.buffer = float(buffer)
        self.cutoffs: dict[tuple[str, str], float] = {}
        self.r_cut = 0.0
        self.builds = 0
        self._x0: np.ndarray | None = None
        self._tables_key = None

    def require(self, r_cut: float, pair: tuple[str, str] | None = None) -> None:
        """Make the list reach at least ``r_cut`` [length] for the type ``pair`` (every type
        pair when None)."""
        require(r_cut > 0, "nlist.r_cut", r_cut, "must be > 0")
        key = ("*", "*") if pair is None else tuple(sorted(pair))
        if r_cut > self.cutoffs.get(key, 0.0):
            self.cutoffs[key] = float(r_cut)
            self.r_cut = max(self.r_cut, float(r_cut))
            self._x0 = None
            self._tables_key = None

    def _tables(self, species, box: Box):
        key = (id(species), len(species), box.Lx, box.Ly, box.Lz)
        if self._tables_key == key:
            return self._tables_value
        t = len(species)
        every = self.cutoffs.get(("*", "*"), 0.0)
        cut = np.zeros((t, t))
        for a, sa in enumerate(species):
            for b, sb in enumerate(species):
                rc = max(every, self.cutoffs.get(tuple(sorted((sa.name, sb.name))), 0.0))
                cut[a, b] = rc + self.buffer if rc > 0 else 0.0
        half = 0.5 * float(box.lengths.min())
        worst = float(cut.max())
        require(worst <= half, "nlist cutoff + buffer", round(worst, 6),
                f"must be <= half the shortest box edge ({half:.6g})")
        own = np.array([cut[a, a] if cut[a, a] > 0 else
                        (cut[a][cut[a] > 0].min() if (cut[a] > 0).any() else half)
                        for a in range(t)])
        ncell = np.maximum(1, np.floor(box.lengths[None, :] / own[:, None])).astype(np.int64)
        width = box.lengths[None, :] / ncell
        reach = np.zeros((t, t, 3), dtype=np.int64)
        for a in range(t):
            for b in range(t):
                reach[a, b] = np.ceil(cut[a, b] / width[b] - 1e-12).astype(np.int64)
        offset = np.concatenate([[0], np.cumsum(ncell.prod(axis=1))]).astype(np.int64)
        self._tables_value = (cut * cut, ncell, offset, reach)
        self._tables_key = key
        return self._tables_value

    def update(self, x: np.ndarray, box: Box, typeid: np.ndarray, species,
               force: bool = False) -> bool:
        """Rebuild for wrapped positions ``x`` (N, 3) of types ``typeid`` if needed; returns
        whether it was rebuilt."""
        require(self.cutoffs, "nlist.r_cut", 0, "must be set by a force")
        require(not box.sheared, "nlist.Multi", "Lees–Edwards box",
                "is not supported yet (comes with SLLOD)")
        rc2, ncell, offset, reach = self._tables(species, box)
        if not force and self._x0 is not None and self._x0.shape == x.shape:
            moved = _kernels.max_displacement_sq(x, self._x0, box.lengths, 0.0)
            if math.sqrt(moved) < 0.5 * self.buffer:
                return False
        collection = np.ascontiguousarray(typeid, dtype=np.int64)
        order, cstart = _kernels.bin_collections(x, box.lengths, collection, ncell, offset)
        self.start, self.neigh = _kernels.multi_neighbor_list(
            x, box.lengths, typeid, collection, rc2, ncell, offset, reach, order, cstart)
        self._x0 = x.copy()
        self.builds += 1
        return True
