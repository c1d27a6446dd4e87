"""numba kernels of pair forces: one pair form per call, parameters and cutoffs per type pair.

Over a full neighbour list (:mod:`nanorheo.nlist`) each particle sums its own row; the pairs a
``Multi`` list keeps once are added to both particles by the Newton kernels (point pairs slab
by slab, sphere-point pairs through a pair buffer applied in one pass). Either way every
particle's sum runs in an order fixed by the list: forces are bit-identical for any thread
count.
"""

import math

import numpy as np
from numba import njit, prange

from nanorheo.core._kernels import nearest_image, sheared_image
from nanorheo.force import formulas

KIND_WCA = 0
KIND_LJ = 1
KIND_COLLOID = 2
KIND_YUKAWA = 3
KIND_DLVO = 4
KIND_OVERLAP = 5
KIND_WCA_EXPAND = 6
KIND_TABLE = 7


@njit(cache=True, inline="always")
def pair_energy(kind, r, ai, aj, p):
    """(U, dU/dr) of one pair at distance r, radii ai, aj, parameters p (see ``KIND_*``)."""
    if kind == KIND_WCA:  # p = (eps, sigma_add): sigma = ai + aj + sigma_add (contact)
        return formulas.wca(r, p[0], ai + aj + p[1])
    if kind == KIND_LJ:  # p = (eps, sigma)
        return formulas.lj(r, p[0], p[1])
    if kind == KIND_WCA_EXPAND:  # p = (eps, sigma): WCA of the surface gap (lj/expand)
        return formulas.wca_expand(r, p[0], p[1], ai + aj - p[1])
    if kind == KIND_COLLOID:  # p = (A, sigma); the branch of LAMMPS colloid from the radii
        if ai > 0.0 and aj > 0.0:
            return formulas.colloid_colloid(r, p[0], p[1], ai, aj)
        if ai > 0.0 or aj > 0.0:
            return formulas.colloid_solvent(r, p[0], p[1], ai + aj)
        return formulas.colloid_point(r, p[0], p[1])
    if kind == KIND_YUKAWA:  # p = (A, kappa)
        return formulas.yukawa_colloid(r, p[0], p[1], ai, aj)
    if kind == KIND_TABLE:  # p = (r_0, dr, n, U_k..., U'_k...)
        return formulas.table(r, p)
    if kind == KIND_OVERLAP:  # soft overlap energy (ai + aj - r)^2 / 2 (packing), no p
        ov = ai + aj - r
        return (0.5 * ov * ov, -ov) if ov > 0.0 else (0.0, 0.0)
    # KIND_DLVO: screened Coulomb + integrated LJ (Hamaker + core), p = (A_y, kappa, A_H, sigma)
    u1, d1 = formulas.yukawa_colloid(r, p[0], p[1], ai, aj)
    u2, d2 = formulas.colloid_colloid(r, p[2], p[3], ai, aj)
    return u1 + u2, d1 + d2


#: the empty windows (W = 0) of :func:`pair_forces`: the plain virial
NO_WINDOWS = np.zeros((0, 3))
#: the empty virial tensor (N = 0) of :func:`pair_forces`: not computed
NO_TENSOR = np.zeros((0, 6))


@njit(cache=True, inline="always")
def window_length(z, dz, windows, lz):
    """sign(dz) times the weighted length of the segment from z - dz to z that lies in the
    periodic z windows (W, 3) = (lo, hi, weight), 0 <= lo < hi <= Lz, ``z`` in [0, Lz),
    |dz| < Lz / 2. With one window (0, Lz, 1) it is dz: the windowed pair virial
    sum F_x window_length is the Irving–Kirkwood pair flux through the windows' planes
    (Irving & Kirkwood, J. Chem. Phys. 18, 817 (1950))."""
    a = min(z - dz, z)
    b = max(z - dz, z)
    total = 0.0
    for w in range(windows.shape[0]):
        inside = 0.0
        for k in (-1.0, 0.0, 1.0):
            inside += max(0.0, min(b, windows[w, 1] + k * lz) - max(a, windows[w, 0] + k * lz))
        total += windows[w, 2] * inside
    return total if dz >= 0.0 else -total


