"""numba kernels of the SRD solvent: streaming, binning and the cell collision.

All kernels take arrays and scalars only. Randomness comes from ``nanorheo.core.rng`` keyed by
(seed, step, stream) and indexed by cell; cell sums run over a fixed split of the particles into
chunks (see ``SUM_CHUNKS``), so results do not depend on the thread count.

References: Malevanets & Kapral, J. Chem. Phys. 110, 8605 (1999) (SRD); Ihle & Kroll, PRE 63,
020201 (2001) (random grid shift); Gompper, Ihle, Kroll & Winkler, Adv. Polym. Sci. 221, 1
(2009) (review).
"""

import math

import numpy as np
from numba import njit, prange

from nanorheo.core._intrinsics import float_bits, prefetch
from nanorheo.core._kernels import bin_index
from nanorheo.core.rng import gamma, normal, random_bits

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
def _outside(x, L):
    """x < 0 or x >= L, for L > 0 finite, as one unsigned compare of bit patterns: non-negative
    doubles order like their bits, negative ones (and -0.0, which :func:`wrap_coordinate` leaves
    as it is) have the sign bit set and compare above every bit pattern of L."""
    return float_bits(x) >= float_bits(L)


@njit(cache=True, inline="always")
def wrap_coordinate(xn, L):
    """Wrap one coordinate into [0, L); returns (x, image increment). A coordinate that cannot
    be wrapped (NaN, inf, or so large that the wrap loses it to rounding) is set to 0 with no
    increment, so no kernel indexes outside its cells; the run's health checks report the
    state (its temperature or its non-finite velocities)."""
    if xn >= L or xn < 0.0:
        f = math.floor(xn / L)
        xn -= f * L
        if xn >= L:  # rounding when xn is a tiny negative number
            xn -= L
            f += 1.0
        if not (0.0 <= xn < L and abs(f) < 2.0**62):
            return 0.0, 0
        return xn, int(f)
    if xn != xn:  # NaN
        return 0.0, 0
    return xn, 0


@njit(cache=True, inline="always")
def _bounce_back(x0, y0, z0, vx, vy, vz, dt, lz, u_bot, u_top):
    """Stream one particle for dt between no-slip walls at z = 0 and z = lz.

    At each wall hit (found from the time of impact within the step) the velocity is reversed
    relative to the wall, v <- 2 u_wall - v, with u_wall = (u_bot or u_top, 0, 0), and the
    particle streams on for the rest of the step. Returns the new position (x, y unwrapped),
    the new velocity and the x-momentum given to the particle per unit mass, counted + at the
    top wall and - at the bottom wall (so the sum over particles is F_top - F_bottom times dt).
    """
    t = 0.0
    dp = 0.0
    px = x0 + vx * dt
    py = y0 + vy * dt
    pz = z0 + vz * dt
    for _ in range(64):
        if pz >= 0.0 and pz <= lz:
            break
        if pz < 0.0:
            th = -z0 / vz
            z0 = 0.0
            uw = u_bot
            sign = -1.0
        else:
            th = (lz - z0) / vz
            z0 = lz
            uw = u_top
            sign = 1.0
        x0 += vx * th
        y0 += vy * th
        t += th
        nvx = 2.0 * uw - vx
        dp += sign * (nvx - vx)
        vx = nvx
        vy = -vy
        vz = -vz
        rest = dt - t
        px = x0 + vx * rest
        py = y0 + vy * rest
        pz = z0 + vz * rest
    return px, py, min(max(pz, 0.0), lz), vx, vy, vz, dp


@njit(cache=True, inline="always")
def _collides(c, n, wall_m, nxy, jb, jt):
    """A cell collides with >= 2 particles, or >= 1 when wall virtual particles join it."""
    return n >= 2 or (n == 1 and wall_m > 1 and _wall_side(c, nxy, jb, jt) >= 0)


@njit(cache=True, inline="always")
def _wall_side(c, nxy, jb, jt):
    """0 if cell c lies in the bottom wall's cell layer jb, 1 in the top's jt, else -1."""
    j = c // nxy
    return 0 if j == jb else (1 if j == jt else -1)


@njit(cache=True, inline="always")
def le_bin_index(px, py, pz, inv_a0, ox, oy, oz, tab, lx, nz, delta):
    """(cell, s) of a wrapped position in the shifted grid of a Lees–Edwards box.

    The image of the box above (z + Lz) is displaced by ``delta`` along x and moves at +U. A
    particle below the lowest whole cell layer (layer coordinate j = 0, folded onto the top
    layer) joins that cell as its image, at x + delta with velocity v_x + U: s = +1; one above
    the highest (j = nz + 1, folded onto the bottom layer) at x - delta, v_x - U: s = -1;
    otherwise s = 0 (Lees & Edwards, J. Phys. C 5, 1921 (1972); for SRD: Kikuchi, Pooley, Ryder
    & Yeomans, J. Chem. Phys. 119, 6388 (2003)).
    """
    jz = int((pz + oz) * inv_a0)
    s = 0
    if jz == 0:
        s = 1
        px += delta
        if px >= lx:
            px -= lx
    elif jz == nz + 1:
        s = -1
        px -= delta
        if px < 0.0:
            px += lx
    return bin_index(px, py, pz, inv_a0, ox, oy, oz, tab), s


