"""numba kernels of the SRD–colloid coupling: bounce-back of SRD particles off moving spheres.

After an SRD streaming step of length dt, a particle found inside a colloid is traced back to
its time of impact t* on the sphere (the colloid moving on a straight line from c0 over the
step with velocity vc), given a new velocity there, and streamed for the rest of the step
(Padding & Louis, PRE 74, 031402 (2006); Hecht et al., PRE 72, 011408 (2005)):

- slip: an elastic collision with the sphere; the normal velocity relative to the surface is
  reversed, v' = v - 2 mu/m ((v - v_s) . n) n, with v_s = vc + omega x (a n) the surface
  velocity and mu = m M / (m + M) the reduced mass (the colloid's recoil), so the collision
  conserves kinetic energy exactly (with mu = m, i.e. ignoring the recoil, every bounce would
  heat the system by 2 m^2 u_n^2 / M);
- no-slip (stochastic): v' = v_s + v_n n + v_t1 t1 + v_t2 t2, v_n from the flux-weighted
  (Rayleigh) distribution sqrt(-2 kT/m ln U), v_t Gaussian of variance kT/m;
- bounce-back (deterministic no-slip, as the walls): v' = 2 v_s - v.

The impulse m (v - v') goes to the colloid, with angular impulse d x m (v - v') (d the lever
from its centre). The events of each colloid are replayed in time order on its actual,
piecewise straight path (one thread per colloid), so every exchange happens at one point and
one time: total linear and angular momentum are conserved to rounding, and the result does not
depend on the thread count (events are ordered by time, then particle index).
"""

import math

import numpy as np
from numba import njit, prange

from nanorheo.core._kernels import min_image, sheared_image
from nanorheo.core.rng import normal, normal_pair, uniform
from nanorheo.srd._kernels import _minus_rotated, wrap_coordinate

RULE_SLIP = 0
RULE_NO_SLIP = 1
RULE_BOUNCE_BACK = 2
#: fixed chunks of the parallel hit compaction in :func:`group_events` (not the thread count)
_HIT_CHUNKS = 16


@njit(cache=True, inline="always")
def _offset(x, i, cx, cy, cz, L, delta):
    """Offset (ex, ey, ez) of particle i from the nearest image of the point (cx, cy, cz) and
    n, the number of boxes the particle lies above it (:func:`sheared_image`; ``delta`` = 0
    for a plain periodic box)."""
    return sheared_image(x[i, 0] - cx, x[i, 1] - cy, x[i, 2] - cz, L, delta)


@njit(cache=True, inline="always")
def _move(x, v, img, i, tx, ty, tz, L, delta, le_u):
    """Move particle i to the target (tx, ty, tz) given in its own frame (any periodic image
    of it near the particle), wrapping into [0, L) and counting crossings in ``img``; through
    the sheared z boundary of a Lees–Edwards box (``delta``, ``le_u`` = U; 0 without) it moves
    into the image frame: x - f delta, v_x - f U for f crossings upwards."""
    pz = x[i, 2] + min_image(tz - x[i, 2], L[2])
    f = math.floor(pz / L[2])
    x[i, 2] = pz - f * L[2]
    img[i, 2] += int(f)
    v[i, 0] -= f * le_u
    px = x[i, 0] + min_image(tx - f * delta - x[i, 0], L[0])
    g = math.floor(px / L[0])
    x[i, 0] = px - g * L[0]
    img[i, 0] += int(g)
    py = x[i, 1] + min_image(ty - x[i, 1], L[1])
    h = math.floor(py / L[1])
    x[i, 1] = py - h * L[1]
    img[i, 1] += int(h)


@njit(cache=True)
def tangent_basis(nx, ny, nz):
    """Two unit vectors t1, t2 completing the unit normal n to a right-handed basis."""
    if abs(nx) < 0.9:
        ex, ey, ez = 1.0, 0.0, 0.0
    else:
        ex, ey, ez = 0.0, 1.0, 0.0
    t1x = ny * ez - nz * ey
    t1y = nz * ex - nx * ez
    t1z = nx * ey - ny * ex
    s = 1.0 / math.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x *= s
    t1y *= s
    t1z *= s
    return t1x, t1y, t1z, ny * t1z - nz * t1y, nz * t1x - nx * t1z, nx * t1y - ny * t1x


