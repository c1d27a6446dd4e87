"""numba kernels of the analysis package."""

import math

import numpy as np
from numba import njit, prange


@njit(parallel=True, cache=True)
def slab_sums(x, v, axis_value, axis_bin, length, nbins, nchunks, sums, counts):
    """Add sum of v[:, axis_value] and particle counts per slab of x[:, axis_bin] into
    ``sums`` / ``counts`` (nbins,). Fixed ``nchunks`` partial sums reduced in chunk order, so the
    result is bit-identical for any thread count."""
    n = x.shape[0]
    size = (n + nchunks - 1) // nchunks
    ps = np.zeros((nchunks, nbins))
    pc = np.zeros((nchunks, nbins), dtype=np.int64)
    scale = nbins / length
    for c in prange(nchunks):
        for i in range(c * size, min(n, (c + 1) * size)):
            k = int(math.floor(x[i, axis_bin] * scale))
            k = min(max(k, 0), nbins - 1)
            ps[c, k] += v[i, axis_value]
            pc[c, k] += 1
    for c in range(nchunks):
        for k in range(nbins):
            sums[k] += ps[c, k]
            counts[k] += pc[c, k]
