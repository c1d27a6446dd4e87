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


@njit(parallel=True, cache=True)
def stream(x, v, img, dt, L):
    """Ballistic streaming x += v dt with periodic wrap and image counting."""
    for i in prange(x.shape[0]):
        for d in range(3):
            xn, di = _wrap(x[i, d] + v[i, d] * dt, L[d])
            x[i, d] = xn
            if di != 0:
                img[i, d] += di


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
            p, q, sq = _disc_point(bits)
            sign_bit = bits & _ONE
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
#: columns of the per-cell collision data: u (3) [velocity], then f R (9) row-major.
CELL_DATA_COLS = 12
#: cells per block of the per-cell pass (and of the ``touched`` flags of the partial sums).
_BLOCK_BITS = 8
_BLOCK = 1 << _BLOCK_BITS


@njit(parallel=True, cache=True)
def cell_sums(v, cell, partial, touched):
    """Scatter-add velocities [velocity] and counts per cell, chunk by chunk.

    ``partial`` (K, ncells, 4) float64 must be zero on entry (the kernels that read it zero it
    again). Chunk k of K contiguous particle ranges adds (v_i, 1) into ``partial[k, cell[i]]``
    in index order, so each partial is independent of the thread count. ``touched[k, b]`` is
    set to 1 for every block b of ``_BLOCK`` cells that chunk k added to (it must be 0 on entry
    and is cleared by :func:`cell_rotations`).
    """
    n = v.shape[0]
    nchunks = partial.shape[0]
    size = (n + nchunks - 1) // nchunks
    for k in prange(nchunks):
        p = partial[k]
        tk = touched[k]
        for i in range(k * size, min(n, (k + 1) * size)):
            c = cell[i]
            tk[c >> _BLOCK_BITS] = 1
            p[c, 0] += v[i, 0]
            p[c, 1] += v[i, 1]
            p[c, 2] += v[i, 2]
            p[c, 3] += 1.0


@njit(cache=True, inline="always")
def _set_identity(data, c):
    for k in range(CELL_DATA_COLS):
        data[c, k] = 0.0
    data[c, 3] = 1.0
    data[c, 7] = 1.0
    data[c, 11] = 1.0


@njit(cache=True, inline="always")
def _disc_point(bits):
    """(p, q, p^2 + q^2) of one 64-bit draw, p and q uniform on [-1, 1) (31 bits each)."""
    p = np.float64(np.int64(bits >> _S33)) * _TWO_M30 - 1.0
    q = np.float64(np.int64((bits >> _S2) & _MASK31)) * _TWO_M30 - 1.0
    return p, q, p * p + q * q


