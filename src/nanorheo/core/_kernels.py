"""numba kernels of the core: cell binning and a deterministic parallel counting sort."""

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always")
def cell_of(x, y, z, shift, inv_a0, nx, ny, nz):
    """Flat cell index (x fastest) of a wrapped position in a grid shifted by ``shift``.

    Needs x in [0, L) and |shift| <= a0 so that (x - shift)/a0 > -1: then floor(t) is the
    truncation int(t + 1) - 1, which is cheaper than a floor call.
    """
    kx = int((x - shift[0]) * inv_a0 + 1.0) - 1
    ky = int((y - shift[1]) * inv_a0 + 1.0) - 1
    kz = int((z - shift[2]) * inv_a0 + 1.0) - 1
    kx = kx + nx if kx < 0 else (kx - nx if kx >= nx else kx)
    ky = ky + ny if ky < 0 else (ky - ny if ky >= ny else ky)
    kz = kz + nz if kz < 0 else (kz - nz if kz >= nz else kz)
    return (kz * ny + ky) * nx + kx


@njit(parallel=True, cache=True)
def bin_particles(x, shift, inv_a0, nx, ny, nz, cell):
    """cell[i] = flat cell index of particle i in the shifted grid."""
    for i in prange(x.shape[0]):
        cell[i] = cell_of(x[i, 0], x[i, 1], x[i, 2], shift, inv_a0, nx, ny, nz)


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
            counts[cell[i]] += 1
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
            j = cell[i]
            order[offsets[j]] = i
            offsets[j] += 1


@njit(parallel=True, cache=True)
def gather_rows(src, order, dst):
    """dst[k] = src[order[k]] for (N, 3) arrays (a parallel permutation)."""
    for k in prange(order.shape[0]):
        i = order[k]
        dst[k, 0] = src[i, 0]
        dst[k, 1] = src[i, 1]
        dst[k, 2] = src[i, 2]


def new_chunk_counts(nthreads: int, ncells: int) -> np.ndarray:
    """Scratch for :func:`counting_sort`: one histogram per thread."""
    return np.zeros((max(1, nthreads), ncells), dtype=np.int32)
