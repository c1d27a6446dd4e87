"""Slow, obvious numpy twins of the SRD and cell kernels, for the kernel tests.

Nothing here is fast or clever: every function is the textbook formula written with numpy, so a
kernel that disagrees with it is wrong (up to floating-point rounding).
"""

from __future__ import annotations

import numpy as np

from nanorheo.srd import _kernels


def bin_cells(x: np.ndarray, shift, a0: float, shape) -> np.ndarray:
    """Flat cell index (x fastest) of positions x in the grid displaced by ``shift``."""
    n = np.asarray(shape)
    k = np.floor((x - np.asarray(shift)) / a0).astype(np.int64) % n
    return (k[:, 2] * n[1] + k[:, 1]) * n[0] + k[:, 0]


def counting_sort(cell: np.ndarray, ncells: int) -> tuple[np.ndarray, np.ndarray]:
    """(order, start) of a stable sort of particle indices by cell."""
    order = np.argsort(cell, kind="stable")
    start = np.concatenate([[0], np.cumsum(np.bincount(cell, minlength=ncells))])
    return order, start


def stream(x: np.ndarray, v: np.ndarray, img: np.ndarray, dt: float, L: np.ndarray):
    """Ballistic step with periodic wrap: new (x, img)."""
    y = x + v * dt
    f = np.floor(y / L)
    return y - f * L, img + f.astype(img.dtype)


def cell_means(v: np.ndarray, cell: np.ndarray, ncells: int) -> tuple[np.ndarray, np.ndarray]:
    """(counts (ncells,), mean velocity (ncells, 3); 0 in empty cells)."""
    counts = np.bincount(cell, minlength=ncells)
    sums = np.zeros((ncells, 3))
    np.add.at(sums, cell, v)
    return counts, sums / np.maximum(counts, 1)[:, None]


def rotations(key, ncells: int, rule: int, alpha_deg: float) -> np.ndarray:
    """(ncells, 3, 3) rotation matrices of :func:`nanorheo.srd._kernels.rotation_matrix`."""
    a = np.radians(alpha_deg)
    ca, sa = (0.0, 1.0) if rule == _kernels.RULE_LAMMPS else (np.cos(a), np.sin(a))
    return np.array([np.reshape(_kernels.rotation_matrix(key, c, rule, ca, sa), (3, 3))
                     for c in range(ncells)])


def collide(v: np.ndarray, cell: np.ndarray, ncells: int, R: np.ndarray) -> np.ndarray:
    """SRD collision without thermostat: v_i <- u + R_c (v_i - u) in cells of >= 2 particles."""
    counts, u = cell_means(v, cell, ncells)
    w = v - u[cell]
    out = u[cell] + np.einsum("nij,nj->ni", R[cell], w)
    lone = counts[cell] < 2
    out[lone] = v[lone]
    return out


def cell_momentum_energy(v: np.ndarray, cell: np.ndarray, ncells: int):
    """Per-cell momentum (ncells, 3) and kinetic energy (ncells,) for unit masses."""
    p = np.zeros((ncells, 3))
    np.add.at(p, cell, v)
    e = np.zeros(ncells)
    np.add.at(e, cell, 0.5 * (v * v).sum(axis=1))
    return p, e


def relative_energy(v: np.ndarray, cell: np.ndarray, ncells: int) -> np.ndarray:
    """Per-cell kinetic energy relative to the cell mean, (1/2) sum |v - u|^2."""
    _, u = cell_means(v, cell, ncells)
    e = np.zeros(ncells)
    np.add.at(e, cell, 0.5 * ((v - u[cell]) ** 2).sum(axis=1))
    return e


def covered_cells(c: np.ndarray, a: float, a0: float, shift, samples: int) -> dict:
    """{(kx, ky, kz): (covered sample points, their centroid relative to c)} of the cells of
    the grid displaced by ``shift`` that a sphere (centre c, radius a) covers, from sampling
    every cell of its bounding box on ``samples``^3 points (unwrapped cell coordinates)."""
    shift = np.asarray(shift, dtype=np.float64)
    lo = np.floor((c - a - shift) / a0).astype(int)
    hi = np.floor((c + a - shift) / a0).astype(int)
    q = (np.arange(samples) + 0.5) / samples
    out = {}
    for kz in range(lo[2], hi[2] + 1):
        for ky in range(lo[1], hi[1] + 1):
            for kx in range(lo[0], hi[0] + 1):
                g = np.stack(np.meshgrid(q, q, q, indexing="ij"), -1).reshape(-1, 3)[:, ::-1]
                p = (np.array([kx, ky, kz]) + g) * a0 + shift - c
                inside = (p**2).sum(1) < a * a
                if inside.any():
                    out[(kx, ky, kz)] = (int(inside.sum()), p[inside].mean(0))
    return out