@njit(parallel=True, cache=True)
def cell_rotations(partial, touched, key_rot, rule, cos_a, sin_a, counts, data, block_max,
                   wall_m, nxy, jb, jt, u_bot, u_top, kT_over_m, key_wall, ubar):
    """Per cell: reduce (and zero) the partial sums; mean velocity u and rotation R.

    ``data[c]`` = (u_c [velocity], R_c row-major) for cells of >= 2 particles, R_c =
    :func:`rotation_matrix` (the same random numbers, the same matrix); (0, identity) for
    fewer, so the collision leaves a lone particle exactly unchanged. The partials of the
    chunks that touched the block of c are added in chunk order (and zeroed, as are the
    ``touched`` flags). ``counts[c]`` = particles in c; ``block_max[b]`` = the largest count in
    block b of ``_BLOCK`` cells.

    The random-axis rule runs as block-local loops that vectorise: the first two draws of every
    cell, then a select; only cells whose first two draws both miss the disc (4.6 %) redo the
    rejection loop.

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
    omc = 1.0 - cos_a
    for b in prange(nblocks):
        c0 = b * _BLOCK
        c1 = min(ncells, c0 + _BLOCK)
        bm = 0
        for c in range(c0, c1):
            data[c, 0] = 0.0
            data[c, 1] = 0.0
            data[c, 2] = 0.0
            data[c, 3] = 0.0  # the count, for now
        for k in range(nchunks):
            if touched[k, b]:
                touched[k, b] = 0
                for c in range(c0, c1):
                    data[c, 0] += partial[k, c, 0]
                    data[c, 1] += partial[k, c, 1]
                    data[c, 2] += partial[k, c, 2]
                    data[c, 3] += partial[k, c, 3]
                    partial[k, c, 0] = 0.0
                    partial[k, c, 1] = 0.0
                    partial[k, c, 2] = 0.0
                    partial[k, c, 3] = 0.0
        for c in range(c0, c1):
            sn = data[c, 3]
            n = np.int32(sn)
            counts[c] = n
            bm = max(bm, n)
            inv_n = 1.0 / max(sn, 1.0)
            data[c, 0] *= inv_n
            data[c, 1] *= inv_n
            data[c, 2] *= inv_n
        block_max[b] = bm
        if wall_m > 0:
            for c in range(c0, c1):
                side = _wall_side(c, nxy, jb, jt)
                if side < 0:
                    continue
                q = c % nxy
                for k in range(3):
                    ubar[side, q, k] = data[c, k]
                n = counts[c]
                if 1 <= n < wall_m:
                    nv = wall_m - n
                    sd = math.sqrt(nv * kT_over_m)
                    uw = u_bot if side == 0 else u_top
                    data[c, 0] = (n * data[c, 0] + nv * uw + sd * normal(key_wall, c, 0)) / wall_m
                    data[c, 1] = (n * data[c, 1] + sd * normal(key_wall, c, 1)) / wall_m
                    data[c, 2] = (n * data[c, 2] + sd * normal(key_wall, c, 2)) / wall_m
        if rule == RULE_RANDOM_AXIS:
            # axis (n0, n1, n2) and signed sine per cell, in contiguous block-local arrays
            ax = np.empty((4, _BLOCK))
            redo = np.empty(_BLOCK, dtype=np.bool_)
            for j in range(c1 - c0):
                b0 = random_bits(key_rot, c0 + j, 0)
                b1 = random_bits(key_rot, c0 + j, 1)
                p0, q0, s0 = _disc_point(b0)
                p1, q1, s1 = _disc_point(b1)
                first = s0 < 1.0
                p = p0 if first else p1
                q = q0 if first else q1
                sq = s0 if first else s1
                bb = b0 if first else b1
                redo[j] = sq >= 1.0
                r = 2.0 * math.sqrt(max(0.0, 1.0 - sq))
                ax[0, j] = p * r
                ax[1, j] = q * r
                ax[2, j] = 1.0 - 2.0 * sq
                ax[3, j] = sin_a if (bb & _ONE) == _ONE else -sin_a
            for c in range(c0, c1):
                j = c - c0
                n0 = ax[0, j]
                n1 = ax[1, j]
                n2 = ax[2, j]
                s = ax[3, j]
                data[c, 3] = cos_a + omc * n0 * n0
                data[c, 4] = omc * n0 * n1 - s * n2
                data[c, 5] = omc * n0 * n2 + s * n1
                data[c, 6] = omc * n1 * n0 + s * n2
                data[c, 7] = cos_a + omc * n1 * n1
                data[c, 8] = omc * n1 * n2 - s * n0
                data[c, 9] = omc * n2 * n0 - s * n1
                data[c, 10] = omc * n2 * n1 + s * n0
                data[c, 11] = cos_a + omc * n2 * n2
            for c in range(c0, c1):
                if not _collides(c, counts[c], wall_m, nxy, jb, jt):
                    _set_identity(data, c)
                elif redo[c - c0]:
                    r9 = rotation_matrix(key_rot, c, rule, cos_a, sin_a)
                    for k in range(9):
                        data[c, 3 + k] = r9[k]
        else:
            for c in range(c0, c1):
                if not _collides(c, counts[c], wall_m, nxy, jb, jt):
                    _set_identity(data, c)
                else:
                    r9 = rotation_matrix(key_rot, c, rule, cos_a, sin_a)
                    for k in range(9):
                        data[c, 3 + k] = r9[k]


@njit(parallel=True, cache=True)
def cell_energy_sums(v, cell, data, partial, touched):
    """Scatter-add |v - u_c|^2 [velocity^2] into ``partial[k, cell, 0]``, chunked as
    :func:`cell_sums` (setting ``touched`` the same way); u_c = ``data[c, :3]``."""
    n = v.shape[0]
    nchunks = partial.shape[0]
    size = (n + nchunks - 1) // nchunks
    for k in prange(nchunks):
        p = partial[k]
        tk = touched[k]
        for i in range(k * size, min(n, (k + 1) * size)):
            c = cell[i]
            tk[c >> _BLOCK_BITS] = 1
            wx = v[i, 0] - data[c, 0]
            wy = v[i, 1] - data[c, 1]
            wz = v[i, 2] - data[c, 2]
            p[c, 0] += wx * wx + wy * wy + wz * wz


@njit(parallel=True, cache=True)
def cell_thermostat(partial, touched, counts, key_thermo, thermostat, kT_over_m, data,
                    wall_m, nxy, jb, jt):
    """Fold the thermostat factor into each cell's rotation: R_c <- f_c R_c.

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
            if wall_m > 0 and _wall_side(c, nxy, jb, jt) >= 0:
                continue
            if n >= 2 and ek > 0.0:
                dof = 1.5 * (n - 1)
                if thermostat == THERMO_RESCALE:
                    target = dof * kT_over_m
                else:
                    target = gamma(key_thermo, c, 0, dof) * kT_over_m
                f = math.sqrt(target / ek)
                for j in range(3, CELL_DATA_COLS):
                    data[c, j] *= f