@njit(parallel=True, cache=True)
def le_bin_cells(x, inv_a0, ox, oy, oz, tab, lx, nz, delta, cell, le):
    """cell[i], le[i] = :func:`le_bin_index` of particle i (positions wrapped into the box)."""
    for i in prange(x.shape[0]):
        c, sgn = le_bin_index(x[i, 0], x[i, 1], x[i, 2], inv_a0, ox, oy, oz, tab, lx, nz, delta)
        cell[i] = c
        le[i] = sgn


@njit(parallel=True, cache=True)
def collisional_stress(x, v, cell, data, le, le_u, lz, nchunks):
    """sum_i dv_x,i z_i [velocity length] of the collision in ``data`` (before it is applied),
    with z_i + le[i] Lz for the Lees–Edwards images, in ``nchunks`` fixed particle chunks added
    in order. Since a collision conserves the momentum of each cell, the sum does not depend
    on the origin of z: m sum / (V dt) is the collisional momentum flux Pi_xz (Ihle, Tüzel &
    Kroll, PRE 72, 046707 (2005))."""
    n = x.shape[0]
    size = (n + nchunks - 1) // nchunks
    part = np.zeros(nchunks)
    for k in prange(nchunks):
        acc = 0.0
        for i in range(k * size, min(n, (k + 1) * size)):
            c = np.uint64(cell[i])
            wx = v[i, 0] + le[i] * le_u
            vx = data[c, 0] + data[c, 3] * wx + data[c, 4] * v[i, 1] + data[c, 5] * v[i, 2]
            acc += (vx - wx) * (x[i, 2] + le[i] * lz)
        part[k] = acc
    total = 0.0
    for k in range(nchunks):
        total += part[k]
    return total


@njit(parallel=True, cache=True)
def stream(x, v, img, dt, L):
    """Ballistic streaming x += v dt with periodic wrap and image counting."""
    for i in prange(x.shape[0]):
        for d in range(3):
            xn, di = wrap_coordinate(x[i, d] + v[i, d] * dt, L[d])
            x[i, d] = xn
            if di != 0:
                img[i, d] += di


@njit(cache=True, inline="always")
def signed_axis(key, c, rule):
    """The signed rotation axis m of cell ``c`` (a unit 3-tuple): the rotation is by +alpha
    about m, i.e. by s alpha about n for m = s n (s = +-1).

    RULE_RANDOM_AXIS: n uniform on the sphere, without trigonometry (Marsaglia, Ann. Math.
    Stat. 43, 645 (1972)): (p, q) uniform in the unit disc, n = (2p sqrt(1-s), 2q sqrt(1-s),
    1-2s); one 64-bit draw per try, p and q from 31 bits each, the sign s from bit 0 (+ if set).
    RULE_LAMMPS: m = s e_axis, one of the 6 signed Cartesian axes (alpha = 90 degrees).
    """
    if rule == RULE_RANDOM_AXIS:
        p = 0.0
        q = 0.0
        sq = 2.0
        draw = 0
        sign_bit = np.uint64(0)
        while sq >= 1.0:
            bits = random_bits(key, c, draw)
            p, q, sq = _disc_point(bits)
            sign_bit = bits & _ONE
            draw += 1
        r = 2.0 * math.sqrt(1.0 - sq)
        if sign_bit != _ONE:
            r = -r
        return p * r, q * r, (1.0 - 2.0 * sq) if sign_bit == _ONE else (2.0 * sq - 1.0)
    # axis = choice // 2, sign from choice % 2 (unbiased: 6 | 2**64 - r)
    choice = int(random_bits(key, c, 0) % np.uint64(6))
    axis = choice // 2
    s = 1.0 if choice % 2 == 0 else -1.0
    return (s if axis == 0 else 0.0), (s if axis == 1 else 0.0), (s if axis == 2 else 0.0)