@njit(parallel=True, cache=True)
def pair_forces(x, L, typeid, radius, start, neigh, kind, params, rc2, shift, forces, energy,
                delta, virial, windows, accumulate, tensor):
    """Forces (N, 3) and per-particle energies (N,) (half of each pair energy, shifted by
    ``shift[ti, tj]`` so U(r_cut) = 0) from a full neighbour list; pairs at r^2 >= ``rc2[ti, tj]``
    are skipped. ``params`` (T, T, P): the form's parameters per type pair. ``delta``: the
    Lees–Edwards offset (0: plain periodic box); ``virial[i]`` = half of sum_j z_ij F_x,ij
    [energy], so sum(virial) = sum over pairs z_ij F_x,ij (the pair part of Pi_xz V).
    ``windows`` (W, 3): if W > 0, z_ij is replaced by :func:`window_length` of the pair's
    segment (``x`` wrapped into the box along z).
    ``tensor`` (N, 6) unless empty: per-particle halves of the pair virial sum_j r_ij,a F_ij,b
    [energy] in the order xx, yy, zz, xy, xz, yz (LAMMPS' order). ``accumulate``: add to
    forces, energy, virial and tensor instead of overwriting them. Returns (the smallest
    r / (a_i + a_j), the particle i where it is; -1 if no pair has radii)."""
    n = x.shape[0]
    closest = np.full(n, np.inf)
    with_tensor = tensor.shape[0] > 0
    for i in prange(n):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        e = 0.0
        w = 0.0
        txx = 0.0
        tyy = 0.0
        tzz = 0.0
        txy = 0.0
        txz = 0.0
        tyz = 0.0
        ti = typeid[i]
        for q in range(start[i], start[i + 1]):
            j = neigh[q]
            tj = typeid[j]
            dx, dy, dz, _ = sheared_image(x[i, 0] - x[j, 0], x[i, 1] - x[j, 1],
                                          x[i, 2] - x[j, 2], L, delta)
            r2 = dx * dx + dy * dy + dz * dz
            if r2 >= rc2[ti, tj]:
                continue
            r = math.sqrt(r2)
            contact = radius[i] + radius[j]
            if contact > 0.0:
                closest[i] = min(closest[i], r / contact)
            u, du = pair_energy(kind, r, radius[i], radius[j], params[ti, tj])
            fx -= du * dx / r
            fy -= du * dy / r
            fz -= du * dz / r
            lever = dz if windows.shape[0] == 0 else window_length(x[i, 2], dz, windows,
                                                                   L[2])
            w -= 0.5 * du * dx * lever / r
            e += 0.5 * (u - shift[ti, tj])
            if with_tensor:
                c = -0.5 * du / r
                txx += c * dx * dx
                tyy += c * dy * dy
                tzz += c * dz * dz
                txy += c * dx * dy
                txz += c * dx * dz
                tyz += c * dy * dz
        if accumulate:
            forces[i, 0] += fx
            forces[i, 1] += fy
            forces[i, 2] += fz
            energy[i] += e
            virial[i] += w
            if with_tensor:
                tensor[i, 0] += txx
                tensor[i, 1] += tyy
                tensor[i, 2] += tzz
                tensor[i, 3] += txy
                tensor[i, 4] += txz
                tensor[i, 5] += tyz
        else:
            forces[i, 0] = fx
            forces[i, 1] = fy
            forces[i, 2] = fz
            energy[i] = e
            virial[i] = w
            if with_tensor:
                tensor[i, 0] = txx
                tensor[i, 1] = tyy
                tensor[i, 2] = tzz
                tensor[i, 3] = txy
                tensor[i, 4] = txz
                tensor[i, 5] = tyz
    if n == 0:
        return np.inf, -1
    i = int(np.argmin(closest))
    return closest[i], (i if closest[i] < np.inf else -1)


