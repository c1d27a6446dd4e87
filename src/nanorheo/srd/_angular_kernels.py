"""numba kernels of the angular-momentum-conserving SRD collision (SRD+a).

In each cell, after the rotation of the velocities relative to the cell mean u,

    v_i' = u + R (v_i - u) + Omega x (r_i - r_cm),   Omega = I^-1 (L - L_R),

with r_cm the cell's centre of mass, I its moment-of-inertia tensor about r_cm (per unit mass),
L = sum (r_i - r_cm) x (v_i - u) the angular momentum before and L_R the same after the bare
rotation. The correction adds no momentum (sum (r_i - r_cm) = 0) and restores L exactly, so each
cell keeps its momentum and its angular momentum about any point; kinetic energy is not kept
(Noguchi, Kikuchi & Gompper, EPL 78, 10005 (2007); Götze, Noguchi & Gompper, PRE 76, 046705
(2007); Noguchi & Gompper, PRE 78, 016706 (2008)).

Positions enter as coordinates within the (shifted, periodically folded) cell, in [0, a0) per
axis, computed from the same floor as the binning (:func:`nanorheo.core._kernels.bin_index`),
so a cell that wraps through the periodic boundary is one contiguous cube.

A collision is three passes: :func:`cell_moments` (serial over the particles, in index order:
the same sums for any thread count), :func:`cell_records` (per cell: mean, centre of mass,
rotation, Omega and the thermostat), :func:`apply_records` (per particle).
"""

import math

from numba import njit, prange

from nanorheo.core.rng import gamma
from nanorheo.srd._kernels import THERMO_NONE, THERMO_RESCALE, rotation_matrix

#: columns of the per-cell moments (per unit mass): 0 count, 1-3 sum v, 4-6 sum r,
#: 7-12 sum r r^T (xx, yy, zz, xy, xz, yz), 13-21 sum r_a v_b (row-major a, b), 22 sum |v|^2
MOMENT_COLS = 23
#: columns of the per-cell record: 0-2 u, 3-11 f R (row-major), 12-14 Omega, 15-17 r_cm.
#: A cell that does not collide has u = 0, R = I, Omega = 0: its particles are left unchanged.
RECORD_COLS = 18
#: a cell of >= 3 particles whose inertia tensor has det(I) <= DEGENERATE tr(I/2)^3 (all its
#: particles within rounding of one line) does not collide this step
DEGENERATE = 1e-9


@njit(cache=True, inline="always")
def _local(p, o, inv_a0, a0):
    """Coordinate [length] within the cell along one axis: the fractional part of the same
    (p + o)/a0 whose floor bins the particle."""
    s = (p + o) * inv_a0
    return (s - int(s)) * a0


@njit(cache=True)
def cell_moments(x, v, cell, inv_a0, ox, oy, oz, a0, mom, occupied_only):
    """Add each particle's terms to the sums ``mom`` (ncells, :data:`MOMENT_COLS`) of its cell,
    in particle order; with ``occupied_only`` only to cells that already hold a particle (the
    virtual particles join the cells of real particles only)."""
    for i in range(x.shape[0]):
        c = cell[i]
        if occupied_only and mom[c, 0] == 0.0:
            continue
        rx = _local(x[i, 0], ox, inv_a0, a0)
        ry = _local(x[i, 1], oy, inv_a0, a0)
        rz = _local(x[i, 2], oz, inv_a0, a0)
        vx, vy, vz = v[i, 0], v[i, 1], v[i, 2]
        m = mom[c]
        m[0] += 1.0
        m[1] += vx
        m[2] += vy
        m[3] += vz
        m[4] += rx
        m[5] += ry
        m[6] += rz
        m[7] += rx * rx
        m[8] += ry * ry
        m[9] += rz * rz
        m[10] += rx * ry
        m[11] += rx * rz
        m[12] += ry * rz
        m[13] += rx * vx
        m[14] += rx * vy
        m[15] += rx * vz
        m[16] += ry * vx
        m[17] += ry * vy
        m[18] += ry * vz
        m[19] += rz * vx
        m[20] += rz * vy
        m[21] += rz * vz
        m[22] += vx * vx + vy * vy + vz * vz


