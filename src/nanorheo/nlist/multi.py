"""A Verlet neighbour list for particles of disparate sizes (LAMMPS ``neighbor multi``)."""

from __future__ import annotations

import math

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.nlist import _kernels


def slab_layers(layers: int) -> np.ndarray:
    """The slab of each of ``layers`` >= 4 z layers for the Newton kernel's two colours: a
    multiple of 4 slabs of whole layers, the layers left over given in turn to the first and
    the second half of each colour's slabs, so that 2 threads (which take a colour's slabs in
    two halves) get equal shares. A function of the layers only: the sums' order does not
    depend on the thread count."""
    count = 4 * (layers // 4)
    half = count // 4
    size = np.ones(count, dtype=np.int64)
    order = [2 * (k + h) + c for c in (0, 1) for k in range(half) for h in (0, half)]
    for s in order[:layers - count]:
        size[s] += 1
    return np.repeat(np.arange(count), size)


class Multi:
    """Pairs closer than their type pair's cutoff + ``buffer``, each type binned in cells of its
    own size: a solvent atom's search visits small cells, a nanoparticle's search of the solvent
    visits the solvent's cells out to its larger cutoff and the solvent finds the few
    nanoparticles in their coarse grid (Shire, Hanley & Stratford, Comput. Part. Mech. 8, 1
    (2021); LAMMPS ``neighbor multi``, one collection per type). Rebuilt when a particle moved
    more than buffer/2 (``builds`` counts the rebuilds).

    Forces register the cutoff of each type pair with :meth:`require`; a type's cells are
    1/``subdivide`` of the list cutoff of its own pair (or of its smallest pair if it has
    none): finer cells visit fewer candidates (a sphere's 4/3 pi r^3 against (2 + 2/s)^3 r^3).
    ``start``, ``neigh``: the neighbours of i are ``neigh[start[i]:start[i+1]]`` (:meth:`row`;
    int32, copied together from the search's rows), grouped by type (those of type b from
    ``start[i] + segment[i, b]``), then by cell and index: a fixed
    order, the same for any thread count, and the per-type groups let the force kernels hoist
    each type pair's parameters. A checkpoint keeps the positions of the last build
    (:meth:`state_dict`), so a restart rebuilds the same list and sums in the same order.
    """

    def __init__(self, buffer: float = 0.3, subdivide: int = 1, newton: bool = True):
        require(buffer >= 0, "nlist.buffer", buffer, "must be >= 0")
        require(isinstance(subdivide, int) and 1 <= subdivide <= 4, "nlist.subdivide",
                subdivide, "must be an integer in 1..4")
        self.buffer, self.subdivide, self.newton = float(buffer), subdivide, bool(newton)
        #: with ``newton``, a sphere's pairs with point particles in the sphere's row alone
        #: (the pair force's kind decides: :data:`nanorheo.force._kernels.OWNER_KIND`)
        self.sphere_rows = True
        #: (T, T): the type pairs kept once (``newton``: point particles with themselves, in
        #: the slabs; spheres with point particles, in the rows of the spheres: ``owner_groups``
        #: (G, 2) each sphere i and point type b in row order, their pairs' offsets
        #: ``owner_first`` (G + 1,) into a pair buffer); (slabs + 1,) starts of
        #: ``slab_members`` (each slab's particles in index order); the longest row; set by a
        #: build
        self.half = np.zeros((0, 0), dtype=np.bool_)
        self.longest_row = 0
        self.owner_groups = np.zeros((0, 2), dtype=np.int64)
        self.owner_first = np.zeros(1, dtype=np.int64)
        self.slab_start = np.zeros(1, dtype=np.int64)
        self.slab_members = np.zeros(0, dtype=np.int64)
        self._type_capacity = None
        self._restore = None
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
                f"must be <= half the shortest box edge ({half:.6g}; a box that NPT shrinks "
                "must start larger)")
        own = np.array([cut[a, a] if cut[a, a] > 0 else
                        (cut[a][cut[a] > 0].min() if (cut[a] > 0).any() else half)
                        for a in range(t)])
        ncell = np.maximum(1, np.floor(self.subdivide * box.lengths[None, :] / own[:, None])
                           ).astype(np.int64)
        width = box.lengths[None, :] / ncell
        reach = np.zeros((t, t, 3), dtype=np.int64)
        for a in range(t):
            for b in range(t):
                reach[a, b] = np.ceil(cut[a, b] / width[b] - 1e-12).astype(np.int64)
        offset = np.concatenate([[0], np.cumsum(ncell.prod(axis=1))]).astype(np.int64)
        # Newton's third law for the first point type with itself (the solvent), when its
        # grid has >= 4 z layers and a stencil that does not wrap onto itself
        half_type, slabs = -1, np.zeros(0, dtype=np.int64)
        if self.newton:
            for a in range(t):
                if species[a].radius == 0.0 and cut[a, a] > 0:
                    if ncell[a, 2] >= 4 and bool((2 * reach[a, a] + 1 < ncell[a]).all()):
                        half_type, slabs = a, slab_layers(int(ncell[a, 2]))
                    break
        # and for the pairs of a sphere with point particles: in the sphere's row alone
        owner = np.zeros((t, t), dtype=np.bool_)
        if self.newton and self.sphere_rows:
            for a, sa in enumerate(species):
                for b, sb in enumerate(species):
                    owner[a, b] = sa.radius > 0.0 and sb.radius == 0.0 and cut[a, b] > 0
        search = cut * cut
        search[owner.T] = 0.0  # the point particle's row leaves the pair to the sphere's
        self._tables_value = (search, ncell, offset, reach, half_type, slabs, owner)
        self._tables_key = key
        return self._tables_value

    def _capacity(self, typeid: np.ndarray, cut: np.ndarray, volume: float,
                  half_type: int = -1) -> np.ndarray:
        """Row capacity per type: 1.3 x the neighbours expected in a uniform system (half of
        the pairs kept once) + 16, or what a previous build needed."""
        number = np.bincount(typeid, minlength=len(cut)) / volume
        sphere = 4.0 / 3.0 * np.pi * cut**3 * number[None, :]
        if half_type >= 0:
            sphere[half_type, half_type] *= 0.5
        expected = sphere.sum(axis=1)
        guess = np.ceil(1.3 * expected + 16).astype(np.int64)
        if self._type_capacity is None or len(self._type_capacity) != len(guess):
            self._type_capacity = guess
        return np.maximum(self._type_capacity, guess)

    def update(self, x: np.ndarray, box: Box, typeid: np.ndarray, species,
               force: bool = False) -> bool:
        """Rebuild for wrapped positions ``x`` (N, 3) of types ``typeid`` if needed; returns
        whether it was rebuilt. After :meth:`load_state_dict` the first build is made from the
        saved positions of the last build, so a restarted run has the very same list."""
        require(self.cutoffs, "nlist.r_cut", 0, "must be set by a force")
        require(not box.sheared, "nlist.Multi", "Lees–Edwards box",
                "is not supported yet (comes with SLLOD)")
        if self._restore is not None and self._restore[0].shape == x.shape:
            x0, lengths = self._restore  # the box of that build (NPT moves it)
            then = Box(*lengths) if lengths is not None else box
            self._build(x0, then, typeid, self._tables(species, then))
            self._restore = None
            self.builds -= 1  # the continued run had built this list already
        elif self._restore is not None:
            self._restore = None
        tables = self._tables(species, box)
        if not force and self._x0 is not None and self._x0.shape == x.shape:
            moved = _kernels.max_displacement_sq(x, self._x0, box.lengths, 0.0)
            if math.sqrt(moved) < 0.5 * self.buffer:
                return False
        self._build(x, box, typeid, tables)
        return True

    def _build(self, x, box, typeid, tables) -> None:
        rc2, ncell, offset, reach, half_type, slabs, owner = tables
        self.neigh = self._x0 = None  # the old list's memory back before the search's rows
        typeid = np.ascontiguousarray(typeid, dtype=np.int32)
        order, cstart = _kernels.bin_collections(x, box.lengths, typeid.astype(np.int64), ncell,
                                                 offset)
        cap_type = self._capacity(typeid, np.sqrt(rc2), box.volume, half_type)
        while True:
            capacity = cap_type[typeid]
            first = np.zeros(len(x) + 1, dtype=np.int64)
            np.cumsum(capacity, out=first[1:])
            rows = np.empty(first[-1], dtype=np.int32)
            counts = np.empty(len(x), dtype=np.int64)
            segment = np.empty((len(x), len(ncell) + 1), dtype=np.int32)
            _kernels.multi_neighbor_rows(x, box.lengths, typeid, rc2, ncell, offset, reach,
                                         order, cstart, first, capacity, rows, counts, segment,
                                         half_type)
            over = counts > capacity
            if not over.any():
                break
            for t in np.unique(typeid[over]):
                cap_type[t] = int(1.25 * counts[typeid == t].max()) + 16
        self._type_capacity = cap_type
        start = np.zeros(len(x) + 1, dtype=np.int64)
        np.cumsum(counts, out=start[1:])
        neigh = np.empty(start[-1], dtype=np.int32)
        _kernels.compact_rows(rows, first, counts, start, neigh)
        self.start, self.neigh, self.segment = start, neigh, segment  # contiguous: faster sums
        t = len(ncell)
        self.half = owner | owner.T
        self.longest_row = int(counts.max()) if len(counts) else 0
        del rows  # the search's rows: copied into neigh
        spheres = np.flatnonzero(owner.any(axis=1)[typeid])
        points = np.flatnonzero(owner.any(axis=0))
        mine = owner[typeid[spheres][:, None], points[None, :]]
        self.owner_groups = np.stack([np.repeat(spheres, mine.sum(axis=1)),
                                      np.tile(points, len(spheres))[mine.ravel()]],
                                     axis=1).astype(np.int64)
        size = segment[self.owner_groups[:, 0], self.owner_groups[:, 1] + 1] - \
            segment[self.owner_groups[:, 0], self.owner_groups[:, 1]]
        self.owner_first = np.concatenate([[0], np.cumsum(size)]).astype(np.int64)
        self.slab_start = np.zeros(1, dtype=np.int64)
        self.slab_members = np.zeros(0, dtype=np.int64)
        if half_type >= 0:  # slabs of whole z layers of that type's grid (slab_layers)
            self.half[half_type, half_type] = True
            mine = np.flatnonzero(typeid == half_type)
            nz = ncell[half_type, 2]  # the binning's own expression: the same layers
            layer = np.clip((x[mine, 2] / box.Lz * nz).astype(np.int64), 0, nz - 1)
            slab = slabs[layer]
            members = np.argsort(slab, kind="stable")
            self.slab_start = np.searchsorted(slab[members],
                                              np.arange(slabs[-1] + 2)).astype(np.int64)
            self.slab_members = mine[members].astype(np.int64)
        self._x0 = x.copy()
        self._box0 = box.lengths.copy()
        self.builds += 1

    def row(self, i: int) -> np.ndarray:
        """The neighbours of particle ``i`` (in list order)."""
        return self.neigh[self.start[i]:self.start[i + 1]]

    @property
    def pairs(self) -> int:
        """Listed pairs (a pair kept once counts once)."""
        return int(self.segment[:, -1].sum())

    def state_dict(self) -> dict:
        """The positions and box edges of the last build (a checkpoint keeps them)."""
        if self._x0 is None:
            return {}
        return {"x0": self._x0.copy(), "box0": self._box0.copy(), "builds": self.builds}

    def load_state_dict(self, state: dict) -> None:
        if "builds" in state:
            self.builds = int(state["builds"])
        if "x0" in state:
            lengths = np.asarray(state["box0"], dtype=np.float64) if "box0" in state else None
            self._restore = (np.ascontiguousarray(state["x0"], dtype=np.float64), lengths)