@njit(cache=True, inline="always")
def _rodrigues(n0, n1, n2, cos_a, sin_a):
    """Row-major 9-tuple of the rotation by +a about the unit axis n,
    R = cos(a) I + sin(a) [n]_x + (1 - cos(a)) n n^T (Rodrigues)."""
    s = sin_a
    omc = 1.0 - cos_a
    return (cos_a + omc * n0 * n0, omc * n0 * n1 - s * n2, omc * n0 * n2 + s * n1,
            omc * n1 * n0 + s * n2, cos_a + omc * n1 * n1, omc * n1 * n2 - s * n0,
            omc * n2 * n0 - s * n1, omc * n2 * n1 + s * n0, cos_a + omc * n2 * n2)


@njit(cache=True, inline="always")
def rotation_matrix(key, c, rule, cos_a, sin_a):
    """The random rotation of cell ``c`` as a row-major 9-tuple (R00, R01, ..., R22): by +alpha
    about :func:`signed_axis` m (:func:`_rodrigues`).

    RULE_RANDOM_AXIS: angle +-alpha (random sign) about an axis uniform on the sphere.
    RULE_LAMMPS: +-90 degrees about a randomly chosen Cartesian axis (LAMMPS ``fix srd``);
    ``cos_a``, ``sin_a`` are ignored (exactly 0 and 1, so the matrix entries are 0 and +-1).
    """
    n0, n1, n2 = signed_axis(key, c, rule)
    if rule == RULE_LAMMPS:
        return _rodrigues(n0, n1, n2, 0.0, 1.0)
    return _rodrigues(n0, n1, n2, cos_a, sin_a)


@njit(cache=True, inline="always")
def _rotate(data, c, w0, w1, w2):
    """f_c R_c w from the record ``data[c]`` (:data:`CELL_DATA_COLS`)."""
    return (data[c, 3] * w0 + data[c, 4] * w1 + data[c, 5] * w2,
            data[c, 6] * w0 + data[c, 7] * w1 + data[c, 8] * w2,
            data[c, 9] * w0 + data[c, 10] * w1 + data[c, 11] * w2)


# ---------------------------------------------------------------------------------------------
# Sort-free SRD collision (the integrator's path). Per collision:
#   1. cell_sums: each particle adds (v, 1) to its cell's row of its chunk's partial sums;
#   2. cell_rotations: per cell, mean velocity u_c and random rotation R_c into ``data``
#      (thermostats: cell_energy_sums + cell_thermostat fold the factor f_c into R_c);
#   3. rotate_stream_bin: v <- u_c + R_c (v - u_c), x <- x + v dt, cell <- next collision's.
# The particles are split into SUM_CHUNKS fixed contiguous index ranges, each summed in index
# order into its own partial array, and the partials are added in chunk order: the floating-point
# sums are therefore the same for any thread count (the split does not depend on it). They do
# depend on the particle order in memory, which is part of the saved state (restarts).
# ---------------------------------------------------------------------------------------------

#: fixed number of particle chunks (partial-sum arrays) of the cell sums; never the thread count.
SUM_CHUNKS = 4
#: columns of the per-cell collision record: t (3) [velocity], then f R (9) row-major, with
#: t = u - f R u for the cell mean u, so that the collision is v <- t + f R v (no subtraction
#: per particle). Between :func:`cell_rotations` with ``finish=False`` and
#: :func:`cell_thermostat` the first three columns hold u itself. A cell that does not collide
#: has R = I and t = 0, which leaves its particle exactly unchanged.
CELL_DATA_COLS = 12
#: cells per block of the per-cell pass (and of the ``touched`` flags of the partial sums).
_BLOCK_BITS = 8
_BLOCK = 1 << _BLOCK_BITS
_UBLOCK_BITS = np.uint64(_BLOCK_BITS)
#: particles ahead whose cell record :func:`rotate_stream_bin` prefetches (best of 32, 64, 128;
#: that pass -6 % at 3.2e5 particles, -15 % at 1e6, -43 % at 7.8e6, where records miss cache)
_PREFETCH = 64


@njit(parallel=True, cache=True)
def cell_sums(v, cell, partial, touched, le, le_u):
    """Scatter-add velocities [velocity] and counts per cell, chunk by chunk.

    ``partial`` (K, ncells, 4) float64 must be zero on entry (the kernels that read it zero it
    again). Chunk k of K contiguous particle ranges adds (v_i, 1) into ``partial[k, cell[i]]``
    in index order, so each partial is independent of the thread count. ``touched[k, b]`` is
    set to 1 for every block b of ``_BLOCK`` cells that chunk k added to (it must be 0 on entry
    and is cleared by :func:`cell_rotations`). Lees–Edwards (``le`` not None, see
    :func:`le_bin_index`): particle i counts with v_x + le[i] le_u, its image's velocity.
    """
    n = v.shape[0]
    nchunks = partial.shape[0]
    size = (n + nchunks - 1) // nchunks
    for k in prange(nchunks):
        p = partial[k]
        tk = touched[k]
        for i in range(k * size, min(n, (k + 1) * size)):
            c = np.uint64(cell[i])  # unsigned: no negative-index wraparound (~25 % faster)
            tk[c >> _UBLOCK_BITS] = 1
            vx = v[i, 0]
            if le is not None:  # pruned at compile time without Lees–Edwards (le = None)
                vx += le[i] * le_u
            p[c, 0] += vx
            p[c, 1] += v[i, 1]
            p[c, 2] += v[i, 2]
            p[c, 3] += 1.0


