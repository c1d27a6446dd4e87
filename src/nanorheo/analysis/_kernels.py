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


@njit(parallel=True, cache=True)
def sheared_kinetic_flux(x, v, rate, lz, dt, nchunks):
    """sum_i (v_x,i - rate (z_mid,i - lz/2)) v_z,i with z_mid = z - v_z dt/2 [velocity^2
    length^0] over fixed ``nchunks`` particle chunks added in order (thread-count
    independent): the kinetic x-z momentum flux per unit mass relative to the imposed flow."""
    n = x.shape[0]
    size = (n + nchunks - 1) // nchunks
    part = np.zeros(nchunks)
    for c in prange(nchunks):
        acc = 0.0
        for i in range(c * size, min(n, (c + 1) * size)):
            mid = x[i, 2] - 0.5 * dt * v[i, 2]
            acc += (v[i, 0] - rate * (mid - 0.5 * lz)) * v[i, 2]
        part[c] = acc
    total = 0.0
    for c in range(nchunks):
        total += part[c]
    return total


@njit(parallel=True, cache=True)
def transverse_currents(x, v, lengths, n_max, nchunks, out):
    """Add to ``out`` (3, 2, n_max) complex the transverse momentum currents per unit mass
    j[d, c, n-1] = sum_i v_i[(d + 1 + c) % 3] exp(-i k_n x_i[d]), k_n = 2 pi n / lengths[d],
    n = 1..n_max: wavevector along box axis d, velocity component perpendicular to it. Fixed
    ``nchunks`` particle chunks added in order (thread-count independent); the powers of
    exp(-i k_1 x) by recurrence."""
    n = x.shape[0]
    size = (n + nchunks - 1) // nchunks
    part = np.zeros((nchunks, 3, 2, n_max), dtype=np.complex128)
    for ch in prange(nchunks):
        for i in range(ch * size, min(n, (ch + 1) * size)):
            for d in range(3):
                phase = 2.0 * math.pi * x[i, d] / lengths[d]
                e1 = complex(math.cos(phase), -math.sin(phase))
                e = e1
                va, vb = v[i, (d + 1) % 3], v[i, (d + 2) % 3]
                for m in range(n_max):
                    part[ch, d, 0, m] += va * e
                    part[ch, d, 1, m] += vb * e
                    e *= e1
    for ch in range(nchunks):
        out += part[ch]


@njit(cache=True)
def particle_summary(x, v, ids, L, nslabs, means):
    """One pass over equal-mass particles for the run's health: writes the mean velocity of
    each slab along z into ``means`` (nslabs, 3) and returns (sum of |v - slab mean|^2,
    degrees of freedom 3 (N - occupied slabs), sum of v (3,), sum of |v|^2, number of
    non-finite entries of x and v, the lowest id of such a particle (-1: none), number of
    particles outside [0, L], the lowest id of those (-1)); particles with a non-finite entry
    are left out of the sums. Serial: the sums, hence the results, do not depend on the
    thread count. Non-finite entries are looked for only when the sums say there are some."""
    n = x.shape[0]
    counts = np.zeros(nslabs, dtype=np.int64)
    sums = np.zeros((nslabs, 3))
    squares = np.zeros((nslabs, 3))
    scale = nslabs / L[2]
    probe = 0.0  # NaN or inf if any entry is
    out = 0
    first_out = -1
    for i in range(n):
        x0, x1, x2 = x[i, 0], x[i, 1], x[i, 2]
        probe += x0 + x1 + x2
        if x0 < 0.0 or x0 > L[0] or x1 < 0.0 or x1 > L[1] or x2 < 0.0 or x2 > L[2]:
            out += 1
            if first_out < 0 or ids[i] < first_out:
                first_out = ids[i]
        k = min(max(int(math.floor(x2 * scale)) if x2 == x2 else 0, 0), nslabs - 1)
        counts[k] += 1
        for d in range(3):
            sums[k, d] += v[i, d]
            squares[k, d] += v[i, d] * v[i, d]
    for k in range(nslabs):
        for d in range(3):
            probe += squares[k, d]
    bad = 0
    bad_particles = 0
    first_bad = -1
    if not math.isfinite(probe):  # find them, and sum again without them
        out = 0
        first_out = -1
        for k in range(nslabs):
            counts[k] = 0
            for d in range(3):
                sums[k, d] = 0.0
                squares[k, d] = 0.0
        for i in range(n):
            nb = 0
            for d in range(3):
                nb += (0 if math.isfinite(x[i, d]) else 1) + (0 if math.isfinite(v[i, d])
                                                              else 1)
            if nb:
                bad += nb
                bad_particles += 1
                if first_bad < 0 or ids[i] < first_bad:
                    first_bad = ids[i]
                continue
            if (x[i, 0] < 0.0 or x[i, 0] > L[0] or x[i, 1] < 0.0 or x[i, 1] > L[1]
                    or x[i, 2] < 0.0 or x[i, 2] > L[2]):
                out += 1
                if first_out < 0 or ids[i] < first_out:
                    first_out = ids[i]
            k = min(max(int(math.floor(x[i, 2] * scale)), 0), nslabs - 1)
            counts[k] += 1
            for d in range(3):
                sums[k, d] += v[i, d]
                squares[k, d] += v[i, d] * v[i, d]
    relative = 0.0
    total = np.zeros(3)
    square = 0.0
    occupied = 0
    for k in range(nslabs):
        for d in range(3):
            means[k, d] = 0.0
        if counts[k] == 0:
            continue
        occupied += 1
        for d in range(3):
            means[k, d] = sums[k, d] / counts[k]
            relative += squares[k, d] - sums[k, d] * means[k, d]
            total[d] += sums[k, d]
            square += squares[k, d]
    dof = 3 * (n - bad_particles - occupied)
    return relative, dof, total, square, bad, first_bad, out, first_out
