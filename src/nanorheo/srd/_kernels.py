"""numba kernels of the SRD solvent: streaming, binning and the cell collision.

All kernels take arrays and scalars only. Randomness comes from ``nanorheo.core.rng`` keyed by
(seed, step, stream) and indexed by cell, so results do not depend on the thread count or on the
order of particles in memory (the cell sums run in index order over a stable counting sort).
"""

import math

import numpy as np
from numba import njit, prange

from nanorheo.core._kernels import cell_of
from nanorheo.core.rng import gamma, random_bits

_S33 = np.uint64(33)
_S2 = np.uint64(2)
_MASK31 = np.uint64(0x7FFFFFFF)
_ONE = np.uint64(1)
_TWO_M30 = 1.0 / 1073741824.0  # maps 31 bits onto [0, 2)

RULE_RANDOM_AXIS = 0
RULE_LAMMPS = 1
THERMO_NONE = 0
THERMO_MBS = 1
THERMO_RESCALE = 2


@njit(cache=True, inline="always")
def _wrap(xn, L):
    """Wrap one coordinate into [0, L); returns (x, image increment)."""
    if xn >= L or xn < 0.0:
        f = math.floor(xn / L)
        xn -= f * L
        if xn >= L:  # rounding when xn is a tiny negative number
            xn -= L
            f += 1.0
        return xn, int(f)
    return xn, 0


@njit(cache=True, inline="always")
def _stream_one(x, v, img, i, dt, lx, ly, lz, sx, sy, sz, inv_a0, nx, ny, nz):
    """Stream particle i by dt (wrap, images) and return its cell in the shifted grid."""
    px, dx = _wrap(x[i, 0] + v[i, 0] * dt, lx)
    py, dy = _wrap(x[i, 1] + v[i, 1] * dt, ly)
    pz, dz = _wrap(x[i, 2] + v[i, 2] * dt, lz)
    x[i, 0] = px
    x[i, 1] = py
    x[i, 2] = pz
    if dx != 0 or dy != 0 or dz != 0:
        img[i, 0] += dx
        img[i, 1] += dy
        img[i, 2] += dz
    kx = int((px - sx) * inv_a0 + 1.0) - 1
    ky = int((py - sy) * inv_a0 + 1.0) - 1
    kz = int((pz - sz) * inv_a0 + 1.0) - 1
    kx = kx + nx if kx < 0 else (kx - nx if kx >= nx else kx)
    ky = ky + ny if ky < 0 else (ky - ny if ky >= ny else ky)
    kz = kz + nz if kz < 0 else (kz - nz if kz >= nz else kz)
    return (kz * ny + ky) * nx + kx


@njit(parallel=True, cache=True)
def stream(x, v, img, dt, L):
    """Ballistic streaming x += v dt with periodic wrap and image counting."""
    for i in prange(x.shape[0]):
        for d in range(3):
            xn, di = _wrap(x[i, d] + v[i, d] * dt, L[d])
            x[i, d] = xn
            if di != 0:
                img[i, d] += di


@njit(parallel=True, cache=True)
def stream_and_bin(x, v, img, dt, L, shift, inv_a0, nx, ny, nz, cell):
    """Stream (as :func:`stream`) and store each particle's cell in the shifted grid."""
    for i in prange(x.shape[0]):
        for d in range(3):
            xn, di = _wrap(x[i, d] + v[i, d] * dt, L[d])
            x[i, d] = xn
            if di != 0:
                img[i, d] += di
        cell[i] = cell_of(x[i, 0], x[i, 1], x[i, 2], shift, inv_a0, nx, ny, nz)