def cell_data_array(ncells):
    """An empty (ncells, :data:`CELL_DATA_COLS`) float64 array on a 64-byte boundary, so that
    every 96-byte record spans exactly two cache lines (never three)."""
    nbytes = ncells * CELL_DATA_COLS * 8
    raw = np.empty(nbytes + 64, dtype=np.uint8)
    off = (-raw.ctypes.data) % 64
    return raw[off:off + nbytes].view(np.float64).reshape(ncells, CELL_DATA_COLS)


@njit(cache=True, inline="always")
def _disc_point(bits):
    """(p, q, p^2 + q^2) of one 64-bit draw, p and q uniform on [-1, 1) (31 bits each)."""
    p = np.float64(np.int64(bits >> _S33)) * _TWO_M30 - 1.0
    q = np.float64(np.int64((bits >> _S2) & _MASK31)) * _TWO_M30 - 1.0
    return p, q, p * p + q * q


@njit(parallel=True, cache=True)
def cell_rotations(partial, touched, key_rot, rule, cos_a, sin_a, counts, data, block_max,
                   wall_m, nxy, jb, jt, u_bot, u_top, kT_over_m, key_wall, ubar, finish):
    """Per cell: reduce (and zero) the partial sums; the record (t, R) into ``data``.

    ``data[c]`` (:data:`CELL_DATA_COLS`) holds R_c = :func:`rotation_matrix` (the same random
    numbers, the same matrix) for cells of >= 2 particles, the identity for fewer, so the
    collision leaves a lone particle exactly unchanged; and t_c = u_c - R_c u_c with u_c the
    mean velocity [velocity], or u_c itself unless ``finish`` (a thermostat comes next and
    :func:`cell_thermostat` finishes the record). The partials of the chunks that touched the
    block of c are added in chunk order (and zeroed, as are the ``touched`` flags).
    ``counts[c]`` = particles in c; ``block_max[b]`` = the largest count in block b of
    ``_BLOCK`` cells.

    Each block is reduced into a block-local array and every record is written once, whole and
    in order (12 contiguous values). The random-axis rule runs as block-local loops that
    vectorise: the first two draws of every cell, then a select; only cells whose first two
    draws both miss the disc (4.6 %) redo the rejection loop.

    Walls (``wall_m`` > 0): in the cell layers ``jb`` / ``jt`` cut by the bottom / top wall
    (``nxy`` cells per layer), a cell with 1 <= n < wall_m real particles gets wall_m - n
    virtual particles moving with the wall: their total momentum is Gaussian with mean
    (wall_m - n) u_wall and variance (wall_m - n) kT/m per component, and u_c = (sum v +
    P_virtual) / wall_m (Lamura, Gompper, Ihle & Kroll, Europhys. Lett. 56, 319 (2001)). Such a
    cell collides even with a single real particle. The real particles' mean is kept in
    ``ubar[side, c % nxy]`` for :func:`wall_collision_impulse`.
    """
    ncells = data.shape[0]
    nchunks = partial.shape[0]
    nblocks = (ncells + _BLOCK - 1) // _BLOCK
    for b in prange(nblocks):
        c0 = b * _BLOCK
        m = min(ncells, c0 + _BLOCK) - c0
        acc = np.zeros((4, _BLOCK))
        for k in range(nchunks):
            if touched[k, b]:
                touched[k, b] = 0
                pk = partial[k]
                for j in range(m):
                    c = c0 + j
                    acc[0, j] += pk[c, 0]
                    acc[1, j] += pk[c, 1]
                    acc[2, j] += pk[c, 2]
                    acc[3, j] += pk[c, 3]
                    pk[c, 0] = 0.0
                    pk[c, 1] = 0.0
                    pk[c, 2] = 0.0
                    pk[c, 3] = 0.0
        bm = 0
        for j in range(m):
            sn = acc[3, j]
            n = np.int32(sn)
            counts[c0 + j] = n
            bm = max(bm, n)
            inv_n = 1.0 / max(sn, 1.0)
            acc[0, j] *= inv_n
            acc[1, j] *= inv_n
            acc[2, j] *= inv_n
        block_max[b] = bm
        if wall_m > 0:
            for j in range(m):
                c = c0 + j
                side = _wall_side(c, nxy, jb, jt)
                if side < 0:
                    continue
                q = c % nxy
                for k in range(3):
                    ubar[side, q, k] = acc[k, j]
                n = counts[c]
                if 1 <= n < wall_m:
                    nv = wall_m - n
                    sd = math.sqrt(nv * kT_over_m)
                    uw = u_bot if side == 0 else u_top
                    acc[0, j] = (n * acc[0, j] + nv * uw + sd * normal(key_wall, c, 0)) / wall_m
                    acc[1, j] = (n * acc[1, j] + sd * normal(key_wall, c, 1)) / wall_m
                    acc[2, j] = (n * acc[2, j] + sd * normal(key_wall, c, 2)) / wall_m
        # signed axis per cell, block-local (random axis: the first two draws, vectorised)
        ax = np.empty((3, _BLOCK))
        redo = np.ones(_BLOCK, dtype=np.bool_)
        if rule == RULE_RANDOM_AXIS:
            for j in range(m):
                b0 = random_bits(key_rot, c0 + j, 0)
                b1 = random_bits(key_rot, c0 + j, 1)
                p0, q0, s0 = _disc_point(b0)
                p1, q1, s1 = _disc_point(b1)
                first = s0 < 1.0
                p = p0 if first else p1
                q = q0 if first else q1
                sq = s0 if first else s1
                plus = ((b0 if first else b1) & _ONE) == _ONE
                redo[j] = sq >= 1.0
                r = 2.0 * math.sqrt(max(0.0, 1.0 - sq))
                r = r if plus else -r
                ax[0, j] = p * r
                ax[1, j] = q * r
                ax[2, j] = (1.0 - 2.0 * sq) if plus else (2.0 * sq - 1.0)
        ca, sa = (0.0, 1.0) if rule == RULE_LAMMPS else (cos_a, sin_a)
        for j in range(m):
            c = c0 + j
            u0 = acc[0, j]
            u1 = acc[1, j]
            u2 = acc[2, j]
            if _collides(c, counts[c], wall_m, nxy, jb, jt):
                if redo[j]:
                    n0, n1, n2 = signed_axis(key_rot, c, rule)
                else:
                    n0, n1, n2 = ax[0, j], ax[1, j], ax[2, j]
                r9 = _rodrigues(n0, n1, n2, ca, sa)
                for k in range(9):
                    data[c, 3 + k] = r9[k]
                if finish:
                    u0, u1, u2 = _minus_rotated(data, c, u0, u1, u2)
            else:
                for k in range(9):
                    data[c, 3 + k] = 0.0
                data[c, 3] = 1.0
                data[c, 7] = 1.0
                data[c, 11] = 1.0
                if finish:
                    u0, u1, u2 = 0.0, 0.0, 0.0
            data[c, 0] = u0
            data[c, 1] = u1
            data[c, 2] = u2