@njit(parallel=True, cache=True)
def typed_pair_forces(x, L, typeid, type_radius, start, segment, neigh, kind, params, rc2, shift,
                      forces, energy, virial, accumulate, tensor, half):
    """:func:`pair_forces` (plain periodic box, no windows) over a list whose rows are grouped
    by neighbour type (:class:`nanorheo.nlist.Multi`: the neighbours of type b of particle i
    from ``start[i] + segment[i, b]``), so each type pair's parameters are loaded once per
    group. Groups of a Lennard-Jones kind (LJ, or ``colloid`` between two point particles,
    epsilon = A/144) are evaluated branch-free: every listed pair is computed without a square
    root and its terms multiplied by 1 inside the cutoff, 0 outside; other forms skip pairs
    beyond the cutoff. Groups of type pairs with ``half[a, b]`` (kept once in the list) are
    left to :func:`half_pair_forces` and :func:`owner_colloid_pairs`. Equal to
    :func:`pair_forces` to rounding (tests check 1e-12); returns the same (smallest
    r / (a_i + a_j), its particle)."""
    n = x.shape[0]
    ntypes = type_radius.shape[0]
    closest = np.full(n, np.inf)
    with_tensor = tensor.shape[0] > 0
    hx, hy, hz = 0.5 * L[0], 0.5 * L[1], 0.5 * L[2]
    for i in prange(n):
        fx = 0.0
        fy = 0.0
        fz = 0.0
        e = 0.0
        w = 0.0
        txx = 0.0
        tyy = 0.0
        tzz = 0.0
        txy = 0.0
        txz = 0.0
        tyz = 0.0
        ti = typeid[i]
        ai = type_radius[ti]
        xi, yi, zi = x[i, 0], x[i, 1], x[i, 2]
        for b in range(ntypes):
            lo = start[i] + segment[i, b]
            hi = start[i] + segment[i, b + 1]
            cut2 = rc2[ti, b]
            if lo == hi or cut2 == 0.0 or half[ti, b]:
                continue
            p = params[ti, b]
            sh = shift[ti, b]
            ab = type_radius[b]
            if kind == KIND_LJ or (kind == KIND_COLLOID and ai == 0.0 and ab == 0.0):
                eps = p[0] if kind == KIND_LJ else p[0] / 144.0
                s2 = p[1] * p[1]
                for q in range(lo, hi):
                    j = neigh[q]
                    dx = nearest_image(xi - x[j, 0], L[0], hx)
                    dy = nearest_image(yi - x[j, 1], L[1], hy)
                    dz = nearest_image(zi - x[j, 2], L[2], hz)
                    r2 = dx * dx + dy * dy + dz * dz
                    inside = 1.0 if r2 < cut2 else 0.0
                    ir2 = 1.0 / r2
                    sr2 = s2 * ir2
                    sr6 = sr2 * sr2 * sr2
                    g = inside * 24.0 * eps * (2.0 * sr6 * sr6 - sr6) * ir2  # -dU/dr / r
                    fx += g * dx
                    fy += g * dy
                    fz += g * dz
                    w += 0.5 * g * dx * dz
                    e += inside * 0.5 * (4.0 * eps * (sr6 * sr6 - sr6) - sh)
                    if with_tensor:
                        c = 0.5 * g
                        txx += c * dx * dx
                        tyy += c * dy * dy
                        tzz += c * dz * dz
                        txy += c * dx * dy
                        txz += c * dx * dz
                        tyz += c * dy * dz
                continue
            contact = ai + ab
            for q in range(lo, hi):
                j = neigh[q]
                dx = nearest_image(xi - x[j, 0], L[0], hx)
                dy = nearest_image(yi - x[j, 1], L[1], hy)
                dz = nearest_image(zi - x[j, 2], L[2], hz)
                r2 = dx * dx + dy * dy + dz * dz
                if r2 >= cut2:
                    continue
                r = math.sqrt(r2)
                if contact > 0.0:
                    closest[i] = min(closest[i], r / contact)
                u, du = pair_energy(kind, r, ai, ab, p)
                g = -du / r
                fx += g * dx
                fy += g * dy
                fz += g * dz
                w += 0.5 * g * dx * dz
                e += 0.5 * (u - sh)
                if with_tensor:
                    c = 0.5 * g
                    txx += c * dx * dx
                    tyy += c * dy * dy
                    tzz += c * dz * dz
                    txy += c * dx * dy
                    txz += c * dx * dz
                    tyz += c * dy * dz
        if not accumulate:
            forces[i, 0] = 0.0
            forces[i, 1] = 0.0
            forces[i, 2] = 0.0
            energy[i] = 0.0
            virial[i] = 0.0
            if with_tensor:
                for c6 in range(6):
                    tensor[i, c6] = 0.0
        forces[i, 0] += fx
        forces[i, 1] += fy
        forces[i, 2] += fz
        energy[i] += e
        virial[i] += w
        if with_tensor:
            tensor[i, 0] += txx
            tensor[i, 1] += tyy
            tensor[i, 2] += tzz
            tensor[i, 3] += txy
            tensor[i, 4] += txz
            tensor[i, 5] += tyz
    if n == 0:
        return np.inf, -1
    i = int(np.argmin(closest))
    return closest[i], (i if closest[i] < np.inf else -1)