@njit(cache=True, inline="always")
def _pinv_apply(n, sxx, syy, szz, sxy, sxz, syz, b0, b1, b2):
    """I^+ b for the inertia tensor I = tr(S) 1 - S of the central second moments S (per unit
    mass); (0, 0, 0, False) where the cell is degenerate (see :data:`DEGENERATE`).

    Two particles: I = s (1 - d d^T) with s = tr(S), d the unit separation, I^+ = (1 - d d^T)/s,
    and S b / s = d (d . b). Otherwise the inverse by cofactors."""
    s = sxx + syy + szz
    if s <= 0.0:
        return 0.0, 0.0, 0.0, False
    if n == 2:
        p0 = (sxx * b0 + sxy * b1 + sxz * b2) / s
        p1 = (sxy * b0 + syy * b1 + syz * b2) / s
        p2 = (sxz * b0 + syz * b1 + szz * b2) / s
        return (b0 - p0) / s, (b1 - p1) / s, (b2 - p2) / s, True
    i00, i11, i22 = syy + szz, sxx + szz, sxx + syy
    i01, i02, i12 = -sxy, -sxz, -syz
    c00 = i11 * i22 - i12 * i12
    c01 = i02 * i12 - i01 * i22
    c02 = i01 * i12 - i02 * i11
    det = i00 * c00 + i01 * c01 + i02 * c02
    if det <= DEGENERATE * (0.5 * s) ** 3:
        return 0.0, 0.0, 0.0, False
    c11 = i00 * i22 - i02 * i02
    c12 = i01 * i02 - i00 * i12
    c22 = i00 * i11 - i01 * i01
    inv = 1.0 / det
    return ((c00 * b0 + c01 * b1 + c02 * b2) * inv, (c01 * b0 + c11 * b1 + c12 * b2) * inv,
            (c02 * b0 + c12 * b1 + c22 * b2) * inv, True)


@njit(parallel=True, cache=True)
def cell_records(mom, key_rot, key_thermo, rule, cos_a, sin_a, thermostat, kT_over_m, rec):
    """Per cell, the record (u, f R, Omega, r_cm) of :data:`RECORD_COLS` from the moments.

    Thermostat: the velocities relative to the cell's rigid motion u + Omega_c x (r - r_cm),
    Omega_c = I^+ L, are scaled to a kinetic energy E_t, which keeps momentum and angular
    momentum; that is R <- f R and Omega <- Omega_c + f (Omega - Omega_c). Their energy after
    the bare collision is (1/2)(sum |v - u|^2 - L_R . I^+ L_R). With dof = 3n - 6 (n = 2: 1):
    THERMO_RESCALE sets E_t = (dof/2) kT/m; THERMO_MBS draws it from Gamma(dof/2) kT/m (random
    numbers from ``key_thermo``), the canonical law of that energy, so the velocities stay
    Maxwellian at small mean free paths (Huang, Varghese, Gompper & Winkler, PRE 91, 013310
    (2015)), where rescaling to the mean does not.
    """
    for c in prange(mom.shape[0]):
        r = rec[c]
        r[:] = 0.0
        r[3] = 1.0
        r[7] = 1.0
        r[11] = 1.0
        m = mom[c]
        n = int(m[0])
        if n < 2:
            continue
        inv_n = 1.0 / m[0]
        u0, u1, u2 = m[1] * inv_n, m[2] * inv_n, m[3] * inv_n
        c0, c1, c2 = m[4] * inv_n, m[5] * inv_n, m[6] * inv_n
        sxx = m[7] - m[4] * c0
        syy = m[8] - m[5] * c1
        szz = m[9] - m[6] * c2
        sxy = m[10] - m[4] * c1
        sxz = m[11] - m[4] * c2
        syz = m[12] - m[5] * c2
        # T_ab = sum (r - r_cm)_a (v - u)_b
        t00, t01, t02 = m[13] - m[4] * u0, m[14] - m[4] * u1, m[15] - m[4] * u2
        t10, t11, t12 = m[16] - m[5] * u0, m[17] - m[5] * u1, m[18] - m[5] * u2
        t20, t21, t22 = m[19] - m[6] * u0, m[20] - m[6] * u1, m[21] - m[6] * u2
        l0, l1, l2 = t12 - t21, t20 - t02, t01 - t10
        q = rotation_matrix(key_rot, c, rule, cos_a, sin_a)
        # L_R = sum (r - r_cm) x R (v - u): eps_ijk (T R^T)_jk
        a01 = t00 * q[3] + t01 * q[4] + t02 * q[5]
        a02 = t00 * q[6] + t01 * q[7] + t02 * q[8]
        a10 = t10 * q[0] + t11 * q[1] + t12 * q[2]
        a12 = t10 * q[6] + t11 * q[7] + t12 * q[8]
        a20 = t20 * q[0] + t21 * q[1] + t22 * q[2]
        a21 = t20 * q[3] + t21 * q[4] + t22 * q[5]
        lr0, lr1, lr2 = a12 - a21, a20 - a02, a01 - a10
        w0, w1, w2, ok = _pinv_apply(n, sxx, syy, szz, sxy, sxz, syz,
                                     l0 - lr0, l1 - lr1, l2 - lr2)
        if not ok:
            continue
        f = 1.0
        if thermostat != THERMO_NONE:
            g0, g1, g2, _ = _pinv_apply(n, sxx, syy, szz, sxy, sxz, syz, l0, l1, l2)
            h0, h1, h2, _ = _pinv_apply(n, sxx, syy, szz, sxy, sxz, syz, lr0, lr1, lr2)
            e_int = 0.5 * (m[22] - m[0] * (u0 * u0 + u1 * u1 + u2 * u2)
                           - (lr0 * h0 + lr1 * h1 + lr2 * h2))
            dof = 1.0 if n == 2 else 3.0 * n - 6.0
            if e_int > 0.0:
                target = 0.5 * dof if thermostat == THERMO_RESCALE else \
                    gamma(key_thermo, c, 0, 0.5 * dof)
                f = math.sqrt(target * kT_over_m / e_int)
                w0 = g0 + f * (w0 - g0)
                w1 = g1 + f * (w1 - g1)
                w2 = g2 + f * (w2 - g2)
        r[0], r[1], r[2] = u0, u1, u2
        for j in range(9):
            r[3 + j] = f * q[j]
        r[12], r[13], r[14] = w0, w1, w2
        r[15], r[16], r[17] = c0, c1, c2