@njit(cache=True, inline="always")
def _minus_rotated(data, c, u0, u1, u2):
    """t = u - f_c R_c u, from the rotation part of the record ``data[c]``."""
    r0, r1, r2 = _rotate(data, c, u0, u1, u2)
    return u0 - r0, u1 - r1, u2 - r2


@njit(parallel=True, cache=True)
def cell_energy_sums(v, cell, data, partial, touched, le, le_u):
    """Scatter-add |v - u_c|^2 [velocity^2] into ``partial[k, cell, 0]``, chunked as
    :func:`cell_sums` (setting ``touched`` the same way, Lees–Edwards images likewise);
    u_c = ``data[c, :3]``."""
    n = v.shape[0]
    nchunks = partial.shape[0]
    size = (n + nchunks - 1) // nchunks
    for k in prange(nchunks):
        p = partial[k]
        tk = touched[k]
        for i in range(k * size, min(n, (k + 1) * size)):
            c = np.uint64(cell[i])
            tk[c >> _UBLOCK_BITS] = 1
            wx = v[i, 0]
            if le is not None:
                wx += le[i] * le_u
            wx -= data[c, 0]
            wy = v[i, 1] - data[c, 1]
            wz = v[i, 2] - data[c, 2]
            p[c, 0] += wx * wx + wy * wy + wz * wz