def sheared_separation(d: np.ndarray, L: np.ndarray, delta: float) -> np.ndarray:
    """Nearest-image separations (..., 3) in a Lees–Edwards box (image above displaced by
    ``delta`` along x), written out in numpy."""
    d = np.array(d, dtype=np.float64)
    n = np.floor(d[..., 2] / L[2] + 0.5)
    d[..., 2] -= n * L[2]
    d[..., 0] -= n * delta
    d[..., :2] -= L[:2] * np.floor(d[..., :2] / L[:2] + 0.5)
    return d


def covered_cells_sheared(c, a, a0, shift, samples, dims, L, delta) -> dict:
    """{flat cell: (covered sample points, their centroid relative to the covering image of
    the sphere)} for every cell k of the shifted grid (spanning [k a0 + s, (k+1) a0 + s) per
    axis, k = 0..dims-1, the cells of the box's own frame) in a Lees–Edwards box, sampling
    every cell on ``samples``^3 points."""
    q = (np.arange(samples) + 0.5) / samples
    g = np.stack(np.meshgrid(q, q, q, indexing="ij"), -1).reshape(-1, 3)[:, ::-1]
    k = np.stack(np.meshgrid(*[np.arange(n) for n in dims], indexing="ij"), -1).reshape(-1, 3)
    p = (k[:, None, :] + g[None]) * a0 + np.asarray(shift)  # (cells, points, 3)
    d = sheared_separation(p - np.asarray(c), np.asarray(L), delta)
    inside = (d**2).sum(-1) < a * a
    out = {}
    for m in np.flatnonzero(inside.any(1)):
        flat = (k[m, 2] * dims[1] + k[m, 1]) * dims[0] + k[m, 0]
        out[int(flat)] = (int(inside[m].sum()), d[m][inside[m]].mean(0))
    return out


def cell_coordinates(x: np.ndarray, shift, a0: float) -> np.ndarray:
    """Coordinates within the shifted cell, in [0, a0) per axis (periodic cells are whole)."""
    s = (x - np.asarray(shift)) / a0
    return (s - np.floor(s)) * a0


def collide_angular(x, v, cell, ncells, R, shift, a0) -> np.ndarray:
    """SRD+a without thermostat: v_i <- u + R (v_i - u) + Omega x (r_i - r_cm), Omega solving
    I Omega = L - L_R by least squares (the pseudo-inverse), in cells of >= 2 particles."""
    r = cell_coordinates(x, shift, a0)
    out = v.copy()
    for c in range(ncells):
        idx = np.flatnonzero(cell == c)
        if len(idx) < 2:
            continue
        d = r[idx] - r[idx].mean(axis=0)
        w = v[idx] - v[idx].mean(axis=0)
        rw = w @ R[c].T
        inertia = (d * d).sum() * np.eye(3) - d.T @ d
        dl = np.cross(d, w).sum(axis=0) - np.cross(d, rw).sum(axis=0)
        omega = np.linalg.pinv(inertia) @ dl
        out[idx] = v[idx].mean(axis=0) + rw + np.cross(omega, d)
    return out


def particle_summary(x, v, ids, L, nslabs):
    """The health pass over the particles, the obvious way (numpy, no NaN tricks)."""
    ok = np.isfinite(x).all(axis=1) & np.isfinite(v).all(axis=1)
    bad = int((~np.isfinite(x)).sum() + (~np.isfinite(v)).sum())
    first_bad = int(ids[~ok].min()) if (~ok).any() else -1
    xs, vs, idg = x[ok], v[ok], ids[ok]
    outside = ((xs < 0) | (xs > L)).any(axis=1)
    first_out = int(idg[outside].min()) if outside.any() else -1
    k = np.clip(np.floor(xs[:, 2] * nslabs / L[2]).astype(int), 0, nslabs - 1)
    means = np.zeros((nslabs, 3))
    relative, occupied = 0.0, 0
    for s in range(nslabs):
        sel = vs[k == s]
        if len(sel):
            occupied += 1
            means[s] = sel.mean(axis=0)
            relative += ((sel - means[s]) ** 2).sum()
    return (relative, 3 * (len(xs) - occupied), vs.sum(axis=0), (vs**2).sum(), bad, first_bad,
            int(outside.sum()), first_out, means)