@njit(cache=True)
def bounce_velocity(vx, vy, vz, nx, ny, nz, sx, sy, sz, rule, sigma, key, i, draw, recoil):
    """New velocity of a particle hitting a surface with unit normal n (outwards) moving with
    velocity s; ``sigma`` = sqrt(kT/m); random numbers (no-slip) from (key, i, draw...);
    ``recoil`` = mu/m = M/(m + M) for the elastic slip collision (1: an immovable wall)."""
    if rule == RULE_SLIP:
        wn = 2.0 * recoil * ((vx - sx) * nx + (vy - sy) * ny + (vz - sz) * nz)
        return vx - wn * nx, vy - wn * ny, vz - wn * nz
    if rule == RULE_BOUNCE_BACK:  # the velocity relative to the surface reversed
        return 2.0 * sx - vx, 2.0 * sy - vy, 2.0 * sz - vz
    # draws 4 draw (normal speed) and 4 draw + 2, + 3 (the tangential pair): disjoint per draw
    vn = sigma * math.sqrt(-2.0 * math.log(1.0 - uniform(key, i, 4 * draw)))
    g1, g2 = normal_pair(key, i, 2 * draw + 1)
    a1 = sigma * g1
    a2 = sigma * g2
    t1x, t1y, t1z, t2x, t2y, t2z = tangent_basis(nx, ny, nz)
    return (sx + vn * nx + a1 * t1x + a2 * t2x, sy + vn * ny + a1 * t1y + a2 * t2y,
            sz + vn * nz + a1 * t1z + a2 * t2z)


@njit(parallel=True, cache=True)
def colloid_map(c_end, radius, L, ncell, margin, delta):
    """For each cell of a grid of ``ncell`` cells per axis, the colloids whose sphere, grown by
    ``margin`` [length], reaches into it: cell c holds ``mlist[mstart[c]:mstart[c+1]]`` (CSR,
    increasing colloid index). A particle then checks only the colloids of its own cell; the
    map stays valid while no colloid has moved by more than ``margin``. The cells of each
    colloid are found in parallel, then counted and scattered in colloid order. Lees–Edwards
    (``delta`` the offset of the image above; 0 for a plain box): the part of a sphere beyond
    z = 0 (z = Lz) is mapped into the top (bottom) cells at x + delta (x - delta)."""
    nc = c_end.shape[0]
    ncells = ncell[0] * ncell[1] * ncell[2]
    h = L / ncell
    a_max = (radius.max() if nc else 0.0) + margin
    span = np.empty(3, dtype=np.int64)
    for d in range(3):
        span[d] = min(int(math.floor(2.0 * a_max / h[d])) + 2, ncell[d])
    buf = np.empty((nc, span[0] * span[1] * span[2]), dtype=np.int64)
    used = np.zeros(nc, dtype=np.int64)
    for j in prange(nc):
        a = radius[j] + margin
        lo = np.empty(3, dtype=np.int64)
        hi = np.empty(3, dtype=np.int64)
        p = np.empty(3)
        fz = math.floor(c_end[j, 2] / L[2])  # wrapped through the (sheared) z boundary
        p[0] = c_end[j, 0] - fz * delta
        p[1] = c_end[j, 1]
        p[2] = c_end[j, 2]
        for d in range(3):
            p[d] = p[d] - L[d] * math.floor(p[d] / L[d])
            lo[d] = int(math.floor((p[d] - a) / h[d]))
            hi[d] = int(math.floor((p[d] + a) / h[d]))
            hi[d] = min(hi[d], lo[d] + ncell[d] - 1)  # never the same cell twice
        k = 0
        for kz in range(lo[2], hi[2] + 1):
            bz = kz * h[2]
            dz = p[2] - min(max(p[2], bz), bz + h[2])
            # the sphere's image in layers folded through the z boundary
            px = p[0] + (delta if kz < 0 else (-delta if kz >= ncell[2] else 0.0))
            lo_x = int(math.floor((px - a) / h[0]))
            hi_x = min(int(math.floor((px + a) / h[0])), lo_x + ncell[0] - 1)
            for ky in range(lo[1], hi[1] + 1):
                by = ky * h[1]
                dy = p[1] - min(max(p[1], by), by + h[1])
                for kx in range(lo_x, hi_x + 1):
                    # squared distance from the centre to the cell box
                    bx = kx * h[0]
                    dx = px - min(max(px, bx), bx + h[0])
                    if dx * dx + dy * dy + dz * dz > a * a:
                        continue
                    buf[j, k] = ((kz % ncell[2]) * ncell[1] + ky % ncell[1]) * ncell[0] \
                        + kx % ncell[0]
                    k += 1
        used[j] = k
    counts = np.zeros(ncells + 1, dtype=np.int64)
    for j in range(nc):
        for q in range(used[j]):
            counts[buf[j, q] + 1] += 1
    for c in range(ncells):
        counts[c + 1] += counts[c]
    mlist = np.empty(counts[ncells], dtype=np.int64)
    fill = counts[:ncells].copy()
    for j in range(nc):
        for q in range(used[j]):
            c = buf[j, q]
            mlist[fill[c]] = j
            fill[c] += 1
    return counts, mlist


@njit(cache=True, inline="always")
def _particle_cell(x, i, inv_h, ncell):
    """Cell of particle i in the colloid map (cells 1/inv_h wide, ``ncell`` per axis)."""
    c0 = min(max(int(x[i, 0] * inv_h[0]), 0), ncell[0] - 1)
    c1 = min(max(int(x[i, 1] * inv_h[1]), 0), ncell[1] - 1)
    c2 = min(max(int(x[i, 2] * inv_h[2]), 0), ncell[2] - 1)
    return (c2 * ncell[1] + c1) * ncell[0] + c0


