"""numba kernels of neighbour lists: cell binning, full Verlet lists in CSR form, the skin test,
and a point-in-spheres query.

Lists are full (each pair stored for both particles) with neighbours in increasing index, so force
loops over particles are race-free and sum in a fixed order: bit-identical for any thread count.
"""

import math

import numpy as np
from numba import njit, prange

from nanorheo.core._kernels import min_image, nearest_image, sheared_image


@njit(cache=True)
def _cell_coords(x, L, ncell):
    n = x.shape[0]
    cc = np.empty((n, 3), dtype=np.int64)
    for i in range(n):
        for k in range(3):
            c = int(x[i, k] / L[k] * ncell[k])
            cc[i, k] = min(max(c, 0), ncell[k] - 1)
    return cc


@njit(cache=True)
def _bin(x, L, ncell):
    """Cell list of positions: (cell coordinates (N, 3), indices sorted by flat cell (stable),
    cell starts (ncells + 1)) for ``ncell`` cells per axis."""
    cc = _cell_coords(x, L, ncell)
    ncells = ncell[0] * ncell[1] * ncell[2]
    flat = (cc[:, 2] * ncell[1] + cc[:, 1]) * ncell[0] + cc[:, 0]
    order = np.argsort(flat, kind="mergesort")
    cstart = np.zeros(ncells + 1, dtype=np.int64)
    for i in range(x.shape[0]):
        cstart[flat[i] + 1] += 1
    for c in range(ncells):
        cstart[c + 1] += cstart[c]
    return cc, order, cstart


@njit(parallel=True, cache=True)
def neighbor_list(x, L, rcut, ncell, delta):
    """Full neighbour list in CSR form: the neighbours of i are ``neigh[start[i]:start[i+1]]``
    (all j != i with minimum-image distance < rcut, in increasing j). ``ncell`` (3,) cells per
    axis, each at least rcut wide (or 1 cell: then all pairs are checked).

    Lees–Edwards (``delta`` != 0, the x offset of the image above): distances through the z
    boundary are to the sheared image (:func:`sheared_image`); the cell layers beyond it are
    searched around x + delta (below the bottom) or x - delta (above the top); with fewer than
    3 cells along x or z every pair is checked.
    """
    n = x.shape[0]
    if delta != 0.0 and (ncell[0] < 3 or ncell[2] < 3):
        ncell = np.ones(3, dtype=np.int64)  # one cell: all pairs
    cc, order, cstart = _bin(x, L, ncell)
    hx = L[0] / ncell[0]
    rc2 = rcut * rcut
    counts = np.zeros(n, dtype=np.int64)
    for phase in range(2):
        if phase == 1:
            start = np.zeros(n + 1, dtype=np.int64)
            for i in range(n):
                start[i + 1] = start[i] + counts[i]
            neigh = np.empty(start[n], dtype=np.int64)
        for i in prange(n):
            k = 0
            base = start[i] if phase == 1 else 0
            # visit each distinct neighbouring cell once (small grids wrap onto themselves)
            seen = np.full(27, -1, dtype=np.int64)
            nseen = 0
            for dz in range(-1, 2):
                kz = cc[i, 2] + dz
                bx = cc[i, 0]  # the x cell to search around in this layer
                if delta != 0.0 and (kz < 0 or kz >= ncell[2]):
                    xs = x[i, 0] + (delta if kz < 0 else -delta)
                    bx = int(math.floor((xs - L[0] * math.floor(xs / L[0])) / hx))
                    bx = min(max(bx, 0), ncell[0] - 1)
                for dy in range(-1, 2):
                    for dx in range(-1, 2):
                        cx = (bx + dx) % ncell[0]
                        cy = (cc[i, 1] + dy) % ncell[1]
                        cz = kz % ncell[2]
                        c = (cz * ncell[1] + cy) * ncell[0] + cx
                        dup = False
                        for s in range(nseen):
                            if seen[s] == c:
                                dup = True
                        if dup:
                            continue
                        seen[nseen] = c
                        nseen += 1
                        for q in range(cstart[c], cstart[c + 1]):
                            j = order[q]
                            if j == i:
                                continue
                            ex, ey, ez, _ = sheared_image(x[i, 0] - x[j, 0], x[i, 1] - x[j, 1],
                                                          x[i, 2] - x[j, 2], L, delta)
                            r2 = ex * ex + ey * ey + ez * ez
                            if r2 < rc2:
                                if phase == 1:
                                    neigh[base + k] = j
                                k += 1
            if phase == 0:
                counts[i] = k
            else:
                # increasing j, so the force sums do not depend on the cell visiting order
                neigh[base:base + k] = np.sort(neigh[base:base + k])
    return start, neigh