#: LLVM fast-math flags that let the row loops vectorise (reassociated sums, fused
#: multiply-adds, reciprocals) and keep IEEE NaN and inf, which the health checks read
VECTOR_MATH = {"reassoc", "contract", "arcp", "nsz"}


@njit(cache=True, inline="always")
def _image(d, length, half):
    """:func:`nearest_image` as selects (vectorisable)."""
    return d - length if d > half else (d + length if d < -half else d)


@njit(cache=True, inline="always")
def _pair_vector(xi, yi, zi, xt, j, L):
    """(dx, dy, dz, r^2) from particle j (positions by coordinate ``xt`` (3, N)) to (xi, yi,
    zi), nearest image, as selects (vectorisable)."""
    dx = _image(xi - xt[0, j], L[0], 0.5 * L[0])
    dy = _image(yi - xt[1, j], L[1], 0.5 * L[1])
    dz = _image(zi - xt[2, j], L[2], 0.5 * L[2])
    return dx, dy, dz, dx * dx + dy * dy + dz * dz


#: the pair kinds :func:`half_pair_forces` evaluates (Lennard-Jones between point particles)
#: and the kind :func:`owner_colloid_pairs` evaluates (a sphere with a point particle); a list
#: keeps the pairs of other kinds in both rows
NEWTON_KINDS = (KIND_LJ, KIND_COLLOID)
OWNER_KIND = KIND_COLLOID