@njit(cache=True, inline="always")
def _entry_time(dx, dy, dz, ux, uy, uz, a, dt, lo):
    """Entry time t in [lo, dt] of a straight relative path that ends at d (inside the sphere
    of radius a: |d| < a) with relative velocity u: |d - u (dt - t)| = a."""
    uu = ux * ux + uy * uy + uz * uz
    if uu == 0.0:
        return lo
    b = dx * ux + dy * uy + dz * uz
    c = dx * dx + dy * dy + dz * dz - a * a
    tau = (b + math.sqrt(max(b * b - uu * c, 0.0))) / uu
    return min(max(dt - tau, lo), dt)


@njit(parallel=True, cache=True)
def find_hits(x, v, t_last, dt, L, c_end, vc, t_col, radius, cstart, corder, inv_h, ncell,
              candidates, hit_col, hit_t, margin, near, delta, le_u):
    """For every SRD particle ``candidates[k]`` inside a colloid at the end of the step, the
    colloid it entered first and when: hit_col[k] (-1: none), hit_t[k] (dt + 1: none);
    near[k] = True if the particle lies within a + ``margin`` of a colloid centre (inside or in
    a thin shell: the only particles a colloid moving by less than ``margin`` can engulf).

    The particle moved in a straight line since ``t_last[i]`` (its last bounce, 0 at first),
    colloid j in a straight line at vc[j]; both end positions are given. A particle that
    bounced already this step and moves outwards relative to the colloid is left to
    :func:`push_out`. Lees–Edwards (``delta``, ``le_u`` = U at the end of the step; 0 for a
    plain box): a colloid seen through the sheared boundary is its image, displaced by
    n delta along x and moving n U faster (:func:`_offset`).
    """
    for k in prange(candidates.shape[0]):
        i = candidates[k]
        cc = _particle_cell(x, i, inv_h, ncell)
        hit = -1
        best = dt + 1.0
        is_near = False
        for q in range(cstart[cc], cstart[cc + 1]):
            j = corder[q]
            a = radius[j]
            ex, ey, ez, n = _offset(x, i, c_end[j, 0], c_end[j, 1], c_end[j, 2], L, delta)
            r2 = ex * ex + ey * ey + ez * ez
            am = a + margin
            is_near |= r2 < am * am  # no branch: the usual case is a particle outside
            if r2 >= a * a:
                continue
            ux = v[i, 0] - vc[j, 0] - n * le_u
            uy = v[i, 1] - vc[j, 1]
            uz = v[i, 2] - vc[j, 2]
            if t_last[i] > 0.0 and ex * ux + ey * uy + ez * uz > 0.0:
                continue  # bounced already and on its way out: see push_out
            t = _entry_time(ex, ey, ez, ux, uy, uz, a, dt, t_last[i])
            if t < best:
                best = t
                hit = j
        hit_col[k] = hit
        hit_t[k] = best
        near[k] = is_near