@njit(cache=True)
def max_displacement_sq(x, x0, L, delta):
    """Largest squared minimum-image displacement [length^2] between two (N, 3) configurations
    (the Verlet-skin test of a neighbour list, without numpy temporaries); ``delta``: the
    Lees–Edwards offset (a move through the sheared boundary counts as its image's)."""
    m = 0.0
    for i in range(x.shape[0]):
        ex, ey, ez, _ = sheared_image(x[i, 0] - x0[i, 0], x[i, 1] - x0[i, 1],
                                      x[i, 2] - x0[i, 2], L, delta)
        m = max(m, ex * ex + ey * ey + ez * ez)
    return m


@njit(parallel=True, cache=True)
def inside_spheres(points, centers, radius, L, ncell):
    """mask[i] = point i lies inside (distance < radius) any of the spheres (minimum image).
    Spheres are binned in ``ncell`` cells per axis, each at least as wide as the largest
    diameter."""
    _, order, cstart = _bin(centers, L, ncell)
    n = points.shape[0]
    mask = np.zeros(n, dtype=np.bool_)
    for i in prange(n):
        px = [0, 0, 0]
        for k in range(3):
            px[k] = min(max(int(points[i, k] / L[k] * ncell[k]), 0), ncell[k] - 1)
        for dz in range(-1, 2):
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    c = ((((px[2] + dz) % ncell[2]) * ncell[1] + (px[1] + dy) % ncell[1])
                         * ncell[0] + (px[0] + dx) % ncell[0])
                    for q in range(cstart[c], cstart[c + 1]):
                        s = order[q]
                        r2 = 0.0
                        for d in range(3):
                            dd = min_image(points[i, d] - centers[s, d], L[d])
                            r2 += dd * dd
                        if r2 < radius[s] * radius[s]:
                            mask[i] = True
    return mask


@njit(cache=True)
def bin_collections(x, L, collection, ncell, cell_offset):
    """Bin each particle in the cell grid of its collection by a stable counting sort:
    (particle indices ordered by (collection, cell), then index; starts (total cells + 1) into
    them). ``collection`` (N,), ``ncell`` (C, 3) cells per axis, ``cell_offset`` (C + 1,) the
    first flat cell of each grid."""
    n = x.shape[0]
    flat = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = collection[i]
        k = 0
        for d in range(2, -1, -1):
            m = int(x[i, d] / L[d] * ncell[c, d])
            k = k * ncell[c, d] + min(max(m, 0), ncell[c, d] - 1)
        flat[i] = cell_offset[c] + k
    total = cell_offset[-1]
    cstart = np.zeros(total + 1, dtype=np.int64)
    for i in range(n):
        cstart[flat[i] + 1] += 1
    for c in range(total):
        cstart[c + 1] += cstart[c]
    fill = cstart[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[flat[i]]] = i
        fill[flat[i]] += 1
    return order, cstart


#: runs of cells the neighbour search hands to the threads (each with its own buffers; the rows do
#: not depend on it or on the thread count)
CELL_CHUNKS = 256


