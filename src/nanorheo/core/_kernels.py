"""numba kernels of the core: cell binning, a deterministic parallel counting sort, and the
minimum-image convention."""

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def min_image(d, L):
    """The periodic image of the separation ``d`` nearest to zero along an axis of length L."""
    return d - L * math.floor(d / L + 0.5)


@njit(cache=True, inline="always")
def nearest_image(d, length, half):
    """:func:`min_image` with branches instead of a floor, for |d| < 1.5 length (wrapped
    positions; ``half`` = length / 2): the same bits except exactly at |d| = length / 2."""
    if d > half:
        return d - length
    if d < -half:
        return d + length
    return d


@njit(cache=True, inline="always")
def sheared_image(dx, dy, dz, L, delta):
    """The nearest image (ex, ey, ez) of the separation (dx, dy, dz) in a Lees–Edwards box whose
    image above (z + Lz) is displaced by ``delta`` along x, and n, the number of boxes the
    first point lies above the second (Lees & Edwards, J. Phys. C 5, 1921 (1972)): the image n
    boxes up is also n delta along x. With delta = 0 it is :func:`min_image` per axis, bit for
    bit."""
    n = math.floor(dz / L[2] + 0.5)
    return min_image(dx - n * delta, L[0]), min_image(dy, L[1]), dz - L[2] * n, n


@njit(parallel=True, cache=True)
def wrap_in_place(positions, images, L):
    """positions (N, 3) into [0, L) in place, the crossings counted in ``images`` (N, 3): x -=
    floor(x / L) L, a tiny negative x that rounds to L folded onto 0 one image up (the same
    arithmetic as :meth:`nanorheo.core.box.Box.wrap`)."""
    for i in prange(positions.shape[0]):
        for d in range(3):
            s = math.floor(positions[i, d] / L[d])
            x = positions[i, d] - s * L[d]
            if x >= L[d]:
                x = 0.0
                s += 1.0
            positions[i, d] = x
            images[i, d] += int(s)


def wrap_tables(shape, walls_z: bool = False) -> np.ndarray:
    """Lookup tables (3, max(shape) + 2) int32 for :func:`bin_index`.

    ``tab[d, j]`` = ((j - 1) mod n_d) * stride_d with strides (1, nx, nx ny), for j = 0..n_d + 1:
    the flat-index contribution of the (possibly out-of-range by one) cell coordinate j - 1.
    With ``walls_z`` the z axis is not periodic: the n_z + 2 layers j = 0..n_z + 1 (those cut
    by the walls at z = 0 and z = Lz included) are stored as they are, ``tab[2, j] = j nx ny``.
    """
    nx, ny, nz = shape
    tab = np.zeros((3, max(shape) + 2), dtype=np.int32)
    for d, (n, stride) in enumerate(((nx, 1), (ny, nx), (nz, nx * ny))):
        j = np.arange(n + 2)
        tab[d, :n + 2] = (j if (walls_z and d == 2) else (j - 1) % n) * stride
    return tab


def bin_offsets(shift, a0: float) -> tuple[float, float, float]:
    """Offsets (ox, oy, oz) [length] of :func:`bin_index` for a grid shifted by ``shift``:
    a0 - shift (a0 each for an unshifted grid)."""
    return tuple(a0 - float(s) for s in shift)


@njit(cache=True)
def bin_index(px, py, pz, inv_a0, ox, oy, oz, tab):
    """Flat cell index (x fastest) of a wrapped position in the shifted grid.

    With o = a0 - shift [length] and |shift| <= a0 (so x + o >= 0 for x in [0, L)),
    ``int((x + o)/a0)`` = floor + 1 of the shifted cell coordinate (x - shift)/a0, in 0..n+1;
    ``tab`` (:func:`wrap_tables`) folds it periodically and scales it by the axis stride. The
    add comes before the multiply, so no kernel can fuse them into an FMA (even one compiled
    with fastmath contraction, into which this function is inlined): every kernel computes the
    same cells, bit for bit. The table indices are cast to unsigned (they are >= 0), which spares
    numba's negative-index wraparound (three instructions per lookup).
    """
    return (tab[0, np.uint64(int((px + ox) * inv_a0))] + tab[1, np.uint64(int((py + oy) * inv_a0))]
            + tab[2, np.uint64(int((pz + oz) * inv_a0))])


@njit(parallel=True, cache=True)
def bin_cells(x, inv_a0, ox, oy, oz, tab, cell):
    """cell[i] = :func:`bin_index` of particle i (positions wrapped into the box)."""
    for i in prange(x.shape[0]):
        cell[i] = bin_index(x[i, 0], x[i, 1], x[i, 2], inv_a0, ox, oy, oz, tab)


@njit(parallel=True, cache=True)
def bin_subset(x, idx, inv_a0, ox, oy, oz, tab, cell):
    """cell[i] = :func:`bin_index` of particle i for the particles ``idx`` only."""
    for k in prange(idx.shape[0]):
        i = idx[k]
        cell[i] = bin_index(x[i, 0], x[i, 1], x[i, 2], inv_a0, ox, oy, oz, tab)


@njit(parallel=True, cache=True)
def counting_sort(cell, ncells, chunk_counts, start, order):
    """Stable counting sort of particle indices by cell.

    After the call, the particles of cell ``c`` are ``order[start[c]:start[c + 1]]`` in
    increasing index. ``chunk_counts`` is scratch of shape (nchunks, ncells): particles are split
    into ``nchunks`` contiguous ranges histogrammed in parallel; since counts are integers and the
    scatter keeps chunk order, the result is identical for any ``nchunks`` and thread count.
    """
    n = cell.shape[0]
    nchunks = chunk_counts.shape[0]
    size = (n + nchunks - 1) // nchunks
    for c in prange(nchunks):
        counts = chunk_counts[c]
        counts[:] = 0
        for i in range(c * size, min(n, (c + 1) * size)):
            counts[np.uint64(cell[i])] += 1  # unsigned index: no wraparound check
    running = 0
    for j in range(ncells):
        start[j] = running
        for c in range(nchunks):
            k = chunk_counts[c, j]
            chunk_counts[c, j] = running
            running += k
    start[ncells] = running
    for c in prange(nchunks):
        offsets = chunk_counts[c]
        for i in range(c * size, min(n, (c + 1) * size)):
            j = np.uint64(cell[i])
            order[np.uint64(offsets[j])] = i
            offsets[j] += 1


@njit(parallel=True, cache=True)
def gather_rows(src, order, dst):
    """dst[k] = src[order[k]] for (N, 3) arrays of any dtype (a parallel permutation)."""
    for k in prange(order.shape[0]):
        i = np.uint64(order[k])
        dst[k, 0] = src[i, 0]
        dst[k, 1] = src[i, 1]
        dst[k, 2] = src[i, 2]


@njit(parallel=True, cache=True)
def fill_sorted_cells(start, cell):
    """cell[k] = c for start[c] <= k < start[c + 1]: the cell array after sorting by cell."""
    for c in prange(start.shape[0] - 1):
        for k in range(start[c], start[c + 1]):
            cell[k] = c


@njit(parallel=True, cache=True)
def gather(src, order, dst):
    """dst[k] = src[order[k]] for 1-D arrays (a parallel permutation)."""
    for k in prange(order.shape[0]):
        dst[k] = src[np.uint64(order[k])]


def new_chunk_counts(nthreads: int, ncells: int) -> np.ndarray:
    """Scratch for :func:`counting_sort`: one histogram per thread."""
    return np.zeros((max(1, nthreads), ncells), dtype=np.int32)