@njit(cache=True)
def collide_cells(v, cell, partial, touched, counts, data, block_max, key_rot, key_thermo,
                  rule, cos_a, sin_a, thermostat, kT_over_m, wall_m, nxy, jb, jt, u_bot, u_top,
                  key_wall, ubar, wall_dp):
    """The per-cell part of one SRD collision: fill ``data`` (u_c, f_c R_c) for
    :func:`rotate_stream_bin` from the velocities ``v`` and cells ``cell``; returns the
    largest cell count. Thermostats need a second particle pass (relative kinetic energy).
    With walls (``wall_m`` > 0, see :func:`cell_rotations`) the x-momentum the collision gives
    to the particles of the top minus the bottom wall layer is added to ``wall_dp[0]``.
    """
    cell_sums(v, cell, partial, touched)
    cell_rotations(partial, touched, key_rot, rule, cos_a, sin_a, counts, data, block_max,
                   wall_m, nxy, jb, jt, u_bot, u_top, kT_over_m, key_wall, ubar)
    if thermostat != THERMO_NONE:
        cell_energy_sums(v, cell, data, partial, touched)
        cell_thermostat(partial, touched, counts, key_thermo, thermostat, kT_over_m, data,
                        wall_m, nxy, jb, jt)
    if wall_m > 0:
        wall_dp[0] += wall_collision_impulse(data, counts, ubar, nxy, jb, jt)
    return block_max.max()


@njit(cache=True)
def wall_collision_impulse(data, counts, ubar, nxy, jb, jt):
    """x-momentum per unit mass that one collision gives to the real particles of the top wall
    layer minus the bottom one: per cell n [(f R - I)(ubar - u)]_x, with ubar the real
    particles' mean and u the mean including virtual particles (zero where there are none)."""
    total = 0.0
    for side in range(2):
        base = (jb if side == 0 else jt) * nxy
        sign = -1.0 if side == 0 else 1.0
        for q in range(nxy):
            c = base + q
            n = counts[c]
            if n == 0:
                continue
            d0 = ubar[side, q, 0] - data[c, 0]
            d1 = ubar[side, q, 1] - data[c, 1]
            d2 = ubar[side, q, 2] - data[c, 2]
            total += sign * n * ((data[c, 3] - 1.0) * d0 + data[c, 4] * d1 + data[c, 5] * d2)
    return total