@njit(parallel=True, cache=True, fastmath=VECTOR_MATH)
def half_pair_forces(xt, L, typeid, start, segment, neigh, kind, params, rc2, shift, forces,
                     energy, virial, tensor, slab_start, slab_members, width):
    """Add the Lennard-Jones pairs (a kind of :data:`NEWTON_KINDS`: LJ, or ``colloid``
    between point particles, epsilon = A/144) of the type kept once in the list (the slabs'
    members, each with the neighbours of its own type) with Newton's third law: each pair's
    force to both particles, its energy and virial (and tensor) to the row's particle i
    (their sums are what is read). ``xt`` (3, N): the wrapped positions by coordinate. A row
    is evaluated branch-free as :func:`typed_pair_forces` in a vectorised pass into buffers,
    then its reactions are subtracted from the neighbours in list order. The slabs
    (``slab_start``, ``slab_members``: each slab's particles in index order) touch only
    themselves and the next slab, so the even slabs run in parallel, then the odd ones; every
    particle's sum runs in an order fixed by the list, the same for any thread count.
    ``width``: the list's longest row (the buffers' length)."""
    slabs = slab_start.shape[0] - 1
    with_tensor = tensor.shape[0] > 0
    for colour in range(2):
        for k in prange(slabs // 2):
            s = 2 * k + colour
            gxb = np.empty(width)  # three buffers: more defeat the vectoriser's alias checks
            gyb = np.empty(width)
            gzb = np.empty(width)
            for idx in range(slab_start[s], slab_start[s + 1]):
                i = slab_members[idx]
                t_i = typeid[i]
                lo = start[i] + segment[i, t_i]
                n = segment[i, t_i + 1] - segment[i, t_i]
                cut2 = rc2[t_i, t_i]
                sh = shift[t_i, t_i]
                eps = params[t_i, t_i, 0] if kind == KIND_LJ else params[t_i, t_i, 0] / 144.0
                s2 = params[t_i, t_i, 1] * params[t_i, t_i, 1]
                e24 = 24.0 * eps
                e4 = 4.0 * eps
                xi, yi, zi = xt[0, i], xt[1, i], xt[2, i]
                fx = 0.0
                fy = 0.0
                fz = 0.0
                e = 0.0
                w = 0.0
                for t in range(n):  # (a row function or a branch to other forms: no vectors)
                    dx, dy, dz, r2 = _pair_vector(xi, yi, zi, xt, neigh[lo + t], L)
                    inside = 1.0 if r2 < cut2 else 0.0
                    ir2 = 1.0 / r2
                    sr2 = s2 * ir2
                    sr6 = sr2 * sr2 * sr2
                    g = inside * e24 * (2.0 * sr6 * sr6 - sr6) * ir2
                    e += inside * (e4 * (sr6 * sr6 - sr6) - sh)
                    gx, gy, gz = g * dx, g * dy, g * dz
                    gxb[t] = gx
                    gyb[t] = gy
                    gzb[t] = gz
                    fx += gx
                    fy += gy
                    fz += gz
                    w += gx * dz
                for t in range(n):  # the reactions, in list order
                    j = neigh[lo + t]
                    forces[j, 0] -= gxb[t]
                    forces[j, 1] -= gyb[t]
                    forces[j, 2] -= gzb[t]
                forces[i, 0] += fx
                forces[i, 1] += fy
                forces[i, 2] += fz
                energy[i] += e
                virial[i] += w
                if with_tensor:  # the pair vectors again: a fourth buffer costs more
                    tr = _row_tensor(xi, yi, zi, xt, L, neigh, lo, n, gxb, gyb, gzb, 0)
                    for c6 in range(6):
                        tensor[i, c6] += tr[c6]



@njit(cache=True, inline="always")
def _row_tensor(xi, yi, zi, xt, L, neigh, lo, n, gx, gy, gz, q0):
    """The virial tensor (xx, yy, zz, xy, xz, yz) of a row whose pair forces are
    ``g*[q0:q0 + n]`` for the neighbours ``neigh[lo:lo + n]`` (the pair vectors recomputed)."""
    txx = 0.0
    tyy = 0.0
    tzz = 0.0
    txy = 0.0
    txz = 0.0
    tyz = 0.0
    for t in range(n):
        dx, dy, dz, _ = _pair_vector(xi, yi, zi, xt, neigh[lo + t], L)
        txx += gx[q0 + t] * dx
        tyy += gy[q0 + t] * dy
        tzz += gz[q0 + t] * dz
        txy += gx[q0 + t] * dy
        txz += gx[q0 + t] * dz
        tyz += gy[q0 + t] * dz
    return txx, tyy, tzz, txy, txz, tyz


@njit(cache=True, inline="always")
def _owner_group(groups, g, typeid, start, segment, first):
    """(sphere i, point type b, i's type, first list entry, pairs, first buffer entry) of
    group g of :func:`owner_colloid_pairs`."""
    i, b = groups[g, 0], groups[g, 1]
    return (i, b, typeid[i], start[i] + segment[i, b], segment[i, b + 1] - segment[i, b],
            first[g])


@njit(parallel=True, cache=True, fastmath=VECTOR_MATH)
def owner_colloid_pairs(xt, L, typeid, type_radius, start, segment, neigh, params, rc2, shift,
                        groups, first, pair_fx, pair_fy, pair_fz, sums, with_tensor):
    """The pair forces of the sphere-point groups that the list keeps once in the spheres'
    rows (``groups`` (G, 2): the sphere i and the point type b of each, in row order; group
    g's pairs at ``first[g]:first[g + 1]`` of ``pair_f*``) for LAMMPS ``colloid`` between a
    sphere of radius a and an LJ particle (:func:`nanorheo.force.formulas.colloid_solvent_r2`:
    no square root), branch-free (the compiler leaves this loop scalar). ``sums`` (G, 12): each
    group's force (3), energy, xz virial, tensor (6, with ``with_tensor``) and smallest r^2
    within the cutoff, for :func:`owner_apply`."""
    for g in prange(groups.shape[0]):
        i, b, ti, lo, n, q0 = _owner_group(groups, g, typeid, start, segment, first)
        A, sigma, a = params[ti, b, 0], params[ti, b, 1], type_radius[ti]
        cut2 = rc2[ti, b]
        sh = shift[ti, b]
        xi, yi, zi = xt[0, i], xt[1, i], xt[2, i]
        fx = 0.0
        fy = 0.0
        fz = 0.0
        e = 0.0
        w = 0.0
        near = np.inf
        for t in range(n):
            dx, dy, dz, r2 = _pair_vector(xi, yi, zi, xt, neigh[lo + t], L)
            inside = 1.0 if r2 < cut2 else 0.0
            near = min(near, r2 if r2 < cut2 else np.inf)
            u, gr = formulas.colloid_solvent_r2(r2, A, sigma, a)
            e += inside * (u - sh)
            gx, gy, gz = inside * gr * dx, inside * gr * dy, inside * gr * dz
            pair_fx[q0 + t] = gx
            pair_fy[q0 + t] = gy
            pair_fz[q0 + t] = gz
            fx += gx
            fy += gy
            fz += gz
            w += gx * dz
        sums[g, 0] = fx
        sums[g, 1] = fy
        sums[g, 2] = fz
        sums[g, 3] = e
        sums[g, 4] = w
        sums[g, 11] = near
        if with_tensor:
            tr = _row_tensor(xi, yi, zi, xt, L, neigh, lo, n, pair_fx, pair_fy, pair_fz, q0)
            for c6 in range(6):
                sums[g, 5 + c6] = tr[c6]


@njit(cache=True)
def owner_apply(typeid, type_radius, start, segment, neigh, groups, first, pair_fx, pair_fy,
                pair_fz, sums, forces, energy, virial, tensor):
    """Apply the groups of :func:`owner_colloid_pairs`: each pair's force to both particles
    (Newton's third law), the group's energy, virial and tensor to its sphere, in group and
    list order (one thread: the same sums for any thread count). Returns (smallest r /
    (a_i + a_j), its sphere) as :func:`typed_pair_forces`."""
    with_tensor = tensor.shape[0] > 0
    closest, which = np.inf, -1
    for g in range(groups.shape[0]):
        i, b, ti, lo, n, q0 = _owner_group(groups, g, typeid, start, segment, first)
        for t in range(n):
            j = neigh[lo + t]
            forces[j, 0] -= pair_fx[q0 + t]
            forces[j, 1] -= pair_fy[q0 + t]
            forces[j, 2] -= pair_fz[q0 + t]
        forces[i, 0] += sums[g, 0]
        forces[i, 1] += sums[g, 1]
        forces[i, 2] += sums[g, 2]
        energy[i] += sums[g, 3]
        virial[i] += sums[g, 4]
        if with_tensor:
            for c6 in range(6):
                tensor[i, c6] += sums[g, 5 + c6]
        ratio = math.sqrt(sums[g, 11]) / (type_radius[ti] + type_radius[b])
        if ratio < closest:
            closest, which = ratio, i
    return closest, which