@njit(parallel=True, cache=True)
def process_hits(x, v, img, t_last, dt, L, mass, c_end, vc, omega, t_col, radius, cmass,
                 inertia, ev_start, ev_particle, rule, sigma, key, draw, delta, le_u, virial):
    """Bounce the particles that hit each colloid, one colloid per thread, in time order.

    Colloid j's events are ``ev_particle[ev_start[j]:ev_start[j+1]]``, sorted by entry time.
    Each is replayed on the colloid's path: the colloid moves in straight segments anchored at
    its last impulse (position, time), each impulse changing its velocity; the entry time is
    solved again on the current segment and the segment re-anchored there (an event whose
    particle the moved colloid no longer contains is dropped). At the contact,
    with lever d = particle - colloid centre (|d| = a), the particle gets the new velocity
    (:func:`bounce_velocity`, surface velocity vc + omega x d); the colloid gets the impulse
    m (v - v') and the angular impulse d x m (v - v'); the particle then streams to the end of
    the step. Every exchange happens at one point and one time, so total linear and angular
    momentum are conserved to rounding (for pairs not straddling a periodic boundary). Updates
    c_end, vc, omega, t_col (colloids) and x, v, img, t_last (particles) in place; returns the
    number of bounces.

    Lees–Edwards (``delta``, ``le_u`` = U at the end of the step; 0 for a plain box): a
    particle n boxes above the colloid meets its image, n delta(t) further along x and n U
    faster, delta(t) = delta - U (dt - t); it leaves in its own frame (:func:`_move`).
    ``virial[j]`` += d_z m (v' - v)_x summed over colloid j's bounces [mass length^2/time]:
    the bounces' share of sum z dp_x, the collisional momentum flux Pi_xz times V dt.
    """
    nc = c_end.shape[0]
    done = np.zeros(nc, dtype=np.int64)
    for j in prange(nc):
        a = radius[j]
        V0, V1, V2 = vc[j, 0], vc[j, 1], vc[j, 2]
        W0, W1, W2 = omega[j, 0], omega[j, 1], omega[j, 2]
        ts = t_col[j]
        s0 = c_end[j, 0] - V0 * (dt - ts)
        s1 = c_end[j, 1] - V1 * (dt - ts)
        s2 = c_end[j, 2] - V2 * (dt - ts)
        vir = 0.0
        for e in range(ev_start[j], ev_start[j + 1]):
            i = ev_particle[e]
            ex, ey, ez, n = _offset(x, i, s0 + V0 * (dt - ts), s1 + V1 * (dt - ts),
                                    s2 + V2 * (dt - ts), L, delta)
            if ex * ex + ey * ey + ez * ez >= a * a:
                continue
            ux = v[i, 0] - V0 - n * le_u
            uy = v[i, 1] - V1
            uz = v[i, 2] - V2
            t = _entry_time(ex, ey, ez, ux, uy, uz, a, dt, t_last[i])
            rest = dt - t
            dx = ex - ux * rest  # lever arm at the contact
            dy = ey - uy * rest
            dz = ez - uz * rest
            r = math.sqrt(dx * dx + dy * dy + dz * dz)
            if r == 0.0:
                continue
            nx = dx / r
            ny = dy / r
            nz = dz / r
            wx, wy, wz = bounce_velocity(v[i, 0], v[i, 1], v[i, 2], nx, ny, nz,
                                         V0 + n * le_u + W1 * dz - W2 * dy,
                                         V1 + W2 * dx - W0 * dz,
                                         V2 + W0 * dy - W1 * dx, rule, sigma, key, i, draw,
                                         cmass[j] / (cmass[j] + mass))
            px = mass * (v[i, 0] - wx)
            py = mass * (v[i, 1] - wy)
            pz = mass * (v[i, 2] - wz)
            # the colloid: advance its segment to t, then the impulse
            s0 += V0 * (t - ts)
            s1 += V1 * (t - ts)
            s2 += V2 * (t - ts)
            ts = t
            V0 += px / cmass[j]
            V1 += py / cmass[j]
            V2 += pz / cmass[j]
            W0 += (dy * pz - dz * py) / inertia[j]
            W1 += (dz * px - dx * pz) / inertia[j]
            W2 += (dx * py - dy * px) / inertia[j]
            vir -= px * dz
            # the particle: from the contact point c(t) + d with v' to the end of the step
            v[i, 0] = wx
            v[i, 1] = wy
            v[i, 2] = wz
            _move(x, v, img, i, s0 + n * (delta - le_u * rest) + dx + wx * rest,
                  s1 + dy + wy * rest, s2 + dz + wz * rest, L, delta, le_u)
            t_last[i] = t
            done[j] += 1
        c_end[j, 0] = s0 + V0 * (dt - ts)
        c_end[j, 1] = s1 + V1 * (dt - ts)
        c_end[j, 2] = s2 + V2 * (dt - ts)
        vc[j, 0], vc[j, 1], vc[j, 2] = V0, V1, V2
        omega[j, 0], omega[j, 1], omega[j, 2] = W0, W1, W2
        t_col[j] = ts
        virial[j] += vir
    return done.sum()


@njit(parallel=True, cache=True)
def push_out(x, v, img, c_end, radius, L, cstart, corder, inv_h, ncell, candidates, delta,
             le_u):
    """Move the SRD particles ``candidates`` still inside a colloid radially onto its surface
    (the last resort for particles that cannot be bounced, e.g. between two nearly touching
    colloids); returns how many were moved. Momentum is unchanged; angular momentum changes
    slightly. Lees–Edwards images as in :func:`find_hits`."""
    n = candidates.shape[0]
    moved = np.zeros(n, dtype=np.int64)
    for k in prange(n):
        i = candidates[k]
        cc = _particle_cell(x, i, inv_h, ncell)
        for q in range(cstart[cc], cstart[cc + 1]):
            j = corder[q]
            a = radius[j]
            ex, ey, ez, n = _offset(x, i, c_end[j, 0], c_end[j, 1], c_end[j, 2], L, delta)
            r = math.sqrt(ex * ex + ey * ey + ez * ez)
            if r >= a or r == 0.0:
                continue
            f = a * (1.0 + 1e-12) / r
            _move(x, v, img, i, c_end[j, 0] + n * delta + f * ex, c_end[j, 1] + f * ey,
                  c_end[j, 2] + f * ez, L, delta, le_u)
            moved[k] = 1
            break
    return moved.sum()