@njit(parallel=True, cache=True, fastmath={"contract"})
def rotate_stream_bin(x, v, img, cell, data, dt, lx, ly, lz, inv_a0, ox, oy, oz, tab,
                      walls, u_bot, u_top, bounce_dp):
    """Collide, stream and re-bin every particle (race-free: i writes only its own rows).

    v <- u_c + R_c (v - u_c) with (u_c, R_c) = ``data[cell[i]]``; x <- x + v dt [length],
    wrapped into [0, L) with image counts; ``cell[i]`` <- :func:`bin_index` of the new x with
    offsets (ox, oy, oz) (the next collision's grid). FMA contraction is allowed here: each
    particle always runs through the same (scalar) code, so results stay thread-count
    independent, and :func:`bin_index` is written so it cannot be contracted. With ``walls``
    the z axis is bounded by no-slip walls (:func:`_bounce_back`); the x-momentum per unit mass
    each particle receives from them accumulates in ``bounce_dp[i]`` (top wall +, bottom -).
    """
    for i in prange(x.shape[0]):
        c = cell[i]
        ux = data[c, 0]
        uy = data[c, 1]
        uz = data[c, 2]
        wx = v[i, 0] - ux
        wy = v[i, 1] - uy
        wz = v[i, 2] - uz
        vx = ux + (data[c, 3] * wx + data[c, 4] * wy + data[c, 5] * wz)
        vy = uy + (data[c, 6] * wx + data[c, 7] * wy + data[c, 8] * wz)
        vz = uz + (data[c, 9] * wx + data[c, 10] * wy + data[c, 11] * wz)
        v[i, 0] = vx
        v[i, 1] = vy
        v[i, 2] = vz
        px = x[i, 0] + vx * dt
        py = x[i, 1] + vy * dt
        pz = x[i, 2] + vz * dt
        if px >= lx or px < 0.0 or py >= ly or py < 0.0 or pz >= lz or pz < 0.0:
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
                pz, dz = _wrap(pz, lz)
            px, dx = _wrap(px, lx)
            py, dy = _wrap(py, ly)
            img[i, 0] += dx
            img[i, 1] += dy
            img[i, 2] += dz
        x[i, 0] = px
        x[i, 1] = py
        x[i, 2] = pz
        cell[i] = bin_index(px, py, pz, inv_a0, ox, oy, oz, tab)


@njit(parallel=True, cache=True)
def stream_and_bin(x, v, img, dt, L, inv_a0, ox, oy, oz, tab, cell):
    """Stream (as :func:`stream`) and store each particle's :func:`bin_index` in ``cell``."""
    for i in prange(x.shape[0]):
        for d in range(3):
            xn, di = _wrap(x[i, d] + v[i, d] * dt, L[d])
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


@njit(cache=True)
def virtual_impulse(data, cells, sums, out):
    """Momentum per unit mass the real particles of each listed cell gained in the collision
    whose cell data (u, f R) is ``data``, when the cell also held virtual particles of total
    momentum P_v and number n_v (``sums``): (f R - I)(n_v u - P_v), into ``out`` (K, 3)."""
    for k in range(cells.shape[0]):
        c = cells[k]
        nv = sums[k, 3]
        d0 = nv * data[c, 0] - sums[k, 0]
        d1 = nv * data[c, 1] - sums[k, 1]
        d2 = nv * data[c, 2] - sums[k, 2]
        out[k, 0] = (data[c, 3] - 1.0) * d0 + data[c, 4] * d1 + data[c, 5] * d2
        out[k, 1] = data[c, 6] * d0 + (data[c, 7] - 1.0) * d1 + data[c, 8] * d2
        out[k, 2] = data[c, 9] * d0 + data[c, 10] * d1 + (data[c, 11] - 1.0) * d2