@njit(parallel=True, cache=True)
def apply_records(x, v, cell, inv_a0, ox, oy, oz, a0, rec):
    """v_i <- u + f R (v_i - u) + Omega x (r_i - r_cm) with the record of particle i's cell."""
    for i in prange(x.shape[0]):
        r = rec[cell[i]]
        w0, w1, w2 = v[i, 0] - r[0], v[i, 1] - r[1], v[i, 2] - r[2]
        d0 = _local(x[i, 0], ox, inv_a0, a0) - r[15]
        d1 = _local(x[i, 1], oy, inv_a0, a0) - r[16]
        d2 = _local(x[i, 2], oz, inv_a0, a0) - r[17]
        o0, o1, o2 = r[12], r[13], r[14]
        v[i, 0] = r[0] + (r[3] * w0 + r[4] * w1 + r[5] * w2) + (o1 * d2 - o2 * d1)
        v[i, 1] = r[1] + (r[6] * w0 + r[7] * w1 + r[8] * w2) + (o2 * d0 - o0 * d2)
        v[i, 2] = r[2] + (r[9] * w0 + r[10] * w1 + r[11] * w2) + (o0 * d1 - o1 * d0)


def collide(x, v, cell, inv_a0, offsets, a0, key_rot, key_thermo, rule, cos_a, sin_a,
            thermostat, kT_over_m, mom, rec, virtual=None):
    """One SRD+a collision of every cell in place (the three passes). ``virtual``: optional
    (positions, velocities, cells) of virtual particles, which join the cells holding real
    particles and whose velocities are updated in place like theirs."""
    ox, oy, oz = offsets
    mom[:] = 0.0
    cell_moments(x, v, cell, inv_a0, ox, oy, oz, a0, mom, False)
    if virtual is not None:
        cell_moments(*virtual, inv_a0, ox, oy, oz, a0, mom, True)
    cell_records(mom, key_rot, key_thermo, rule, cos_a, sin_a, thermostat, kT_over_m, rec)
    apply_records(x, v, cell, inv_a0, ox, oy, oz, a0, rec)
    if virtual is not None:
        apply_records(*virtual, inv_a0, ox, oy, oz, a0, rec)