@njit(parallel=True, cache=True)
def group_events(candidates, hit_col, hit_t, n_colloids):
    """Events (particles with hit_col >= 0) grouped by colloid and sorted by (time, index)
    within each: colloid j's particles are ``ev[ev_start[j]:ev_start[j+1]]``."""
    # a counting sort of the (sparse) hits by colloid over fixed chunks of the candidates:
    # per chunk and colloid counts, offsets in (colloid, chunk) order, then each chunk
    # scatters its hits, so each colloid's events stay in candidate order
    n = hit_col.shape[0]
    nch = _HIT_CHUNKS
    size = (n + nch - 1) // nch
    counts = np.zeros((nch, n_colloids), dtype=np.int64)
    for c in prange(nch):
        for k in range(c * size, min(n, (c + 1) * size)):
            j = hit_col[k]
            if j >= 0:
                counts[c, j] += 1
    ev_start = np.empty(n_colloids + 1, dtype=np.int64)
    offsets = np.empty((nch, n_colloids), dtype=np.int64)
    total = 0
    for j in range(n_colloids):
        ev_start[j] = total
        for c in range(nch):
            offsets[c, j] = total
            total += counts[c, j]
    ev_start[n_colloids] = total
    ev = np.empty(total, dtype=np.int64)
    times = np.empty(total)
    for c in prange(nch):
        fill = offsets[c]
        for k in range(c * size, min(n, (c + 1) * size)):
            j = hit_col[k]
            if j >= 0:
                ev[fill[j]] = candidates[k]
                times[fill[j]] = hit_t[k]
                fill[j] += 1
    for j in prange(n_colloids):
        # insertion sort by (time, particle index): groups are short
        for a in range(ev_start[j] + 1, ev_start[j + 1]):
            ta = times[a]
            ia = ev[a]
            b = a - 1
            while b >= ev_start[j] and (times[b] > ta or (times[b] == ta and ev[b] > ia)):
                times[b + 1] = times[b]
                ev[b + 1] = ev[b]
                b -= 1
            times[b + 1] = ta
            ev[b + 1] = ia
    return ev_start, ev


@njit(parallel=True, cache=True)
def virtual_cells(c_pos, vc, omega, radius, a0, shift, dims, density, kT_over_m, key,
                  samples, max_cells, delta, le_u):
    """Virtual particles filling the parts of collision cells covered by colloids.

    For colloid j (centre c_pos[j], wrapped), every cell of the grid shifted by ``shift``
    (cell k spans [k a0 + s, (k+1) a0 + s) per axis, ``dims`` cells per axis, periodic) that
    it covers is sampled on ``samples``^3 points: the covered fraction f and the centroid r of
    the covered part. n_v = M f rounded stochastically; their total momentum per unit mass is
    n_v (v_c + omega x (r - c)) plus Gaussian noise of variance n_v kT/m per component.
    Returns per colloid (max_cells slots): flat cell index (-1: unused), (P_v, n_v), the
    lever r - c of each cut cell and its frame n: the cell holds the colloid's image n boxes
    up along z. Lees–Edwards (``delta``, ``le_u`` = U at the collision; 0 for a plain box): the
    cells of the layers beyond z = 0 (z = Lz) are those of the top (bottom) of the box, where
    the colloid's image lies at x + delta (x - delta) and moves with v_x + U (v_x - U), as the
    particles of those cells (:func:`nanorheo.srd._kernels.le_bin_index`).
    """
    nc = c_pos.shape[0]
    cells = np.full((nc, max_cells), -1, dtype=np.int64)
    sums = np.zeros((nc, max_cells, 4))
    lever = np.zeros((nc, max_cells, 3))
    frame = np.zeros((nc, max_cells), dtype=np.int8)
    inv = 1.0 / samples
    for j in prange(nc):
        a = radius[j]
        # tables 0, 1, 2: the axes x, y, z; 3 and 4: x for the image frames n = +1 and -1
        cen = np.empty(5)
        sh = np.empty(5)
        for d in range(3):
            cen[d] = c_pos[j, d]
            sh[d] = shift[d]
        cen[3] = c_pos[j, 0] + delta
        cen[4] = c_pos[j, 0] - delta
        sh[3] = shift[0]
        sh[4] = shift[0]
        lo = np.empty(5, dtype=np.int64)
        hi = np.empty(5, dtype=np.int64)
        span = 0
        for d in range(5):
            lo[d] = int(math.floor((cen[d] - a - sh[d]) / a0))
            hi[d] = int(math.floor((cen[d] + a - sh[d]) / a0))
            span = max(span, hi[d] - lo[d] + 1)
        # per axis and cell layer: the squared distances from the centre to the nearest and
        # farthest face, the cell centre and the sample coordinates, all relative to the centre
        near_d = np.empty((5, span))
        far_d = np.empty((5, span))
        mid_d = np.empty((5, span))
        pts = np.empty((5, span, samples))
        for d in range(5):
            for k in range(lo[d], hi[d] + 1):
                b0 = k * a0 + sh[d] - cen[d]
                b1 = b0 + a0
                near_d[d, k - lo[d]] = max(b0, -b1, 0.0) ** 2
                far_d[d, k - lo[d]] = max(b0 * b0, b1 * b1)
                mid_d[d, k - lo[d]] = (k + 0.5) * a0 + sh[d] - cen[d]
                for q in range(samples):
                    pts[d, k - lo[d], q] = (k + (q + 0.5) * inv) * a0 + sh[d] - cen[d]
        aa = a * a
        slot = 0
        for kz in range(lo[2], hi[2] + 1):
            iz = kz - lo[2]
            img = 1 if kz < 0 else (-1 if kz >= dims[2] else 0)
            tx = 3 if img == 1 else (4 if img == -1 else 0)  # the x table of this layer
            for ky in range(lo[1], hi[1] + 1):
                iy = ky - lo[1]
                if near_d[1, iy] + near_d[2, iz] >= aa:
                    continue  # the whole row lies outside (adding the x term cannot help)
                for kx in range(lo[tx], hi[tx] + 1):
                    ix = kx - lo[tx]
                    # the cell box: skip it if it lies outside the sphere, take it whole if
                    # inside, sample it only if the surface cuts it
                    if near_d[tx, ix] + near_d[1, iy] + near_d[2, iz] >= aa:
                        continue
                    n_in = 0
                    sx = 0.0
                    sy = 0.0
                    sz = 0.0
                    if far_d[tx, ix] + far_d[1, iy] + far_d[2, iz] < aa:
                        n_in = samples * samples * samples  # inside: centroid at the centre
                        sx = n_in * mid_d[tx, ix]
                        sy = n_in * mid_d[1, iy]
                        sz = n_in * mid_d[2, iz]
                    for qz in range(samples if n_in == 0 else 0):
                        pz = pts[2, iz, qz]
                        for qy in range(samples):
                            py = pts[1, iy, qy]
                            for qx in range(samples):
                                px = pts[tx, ix, qx]
                                if px * px + py * py + pz * pz < aa:
                                    n_in += 1
                                    sx += px
                                    sy += py
                                    sz += pz
                    if n_in == 0 or slot >= max_cells:
                        continue
                    expected = density * n_in * inv * inv * inv
                    nv = int(expected)
                    if uniform(key, j, 4 * slot) < expected - nv:
                        nv += 1
                    if nv == 0:
                        continue
                    rx = sx / n_in
                    ry = sy / n_in
                    rz = sz / n_in
                    sd = math.sqrt(nv * kT_over_m)
                    n0, n1 = normal_pair(key, j, 2 * slot + 1)
                    n2 = normal(key, j, 2 * slot + 2 + 2 * max_cells)
                    flat = (((kz % dims[2]) * dims[1] + ky % dims[1]) * dims[0] + kx % dims[0])
                    cells[j, slot] = flat
                    sums[j, slot, 0] = nv * (vc[j, 0] + img * le_u + omega[j, 1] * rz
                                             - omega[j, 2] * ry) + sd * n0
                    sums[j, slot, 1] = nv * (vc[j, 1] + omega[j, 2] * rx - omega[j, 0] * rz) \
                        + sd * n1
                    sums[j, slot, 2] = nv * (vc[j, 2] + omega[j, 0] * ry - omega[j, 1] * rx) \
                        + sd * n2
                    sums[j, slot, 3] = nv
                    lever[j, slot, 0] = rx
                    lever[j, slot, 1] = ry
                    lever[j, slot, 2] = rz
                    frame[j, slot] = img
                    slot += 1
    return cells, sums, lever, frame