@njit(parallel=True, cache=True)
def cell_thermostat(partial, touched, counts, key_thermo, thermostat, kT_over_m, data,
                    wall_m, nxy, jb, jt):
    """Fold the thermostat factor into each cell's rotation, R_c <- f_c R_c, and finish the
    records: u_c in ``data[c, :3]`` (from :func:`cell_rotations` with ``finish=False``)
    becomes t_c = u_c - f_c R_c u_c.

    E = (1/2) sum |v - u|^2 [velocity^2] (per unit mass), from ``partial[:, c, 0]`` of the
    chunks that ``touched`` c's block, added in chunk order (then zeroed, flags cleared).
    THERMO_RESCALE: f = sqrt(E_t / E) with E_t = (3/2)(n - 1) kT/m; THERMO_MBS: E_t drawn from
    Gamma((3/2)(n - 1)) kT/m (Huang, Varghese, Gompper & Winkler, PRE 91, 013310 (2015)).
    f = 1 where E = 0 or n < 2, and in wall cells (``wall_m`` > 0), which the wall's virtual
    particles already keep at kT.
    """
    ncells = data.shape[0]
    nchunks = partial.shape[0]
    nblocks = (ncells + _BLOCK - 1) // _BLOCK
    for b in prange(nblocks):
        c0 = b * _BLOCK
        c1 = min(ncells, c0 + _BLOCK)
        e = np.zeros(_BLOCK)
        for k in range(nchunks):
            if touched[k, b]:
                touched[k, b] = 0
                for c in range(c0, c1):
                    e[c - c0] += partial[k, c, 0]
                    partial[k, c, 0] = 0.0
        for c in range(c0, c1):
            n = counts[c]
            ek = 0.5 * e[c - c0]
            wall = wall_m > 0 and _wall_side(c, nxy, jb, jt) >= 0
            if n >= 2 and ek > 0.0 and not wall:
                dof = 1.5 * (n - 1)
                if thermostat == THERMO_RESCALE:
                    target = dof * kT_over_m
                else:
                    target = gamma(key_thermo, c, 0, dof) * kT_over_m
                f = math.sqrt(target / ek)
                for j in range(3, CELL_DATA_COLS):
                    data[c, j] *= f
            t0, t1, t2 = _minus_rotated(data, c, data[c, 0], data[c, 1], data[c, 2])
            data[c, 0] = t0
            data[c, 1] = t1
            data[c, 2] = t2


@njit(cache=True)
def collide_cells(v, cell, partial, touched, counts, data, block_max, key_rot, key_thermo,
                  rule, cos_a, sin_a, thermostat, kT_over_m, wall_m, nxy, jb, jt, u_bot, u_top,
                  key_wall, ubar, wall_dp, le, le_u):
    """The per-cell part of one SRD collision: fill ``data`` (t_c, f_c R_c) for
    :func:`rotate_stream_bin` from the velocities ``v`` and cells ``cell``; returns the
    largest cell count. Thermostats need a second particle pass (relative kinetic energy).
    With walls (``wall_m`` > 0, see :func:`cell_rotations`) the x-momentum the collision gives
    to the particles of the top minus the bottom wall layer is added to ``wall_dp[0]``.
    Lees–Edwards: ``le``, ``le_u`` as in :func:`cell_sums` (``le`` = None: none).
    """
    cell_sums(v, cell, partial, touched, le, le_u)
    cell_rotations(partial, touched, key_rot, rule, cos_a, sin_a, counts, data, block_max,
                   wall_m, nxy, jb, jt, u_bot, u_top, kT_over_m, key_wall, ubar,
                   thermostat == THERMO_NONE)
    if thermostat != THERMO_NONE:
        cell_energy_sums(v, cell, data, partial, touched, le, le_u)
        cell_thermostat(partial, touched, counts, key_thermo, thermostat, kT_over_m, data,
                        wall_m, nxy, jb, jt)
    if wall_m > 0:
        wall_dp[0] += wall_collision_impulse(data, counts, ubar, nxy, jb, jt)
    return block_max.max()


@njit(cache=True)
def wall_collision_impulse(data, counts, ubar, nxy, jb, jt):
    """x-momentum per unit mass that one collision gives to the real particles of the top wall
    layer minus the bottom one: per cell n [(f R - I)(ubar - u)]_x, with ubar the real
    particles' mean and u the mean including virtual particles (zero where there are none):
    from the finished record, (f R - I)(ubar - u) = f R ubar - ubar + t."""
    total = 0.0
    for side in range(2):
        base = (jb if side == 0 else jt) * nxy
        sign = -1.0 if side == 0 else 1.0
        for q in range(nxy):
            c = base + q
            n = counts[c]
            if n == 0:
                continue
            d0 = ubar[side, q, 0]
            r0 = _rotate(data, c, d0, ubar[side, q, 1], ubar[side, q, 2])[0]
            total += sign * n * (r0 - d0 + data[c, 0])
    return total


