"""numba kernels of the stochastic integration methods: Langevin forces and the
Ornstein–Uhlenbeck velocity update, acting on the particles ``idx`` in place.

Random numbers are counter-based (:mod:`nanorheo.core.rng`) on (step, particle id, component),
so the result is bit-identical for any thread count, particle order and after a restart.
"""

import math

from numba import njit, prange

from nanorheo.core import rng


@njit(parallel=True, cache=True)
def langevin_forces(key, idx, ids, v, m, damp, kT, dt, out):
    """out[k] = -m v / damp + sqrt(24 kT m / (damp dt)) (u - 1/2) for particle ``idx[k]``, u
    uniform on [0, 1) per component: the drag and random force of LAMMPS ``fix langevin``
    (Schneider & Stoll, PRB 17, 1302 (1978)); the uniform deviate has the variance of
    2 kT m / (damp dt) per component. ``damp`` [time], ``kT`` [energy], ``dt`` [time]."""
    for k in prange(idx.shape[0]):
        i = idx[k]
        drag = m[k] / damp
        amp = math.sqrt(24.0 * kT * m[k] / (damp * dt))
        for c in range(3):
            out[k, c] = -drag * v[i, c] + amp * (rng.uniform(key, ids[i], c) - 0.5)


@njit(parallel=True, cache=True)
def ornstein_uhlenbeck(key, idx, ids, v, m, c1, kT):
    """v <- c1 v + sqrt((1 - c1^2) kT / m) xi for particle ``idx[k]`` (mass ``m[k]``), xi
    standard normal per component: the exact O step of BAOAB for friction gamma over a time h
    when c1 = exp(-gamma h)."""
    c2 = math.sqrt(1.0 - c1 * c1)
    for k in prange(idx.shape[0]):
        i = idx[k]
        s = c2 * math.sqrt(kT / m[k])
        for c in range(3):
            v[i, c] = c1 * v[i, c] + s * rng.normal(key, ids[i], c)


@njit(parallel=True, cache=True)
def kick_all(v, f, h, inv_m):
    """v += (h f) / m for every particle, in place (``inv_m`` (N,) = 1/m; the rounding of the
    numpy expression ``v += h * f * inv_m[:, None]``, without its temporaries)."""
    for i in prange(v.shape[0]):
        for d in range(3):
            v[i, d] += h * f[i, d] * inv_m[i]


@njit(parallel=True, cache=True)
def drift_all(x, v, h):
    """x += h v for every particle, in place."""
    for i in prange(x.shape[0]):
        for d in range(3):
            x[i, d] += h * v[i, d]