@njit(parallel=True, cache=True)
def compact_virtual(cells, sums, lever, frame):
    """The used slots of :func:`virtual_cells` in (colloid, slot) order: flat cells (K,),
    sums (K, 4), owning colloid (K,), lever (K, 3), frame (K,) and the offsets first (nc + 1):
    colloid j's slots are first[j] ... first[j + 1] - 1."""
    nc, ns = cells.shape
    first = np.zeros(nc + 1, dtype=np.int64)  # colloid j's slots go to first[j]...
    for j in prange(nc):
        m = 0
        for q in range(ns):
            if cells[j, q] >= 0:
                m += 1
        first[j + 1] = m
    for j in range(nc):
        first[j + 1] += first[j]
    k_all = first[nc]
    out_cells = np.empty(k_all, dtype=np.int64)
    out_sums = np.empty((k_all, 4))
    owner = np.empty(k_all, dtype=np.int64)
    out_lever = np.empty((k_all, 3))
    out_frame = np.empty(k_all, dtype=np.int8)
    for j in prange(nc):
        k = first[j]
        for q in range(ns):
            if cells[j, q] >= 0:
                out_cells[k] = cells[j, q]
                owner[k] = j
                for d in range(4):
                    out_sums[k, d] = sums[j, q, d]
                for d in range(3):
                    out_lever[k, d] = lever[j, q, d]
                out_frame[k] = frame[j, q]
                k += 1
    return out_cells, out_sums, owner, out_lever, out_frame, first