@njit(parallel=True, cache=True, fastmath={"contract"})
def rotate_stream_bin(x, v, img, cell, data, dt, lx, ly, lz, inv_a0, ox, oy, oz, tab,
                      walls, u_bot, u_top, bounce_dp, le, le_u, le_delta):
    """Collide, stream and re-bin every particle (race-free: i writes only its own rows).

    v <- t_c + f_c R_c v (= u_c + f_c R_c (v - u_c)) from the record ``data[cell[i]]``
    (:data:`CELL_DATA_COLS`: three FMAs per component); x <- x + v dt [length], wrapped into
    [0, L) with image counts (the range test compares the bit patterns of x and L as unsigned
    integers, :func:`_outside`, which is x < 0 or x >= L without floating-point compares);
    ``cell[i]`` <- :func:`bin_index` of the new x with offsets (ox, oy, oz) (the next
    collision's grid). FMA contraction is allowed here: each particle always runs through the same
    (scalar) code, so results stay thread-count independent, and :func:`bin_index` is written so it
    cannot be contracted. With ``walls`` the z axis is bounded by no-slip walls
    (:func:`_bounce_back`); the x-momentum per unit mass each particle receives from them
    accumulates in ``bounce_dp[i]`` (top wall +, bottom -). The record of particle i +
    ``_PREFETCH`` is prefetched (a hint only: results do not depend on it).

    Lees–Edwards (``le`` not None): a particle of an image (le[i] = +-1) collides with
    v_x + le[i] U (U = ``le_u``) and keeps its own frame afterwards; crossing z = Lz upwards
    moves it by -delta along x and changes v_x by -U (downwards: +delta, +U), ``le_delta`` being
    the offset at the end of the step; ``le`` is then set for the next collision's grid
    (:func:`le_bin_index`).
    """
    nz = int(round(lz * inv_a0))
    base = np.uint64(data.ctypes.data)
    row = np.uint64(data.strides[0])
    last = x.shape[0] - 1
    for i in prange(x.shape[0]):
        # the record of the particle _PREFETCH ahead (both ends: it spans two cache lines)
        ahead = base + np.uint64(cell[min(i + _PREFETCH, last)]) * row
        prefetch(ahead)
        prefetch(ahead + row - np.uint64(8))
        c = np.uint64(cell[i])  # unsigned: no negative-index wraparound on the record reads
        sh = 0.0
        if le is not None:  # pruned at compile time without Lees–Edwards (le = None)
            sh = le[i] * le_u
        wx = v[i, 0] + sh
        wy = v[i, 1]
        wz = v[i, 2]
        # accumulate onto t, one FMA per term (fastmath contraction)
        vx = data[c, 0] + data[c, 3] * wx
        vx += data[c, 4] * wy
        vx += data[c, 5] * wz
        vy = data[c, 1] + data[c, 6] * wx
        vy += data[c, 7] * wy
        vy += data[c, 8] * wz
        vz = data[c, 2] + data[c, 9] * wx
        vz += data[c, 10] * wy
        vz += data[c, 11] * wz
        vx -= sh
        v[i, 0] = vx
        v[i, 1] = vy
        v[i, 2] = vz
        px = x[i, 0] + vx * dt
        py = x[i, 1] + vy * dt
        pz = x[i, 2] + vz * dt
        if _outside(px, lx) | _outside(py, ly) | _outside(pz, lz):
            if walls:
                if pz > lz or pz < 0.0:
                    px, py, pz, vx, vy, vz, dp = _bounce_back(x[i, 0], x[i, 1], x[i, 2], vx, vy,
                                                              vz, dt, lz, u_bot, u_top)
                    v[i, 0] = vx
                    v[i, 1] = vy
                    v[i, 2] = vz
                    bounce_dp[i] += dp
                dz = 0
            else:
                pz, dz = wrap_coordinate(pz, lz)
                if le is not None and dz != 0:  # through the sheared boundary: image frame
                    px -= dz * le_delta
                    vx -= dz * le_u
                    v[i, 0] = vx
            px, dx = wrap_coordinate(px, lx)
            py, dy = wrap_coordinate(py, ly)
            img[i, 0] += dx
            img[i, 1] += dy
            img[i, 2] += dz
        x[i, 0] = px
        x[i, 1] = py
        x[i, 2] = pz
        if le is not None:
            c_next, sgn = le_bin_index(px, py, pz, inv_a0, ox, oy, oz, tab, lx, nz, le_delta)
            cell[i] = c_next
            le[i] = sgn
        else:
            cell[i] = bin_index(px, py, pz, inv_a0, ox, oy, oz, tab)


@njit(parallel=True, cache=True)
def stream_and_bin(x, v, img, dt, L, inv_a0, ox, oy, oz, tab, cell):
    """Stream (as :func:`stream`) and store each particle's :func:`bin_index` in ``cell``."""
    for i in prange(x.shape[0]):
        for d in range(3):
            xn, di = wrap_coordinate(x[i, d] + v[i, d] * dt, L[d])
            x[i, d] = xn
            if di != 0:
                img[i, d] += di
        cell[i] = bin_index(x[i, 0], x[i, 1], x[i, 2], inv_a0, ox, oy, oz, tab)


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