@njit(cache=True, inline="always")
def rotation_matrix(key, c, rule, cos_a, sin_a):
    """The random rotation of cell ``c`` as a row-major 9-tuple (R00, R01, ..., R22).

    RULE_RANDOM_AXIS: angle +-alpha (random sign) about an axis uniform on the sphere,
    R = cos(a) I + sin(a) [n]_x + (1 - cos(a)) n n^T (Rodrigues).
    RULE_LAMMPS: +-90 degrees about a randomly chosen Cartesian axis (LAMMPS ``fix srd``).
    """
    if rule == RULE_RANDOM_AXIS:
        # axis uniform on the sphere without trigonometry (Marsaglia, Ann. Math. Stat. 43,
        # 645 (1972)): (p, q) uniform in the unit disc, n = (2p sqrt(1-s), 2q sqrt(1-s), 1-2s).
        # One 64-bit draw per try: p, q from 31 bits each, the sign of the angle from bit 0.
        p = 0.0
        q = 0.0
        sq = 2.0
        draw = 0
        sign_bit = np.uint64(0)
        while sq >= 1.0:
            bits = random_bits(key, c, draw)
            p = np.float64(bits >> _S33) * _TWO_M30 - 1.0
            q = np.float64((bits >> _S2) & _MASK31) * _TWO_M30 - 1.0
            sign_bit = bits & _ONE
            sq = p * p + q * q
            draw += 1
        r = 2.0 * math.sqrt(1.0 - sq)
        n0, n1, n2 = p * r, q * r, 1.0 - 2.0 * sq
        s = sin_a if sign_bit == _ONE else -sin_a
        omc = 1.0 - cos_a
        return (cos_a + omc * n0 * n0, omc * n0 * n1 - s * n2, omc * n0 * n2 + s * n1,
                omc * n1 * n0 + s * n2, cos_a + omc * n1 * n1, omc * n1 * n2 - s * n0,
                omc * n2 * n0 - s * n1, omc * n2 * n1 + s * n0, cos_a + omc * n2 * n2)
    # one of 6 rotations: axis = choice // 2, sign from choice % 2 (unbiased: 6 | 2**64 - r)
    choice = int(random_bits(key, c, 0) % np.uint64(6))
    axis = choice // 2
    s = 1.0 if choice % 2 == 0 else -1.0
    # rotation by s * 90 degrees about `axis`
    if axis == 0:
        return (1.0, 0.0, 0.0, 0.0, 0.0, -s, 0.0, s, 0.0)
    if axis == 1:
        return (0.0, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, 0.0)
    return (0.0, -s, 0.0, s, 0.0, 0.0, 0.0, 0.0, 1.0)


@njit(parallel=True, cache=True)
def collide_stream_bin(x, v, img, order, start, key_rot, key_thermo, rule, cos_a, sin_a,
                       thermostat, kT_over_m, dt, L, shift, inv_a0, nx, ny, nz, cell):
    """One SRD step, fused per cell: collide, then stream, then bin for the next collision.

    Collision: v_i <- u + f R (v_i - u), u the cell mean velocity, R the cell's random rotation
    (:func:`rotation_matrix`). ``f`` = 1 without thermostat; THERMO_RESCALE sets the relative
    kinetic energy to exactly (3/2)(n - 1) kT; THERMO_MBS draws it from its Maxwell–Boltzmann
    (Gamma) distribution (Huang, Varghese, Gompper & Winkler, PRE 91, 013310 (2015)). Both
    conserve cell momentum; without thermostat the cell kinetic energy is conserved too. Equal
    masses are assumed. Then x += v dt (periodic wrap, image counts) and ``cell[i]`` = the cell
    of the new position in the grid displaced by ``shift`` (the next collision's).

    Cells come from a stable counting sort (``order``, ``start``); each particle belongs to one
    cell, so the parallel loop over cells is race-free and thread-count independent.
    """
    ncells = start.shape[0] - 1
    lx, ly, lz = L[0], L[1], L[2]
    sx, sy, sz = shift[0], shift[1], shift[2]
    for c in prange(ncells):
        s0 = start[c]
        s1 = start[c + 1]
        n = s1 - s0
        if n >= 2:
            ux = 0.0
            uy = 0.0
            uz = 0.0
            for k in range(s0, s1):
                i = order[k]
                ux += v[i, 0]
                uy += v[i, 1]
                uz += v[i, 2]
            inv_n = 1.0 / n
            ux *= inv_n
            uy *= inv_n
            uz *= inv_n
            r00, r01, r02, r10, r11, r12, r20, r21, r22 = rotation_matrix(key_rot, c, rule,
                                                                          cos_a, sin_a)
            f = 1.0
            if thermostat != THERMO_NONE:
                e = 0.0
                for k in range(s0, s1):
                    i = order[k]
                    wx = v[i, 0] - ux
                    wy = v[i, 1] - uy
                    wz = v[i, 2] - uz
                    e += wx * wx + wy * wy + wz * wz
                e *= 0.5  # relative kinetic energy per unit mass
                dof = 1.5 * (n - 1)
                if thermostat == THERMO_RESCALE:
                    target = dof * kT_over_m
                else:
                    target = gamma(key_thermo, c, 0, dof) * kT_over_m
                if e > 0.0:
                    f = math.sqrt(target / e)
            for k in range(s0, s1):
                i = order[k]
                wx = v[i, 0] - ux
                wy = v[i, 1] - uy
                wz = v[i, 2] - uz
                v[i, 0] = ux + f * (r00 * wx + r01 * wy + r02 * wz)
                v[i, 1] = uy + f * (r10 * wx + r11 * wy + r12 * wz)
                v[i, 2] = uz + f * (r20 * wx + r21 * wy + r22 * wz)
        for k in range(s0, s1):
            i = order[k]
            cell[i] = _stream_one(x, v, img, i, dt, lx, ly, lz, sx, sy, sz, inv_a0, nx, ny, nz)