@njit(cache=True)
def take_virtual_impulse(velocities, omega, mass, inertia, owner, lever, dp):
    """Colloid owner[k] loses the momentum dp[k] (K, 3) that the real particles of its cut cell
    gained, and the angular momentum lever[k] x dp[k]; in slot order (deterministic)."""
    for k in range(owner.shape[0]):
        j = owner[k]
        px, py, pz = dp[k, 0], dp[k, 1], dp[k, 2]
        rx, ry, rz = lever[k, 0], lever[k, 1], lever[k, 2]
        velocities[j, 0] -= px / mass[j]
        velocities[j, 1] -= py / mass[j]
        velocities[j, 2] -= pz / mass[j]
        omega[j, 0] -= (ry * pz - rz * py) / inertia[j]
        omega[j, 1] -= (rz * px - rx * pz) / inertia[j]
        omega[j, 2] -= (rx * py - ry * px) / inertia[j]


#: random-number index of a virtual-particle cell: colloid j, cell q of its bounding box
VIRTUAL_CELL_BITS = 16


@njit(parallel=True, cache=True)
def virtual_particles(c_pos, vc, omega, radius, a0, shift, L, density, kT_over_m, key,
                      pos, vel, lever, used):
    """Point virtual particles inside the colloids, for the SRD+a collision (which needs their
    positions, not only their sums).

    Every cell of the grid shifted by ``shift`` that colloid j's bounding box touches gets
    floor(M) candidates (one more with probability frac(M)), uniform in the cell; those inside
    the sphere (centre c_pos[j], wrapped) are kept: a Poisson-like number M f of particles
    uniform in the covered part f of the cell. Each gets the colloid's velocity at its place,
    v_c + omega x d (d the lever from the centre), plus a Maxwell–Boltzmann velocity at kT/m.
    ``pos`` [length] (wrapped into the box), ``vel``, ``lever`` (nc, slots, 3); ``used[j]`` the
    count of colloid j (-1 where its slots would overflow: the caller sizes them).
    """
    nc, slots = pos.shape[0], pos.shape[1]
    m_int = int(math.floor(density))
    m_frac = density - m_int
    sd = math.sqrt(kT_over_m)
    for j in prange(nc):
        a = radius[j]
        lo = np.empty(3, dtype=np.int64)
        hi = np.empty(3, dtype=np.int64)
        for d in range(3):
            lo[d] = int(math.floor((c_pos[j, d] - a - shift[d]) / a0))
            hi[d] = int(math.floor((c_pos[j, d] + a - shift[d]) / a0))
        k = 0
        q = 0
        for kz in range(lo[2], hi[2] + 1):
            for ky in range(lo[1], hi[1] + 1):
                for kx in range(lo[0], hi[0] + 1):
                    idx = (j << VIRTUAL_CELL_BITS) + q
                    q += 1
                    n = m_int + (1 if uniform(key, idx, 0) < m_frac else 0)
                    for p in range(n):
                        dx = (kx + uniform(key, idx, 1 + 3 * p)) * a0 + shift[0] - c_pos[j, 0]
                        dy = (ky + uniform(key, idx, 2 + 3 * p)) * a0 + shift[1] - c_pos[j, 1]
                        dz = (kz + uniform(key, idx, 3 + 3 * p)) * a0 + shift[2] - c_pos[j, 2]
                        if dx * dx + dy * dy + dz * dz >= a * a:
                            continue
                        if k == slots:
                            k = -1
                            break
                        pos[j, k, 0] = wrap_coordinate(c_pos[j, 0] + dx, L[0])[0]
                        pos[j, k, 1] = wrap_coordinate(c_pos[j, 1] + dy, L[1])[0]
                        pos[j, k, 2] = wrap_coordinate(c_pos[j, 2] + dz, L[2])[0]
                        wx, wy, wz = omega[j, 0], omega[j, 1], omega[j, 2]
                        vel[j, k, 0] = vc[j, 0] + wy * dz - wz * dy + sd * normal(key, idx,
                                                                                 200 + 3 * p)
                        vel[j, k, 1] = vc[j, 1] + wz * dx - wx * dz + sd * normal(key, idx,
                                                                                 201 + 3 * p)
                        vel[j, k, 2] = vc[j, 2] + wx * dy - wy * dx + sd * normal(key, idx,
                                                                                 202 + 3 * p)
                        lever[j, k, 0] = dx
                        lever[j, k, 1] = dy
                        lever[j, k, 2] = dz
                        k += 1
                    if k < 0:
                        break
                if k < 0:
                    break
            if k < 0:
                break
        used[j] = k