@njit(cache=True)
def add_cell_sums(partial, touched, cells, sums):
    """Add extra (momentum per unit mass (3), count) to chunk 0's cell sums, in the given order
    (virtual particles of cells cut by colloids); call before :func:`collide_cells`."""
    for k in range(cells.shape[0]):
        c = cells[k]
        touched[0, c >> _BLOCK_BITS] = 1
        for q in range(4):
            partial[0, c, q] += sums[k, q]


@njit(parallel=True, cache=True)
def virtual_impulse(data, cells, sums, out):
    """Momentum per unit mass the real particles of each listed cell gained in the collision
    whose cell data (u, f R) is ``data``, when the cell also held virtual particles of total
    momentum P_v and number n_v (``sums``): (f R - I)(n_v u - P_v) = P_v - f R P_v - n_v t
    (finished record, :data:`CELL_DATA_COLS`), into ``out`` (K, 3)."""
    for k in prange(cells.shape[0]):
        c = cells[k]
        nv = sums[k, 3]
        r0, r1, r2 = _rotate(data, c, sums[k, 0], sums[k, 1], sums[k, 2])
        out[k, 0] = sums[k, 0] - r0 - nv * data[c, 0]
        out[k, 1] = sums[k, 1] - r1 - nv * data[c, 1]
        out[k, 2] = sums[k, 2] - r2 - nv * data[c, 2]


@njit(cache=True)
def real_counts(counts, cells, sums):
    """Real particles of each listed cell, n_r = counts - n_v, with n_v the virtual particles
    (``sums[:, 3]``) of every colloid listing the cell (cells listed once per colloid)."""
    order = np.argsort(cells, kind="mergesort")
    n_real = np.empty(cells.shape[0])
    a = 0
    while a < order.shape[0]:
        b, nv = a, 0.0
        while b < order.shape[0] and cells[order[b]] == cells[order[a]]:
            nv += sums[order[b], 3]
            b += 1
        for q in range(a, b):
            n_real[order[q]] = counts[cells[order[q]]] - nv
        a = b
    return n_real


@njit(cache=True)
def shift_cells(data, cells, n_real, refund):
    """Take back from the real particles of each listed cell the momentum per unit mass
    ``refund`` (K, 3) they gained from its virtual particles, as one velocity shift of the
    cell, t <- t - refund / n_r (in list order: deterministic); rows with n_r = 0 must be 0."""
    for k in range(cells.shape[0]):
        if n_real[k] > 0.5:
            c = cells[k]
            for d in range(3):
                data[c, d] -= refund[k, d] / n_real[k]


@njit(parallel=True, cache=True)
def profile_rescale(x, v, rate, lz, kT_over_m, nchunks):
    """Rescale the velocities relative to the flow u_x = rate (z - lz/2) by one factor so their
    kinetic energy about their mean is 3/2 (N - 1) kT (the mean kept: momentum unchanged).
    Sums over fixed ``nchunks`` particle chunks added in order (thread-count independent).
    Returns the factor (1 if the relative kinetic energy is zero)."""
    n = x.shape[0]
    size = (n + nchunks - 1) // nchunks
    part = np.zeros((nchunks, 4))
    for c in prange(nchunks):
        s0 = 0.0
        s1 = 0.0
        s2 = 0.0
        q = 0.0
        for i in range(c * size, min(n, (c + 1) * size)):
            cx = v[i, 0] - rate * (x[i, 2] - 0.5 * lz)
            s0 += cx
            s1 += v[i, 1]
            s2 += v[i, 2]
            q += cx * cx + v[i, 1] * v[i, 1] + v[i, 2] * v[i, 2]
        part[c, 0] = s0
        part[c, 1] = s1
        part[c, 2] = s2
        part[c, 3] = q
    s = np.zeros(4)
    for c in range(nchunks):
        for k in range(4):
            s[k] += part[c, k]
    if n == 0:
        return 1.0
    m0, m1, m2 = s[0] / n, s[1] / n, s[2] / n
    twice_kinetic = s[3] - n * (m0 * m0 + m1 * m1 + m2 * m2)  # sum |c - mean|^2
    if twice_kinetic <= 0.0:
        return 1.0
    f = math.sqrt(3.0 * (n - 1) * kT_over_m / twice_kinetic)
    for i in prange(n):
        flow = rate * (x[i, 2] - 0.5 * lz)
        v[i, 0] = flow + m0 + f * (v[i, 0] - flow - m0)
        v[i, 1] = m1 + f * (v[i, 1] - m1)
        v[i, 2] = m2 + f * (v[i, 2] - m2)
    return f