@njit(parallel=True, cache=True)
def multi_neighbor_rows(x, L, typeid, rc2, ncell, cell_offset, reach, order, cstart, first,
                        capacity, rows, counts, segment, half_type):
    """Neighbour rows for particles of disparate sizes, in the manner of LAMMPS ``neighbor
    multi`` (Shire, Hanley & Stratford, Comput. Part. Mech. 8, 1 (2021)): the particles of
    type A in a cell of A's grid search the particles of each type B in B's own grid, over the
    B cells that the A cell's extent widened by the cutoff covers (``reach[A, B, d]`` cells
    either side for equal grids; the whole axis once when the stencil would wrap onto itself);
    j is a neighbour when r^2 < ``rc2[ti, tj]`` (the list cutoff of the type pair; 0: never).
    The work is cell-major: each (cell, type) stencil's candidates are gathered once into a
    contiguous buffer, then every particle of the cell runs over it (distances in one
    vectorisable pass, the row written in a second). Row i is written to
    ``rows[first[i]:first[i] + capacity[i]]`` in a fixed order
    (types, cells, index), ``counts[i]`` = its full length (more than the capacity: the row was
    cut short), ``segment[i, b]`` = where its neighbours of type b begin (``segment[i, T]`` =
    its length). The pairs of type ``half_type`` with itself (-1: none) are kept once
    (Newton's third law, LAMMPS' half/bin/newton): i's row holds the j of its own cell with
    j > i and those of the forward half of the stencil (a later z layer, or the same layer and
    a later y row, or the same row and a later x cell), so j's z layer is i's or the next.
    Positions wrapped into the box; grids and order from :func:`bin_collections`."""
    n = x.shape[0]
    ntypes = ncell.shape[0]
    halfL = 0.5 * L
    xs = np.empty((n, 3))  # the positions in binned order: a cell's candidates are contiguous
    for q in prange(n):
        for d in range(3):
            xs[q, d] = x[order[q], d]
    total = cell_offset[ntypes]
    grid = np.empty(total, dtype=np.int64)  # the type whose grid each flat cell belongs to
    for a in range(ntypes):
        for c in range(cell_offset[a], cell_offset[a + 1]):
            grid[c] = a
    # per-thread candidate buffers, as long as the largest stencil can hold
    fullest = np.zeros(ntypes, dtype=np.int64)
    for b in range(ntypes):
        for c in range(cell_offset[b], cell_offset[b + 1]):
            fullest[b] = max(fullest[b], cstart[c + 1] - cstart[c])
    longest = 1
    for a in range(ntypes):
        for b in range(ntypes):
            if rc2[a, b] == 0.0:
                continue
            cells = 1
            for d in range(3):
                wa, wb = L[d] / ncell[a, d], L[d] / ncell[b, d]
                span = 2 * reach[a, b, d] + 1 if a == b else \
                    int(math.ceil((wa + 2.0 * math.sqrt(rc2[a, b])) / wb)) + 2
                cells *= min(span, ncell[b, d])
            have = cstart[cell_offset[b + 1]] - cstart[cell_offset[b]]
            longest = max(longest, min(have, cells * fullest[b]))
    chunks = min(total, CELL_CHUNKS)  # each a run of cells with its own buffers
    for chunk in prange(chunks):
        bx = np.empty(longest)
        by = np.empty(longest)
        bz = np.empty(longest)
        r2 = np.empty(longest)
        bj = np.empty(longest, dtype=np.int64)
        for c in range(chunk * total // chunks, (chunk + 1) * total // chunks):
            _cell_rows(c, x, xs, L, halfL, typeid, rc2, ncell, cell_offset, reach, order,
                       cstart, grid, first, capacity, rows, counts, segment, half_type,
                       bx, by, bz, r2, bj)


@njit(cache=True)
def _cell_rows(c, x, xs, L, halfL, typeid, rc2, ncell, cell_offset, reach, order, cstart, grid,
               first, capacity, rows, counts, segment, half_type, bx, by, bz, r2, bj):
    """The rows of the particles of flat cell ``c`` (:func:`multi_neighbor_rows`), with the
    candidate buffers ``bx, by, bz, r2, bj``."""
    ntypes = ncell.shape[0]
    m = cstart[c + 1] - cstart[c]
    if m > 0:
        a = grid[c]
        local = c - cell_offset[a]
        own = np.empty(3, dtype=np.int64)
        own[0] = local % ncell[a, 0]
        own[1] = (local // ncell[a, 0]) % ncell[a, 1]
        own[2] = local // (ncell[a, 0] * ncell[a, 1])
        fill = np.zeros(m, dtype=np.int64)
        lo = np.empty(3, dtype=np.int64)
        hi = np.empty(3, dtype=np.int64)
        for b in range(ntypes):
            for t in range(m):
                segment[order[cstart[c] + t], b] = fill[t]
            cut2 = rc2[a, b]
            if cut2 == 0.0 or cstart[cell_offset[b + 1]] == cstart[cell_offset[b]]:
                continue  # no interaction with, or no particles of, type b
            cut = math.sqrt(cut2)
            for d in range(3):
                mb = ncell[b, d]
                if a == b:
                    lo[d], hi[d] = own[d] - reach[a, b, d], own[d] + reach[a, b, d]
                else:
                    wa, wb = L[d] / ncell[a, d], L[d] / mb
                    lo[d] = int(math.floor((own[d] * wa - cut) / wb))
                    hi[d] = int(math.floor(((own[d] + 1) * wa + cut) / wb))
                if hi[d] - lo[d] + 1 >= mb:
                    lo[d], hi[d] = 0, mb - 1
            whole = hi[0] - lo[0] + 1 >= ncell[b, 0] or hi[1] - lo[1] + 1 >= ncell[b, 1] or \
                hi[2] - lo[2] + 1 >= ncell[b, 2]
            once = a == half_type and b == a and not whole
            k = 0
            if once:  # the own cell first (pairs j > i), then the forward half of the stencil
                for q in range(cstart[c], cstart[c + 1]):
                    bx[k] = xs[q, 0]
                    by[k] = xs[q, 1]
                    bz[k] = xs[q, 2]
                    bj[k] = order[q]
                    k += 1
            in_own = k
            for cz in range(lo[2], hi[2] + 1):
                sz = 0.0 if whole else L[2] * math.floor(cz / ncell[b, 2])
                for cy in range(lo[1], hi[1] + 1):
                    sy = 0.0 if whole else L[1] * math.floor(cy / ncell[b, 1])
                    base_row = cell_offset[b] + ((cz % ncell[b, 2]) * ncell[b, 1]
                                                 + cy % ncell[b, 1]) * ncell[b, 0]
                    for cx in range(lo[0], hi[0] + 1):
                        if once and (cz < own[2] or (cz == own[2] and (
                                cy < own[1] or (cy == own[1] and cx <= own[0])))):
                            continue  # the backward half and the own cell (done above)
                        sx = 0.0 if whole else L[0] * math.floor(cx / ncell[b, 0])
                        cc = base_row + cx % ncell[b, 0]
                        for q in range(cstart[cc], cstart[cc + 1]):
                            # the image next to this cell (the stencil does not wrap onto
                            # itself), or the wrapped position (it does: nearest image below)
                            bx[k] = xs[q, 0] + sx
                            by[k] = xs[q, 1] + sy
                            bz[k] = xs[q, 2] + sz
                            bj[k] = order[q]
                            k += 1
            size = k
            for t in range(m):
                i = order[cstart[c] + t]
                xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
                if whole:
                    for u in range(size):
                        ex = nearest_image(xi - bx[u], L[0], halfL[0])
                        ey = nearest_image(yi - by[u], L[1], halfL[1])
                        ez = nearest_image(zi - bz[u], L[2], halfL[2])
                        r2[u] = ex * ex + ey * ey + ez * ez
                else:
                    for u in range(size):  # vectorisable: contiguous, no branches
                        ex = xi - bx[u]
                        ey = yi - by[u]
                        ez = zi - bz[u]
                        r2[u] = ex * ex + ey * ey + ez * ez
                kk = fill[t]
                base = first[i]
                last = capacity[i]
                for u in range(size):  # the pairs in: most candidates are out
                    if r2[u] < cut2:
                        j = bj[u]
                        if j != i and (u >= in_own or j > i):
                            if kk < last:
                                rows[base + kk] = j
                            kk += 1
                fill[t] = kk
        for t in range(m):
            i = order[cstart[c] + t]
            counts[i] = fill[t]
            segment[i, ntypes] = fill[t]


@njit(parallel=True, cache=True)
def compact_rows(rows, first, counts, start, neigh):
    """Copy the rows into one contiguous array: the neighbours of i are
    ``neigh[start[i]:start[i+1]]``."""
    for i in prange(counts.shape[0]):
        a = start[i]
        b = first[i]
        for k in range(counts[i]):
            neigh[a + k] = rows[b + k]