@njit(parallel=True, cache=True)
def midpoint_virtual(data, counts, cells, sums, dp, first, lever, mass, inertia, held,
                     srd_mass):
    """Move the virtual particles of each colloid's cut cells to the colloid's midpoint
    velocity of the exchange, in place (implicit, trapezoidal coupling).

    After a collision the real particles of the cut cells gained ``dp`` (K, 3) [momentum / m]
    from virtual particles that moved with the colloid's velocity X = (V, Omega) at its start.
    The exchange is linear in X: the colloid gains dX = W (G X + h), W = diag(1/M, 1/I), with
    G = sum over its slots of m beta [[A, -A S], [S A, -S A S]], A = f R - 1 (the cell's
    record), S the cross-product matrix of the lever, beta = n_v (1 - n_v / n). Solving
    (1 - W G / 2) (X_m - X) = W dX / 2 gives the midpoint X_m = X + dX(X_m) / 2; the
    virtual momentum sums ``sums`` (K, 4) move to X_m, and the cut cells' records
    (``data`` t = u - f R u) follow the new cell means. The caller recomputes ``dp`` from them
    (momentum is conserved whatever X_m is). With the explicit exchange the colloid's velocity
    relaxes by a finite step each collision and its temperature rises as 1 / (1 - W G / 2);
    the midpoint rule keeps it at the bath's. ``first`` (nc + 1): colloid j's slots are
    first[j] ... first[j + 1] - 1; ``held`` colloids (velocity imposed) are infinitely heavy
    in translation. Cells shared by two colloids couple them; each is solved with the other
    at its start velocity."""
    nc = mass.shape[0]
    for j in prange(nc):
        g = np.zeros((6, 6))
        rhs = np.zeros(6)
        a = np.empty((3, 3))
        a_s = np.empty((3, 3))  # A S
        s_a = np.empty((3, 3))  # S A
        sas = np.empty((3, 3))  # S A S
        for k in range(first[j], first[j + 1]):
            c = cells[k]
            nv = sums[k, 3]
            beta = srd_mass * nv * (1.0 - nv / counts[c])
            for p in range(3):
                for q in range(3):
                    a[p, q] = data[c, 3 + 3 * p + q] - (1.0 if p == q else 0.0)
            rx, ry, rz = lever[k, 0], lever[k, 1], lever[k, 2]
            # S w = r x w: columns (0, rz, -ry), (-rz, 0, rx), (ry, -rx, 0)
            for p in range(3):
                a_s[p, 0] = a[p, 1] * rz - a[p, 2] * ry
                a_s[p, 1] = a[p, 2] * rx - a[p, 0] * rz
                a_s[p, 2] = a[p, 0] * ry - a[p, 1] * rx
            for q in range(3):
                s_a[0, q] = ry * a[2, q] - rz * a[1, q]
                s_a[1, q] = rz * a[0, q] - rx * a[2, q]
                s_a[2, q] = rx * a[1, q] - ry * a[0, q]
            for p in range(3):
                sas[p, 0] = s_a[p, 1] * rz - s_a[p, 2] * ry
                sas[p, 1] = s_a[p, 2] * rx - s_a[p, 0] * rz
                sas[p, 2] = s_a[p, 0] * ry - s_a[p, 1] * rx
            for p in range(3):
                for q in range(3):
                    g[p, q] += beta * a[p, q]
                    g[p, 3 + q] -= beta * a_s[p, q]
                    g[3 + p, q] += beta * s_a[p, q]
                    g[3 + p, 3 + q] -= beta * sas[p, q]
            px, py, pz = dp[k, 0], dp[k, 1], dp[k, 2]
            rhs[0] -= srd_mass * px
            rhs[1] -= srd_mass * py
            rhs[2] -= srd_mass * pz
            rhs[3] -= srd_mass * (ry * pz - rz * py)
            rhs[4] -= srd_mass * (rz * px - rx * pz)
            rhs[5] -= srd_mass * (rx * py - ry * px)
        if first[j + 1] == first[j]:
            continue
        w = np.empty(6)
        for p in range(3):
            w[p] = 0.0 if held[j] else 1.0 / mass[j]
            w[3 + p] = 1.0 / inertia[j]
        m = np.empty((6, 6))
        b = np.empty(6)
        for p in range(6):
            for q in range(6):
                m[p, q] = (1.0 if p == q else 0.0) - 0.5 * w[p] * g[p, q]
            b[p] = 0.5 * w[p] * rhs[p]
        x = np.linalg.solve(m, b)
        for k in range(first[j], first[j + 1]):
            rx, ry, rz = lever[k, 0], lever[k, 1], lever[k, 2]
            nv = sums[k, 3]
            # the shift of this slot's virtual momentum (kept in dp for its cell's record)
            dp[k, 0] = nv * (x[0] + x[4] * rz - x[5] * ry)
            dp[k, 1] = nv * (x[1] + x[5] * rx - x[3] * rz)
            dp[k, 2] = nv * (x[2] + x[3] * ry - x[4] * rx)
            for d in range(3):
                sums[k, d] += dp[k, d]
    # the cut cells' means follow, t += (1 - f R) dP / n (serial: a cell may be listed by two
    # colloids)
    for k in range(cells.shape[0]):
        c = cells[k]
        inv_n = 1.0 / counts[c]
        t0, t1, t2 = _minus_rotated(data, c, dp[k, 0] * inv_n, dp[k, 1] * inv_n,
                                    dp[k, 2] * inv_n)
        data[c, 0] += t0
        data[c, 1] += t1
        data[c, 2] += t2