@njit(cache=True, inline="always")
def _outranks(value, i, slot_value, slot_i):
    """(value, i) ranks before a list slot: larger value, ties to the lower index; -1 is empty."""
    return slot_i < 0 or value > slot_value or (value == slot_value and i < slot_i)


@njit(cache=True, inline="always")
def _insert_top(vals, idx, value, i):
    """Insert (value, i) into the descending top-k list (vals, idx) if it ranks."""
    k = vals.shape[0]
    if not _outranks(value, i, vals[k - 1], idx[k - 1]):
        return
    p = k - 1
    while p > 0 and _outranks(value, i, vals[p - 1], idx[p - 1]):
        vals[p] = vals[p - 1]
        idx[p] = idx[p - 1]
        p -= 1
    vals[p] = value
    idx[p] = i


@njit(parallel=True, cache=True)
def select_swap_pairs(x, v, axis_flow, axis_grad, lo_a, hi_a, lo_b, hi_b, nswap, nchunks,
                      idx_a, idx_b):
    """Müller-Plathe selection: the ``nswap`` particles of largest +v_flow in slab A
    (lo_a <= x_grad < hi_a) and of largest -v_flow in slab B, best first, into idx_a / idx_b
    (-1 where a slab has fewer particles). Exact top-k, so independent of ``nchunks``.
    """
    n = x.shape[0]
    size = (n + nchunks - 1) // nchunks
    va = np.full((nchunks, nswap), -np.inf)
    vb = np.full((nchunks, nswap), -np.inf)
    ia = np.full((nchunks, nswap), -1, dtype=np.int64)
    ib = np.full((nchunks, nswap), -1, dtype=np.int64)
    for c in prange(nchunks):
        for i in range(c * size, min(n, (c + 1) * size)):
            z = x[i, axis_grad]
            if lo_a <= z < hi_a:
                _insert_top(va[c], ia[c], v[i, axis_flow], i)
            elif lo_b <= z < hi_b:
                _insert_top(vb[c], ib[c], -v[i, axis_flow], i)
    fa = np.full(nswap, -np.inf)
    fb = np.full(nswap, -np.inf)
    idx_a[:] = -1
    idx_b[:] = -1
    for c in range(nchunks):
        for k in range(nswap):
            if ia[c, k] >= 0:
                _insert_top(fa, idx_a, va[c, k], ia[c, k])
            if ib[c, k] >= 0:
                _insert_top(fb, idx_b, vb[c, k], ib[c, k])
