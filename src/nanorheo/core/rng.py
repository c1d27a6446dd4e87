"""Counter-based random numbers for use inside numba kernels.

Every random number is a pure function of ``(seed, step, stream, index, draw)``: there is no
generator state, so a run is bit-identical for any thread count, any particle order within a
cell, and after a restart. The mixer is the splitmix64 finaliser (Steele, Lea & Flood, OOPSLA
2014, doi:10.1145/2660193.2660195), applied to a Weyl-sequence counter and a pre-mixed key.

Streams in use are listed here so that no two operations draw the same numbers.
"""

import math

import numpy as np
from numba import njit

STREAM_GRID_SHIFT = 1
STREAM_ROTATION = 2
STREAM_THERMOSTAT = 3
STREAM_WALL = 5
STREAM_COLLOID = 6
STREAM_VIRTUAL = 7
STREAM_LANGEVIN = 8

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_S32 = np.uint64(32)
_TWO_M53 = 1.0 / 9007199254740992.0


@njit(cache=True, inline="always")
def mix64(z):
    """splitmix64 finaliser: a bijective avalanche mix of a uint64."""
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    return z ^ (z >> _S31)


@njit(cache=True)
def make_key(seed, step, stream):
    """Key (uint64) for one (seed, step, stream); index and draw are added per number."""
    k = mix64(np.uint64(seed) * _GOLDEN + np.uint64(stream))
    return mix64(k ^ (np.uint64(step) * _M2 + _GOLDEN))


@njit(cache=True, inline="always")
def random_bits(key, index, draw):
    """64 random bits for (key, index, draw); ``draw`` < 2**32 numbers per index."""
    c = (np.uint64(index) << _S32) ^ np.uint64(draw)
    return mix64(key ^ mix64(c * _GOLDEN + _GOLDEN))


@njit(cache=True, inline="always")
def uniform(key, index, draw):
    """Uniform float64 on [0, 1) with 53 random bits."""
    return np.float64(random_bits(key, index, draw) >> _S11) * _TWO_M53


@njit(cache=True, inline="always")
def normal(key, index, draw):
    """Standard normal deviate (Box–Muller on draws ``2 draw`` and ``2 draw + 1``)."""
    u1 = 1.0 - uniform(key, index, 2 * draw)  # (0, 1]
    u2 = uniform(key, index, 2 * draw + 1)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@njit(cache=True, inline="always")
def normal_pair(key, index, draw):
    """Two independent standard normal deviates from one Box–Muller transform (the draws of
    :func:`normal` with the same ``draw``; the first equals it)."""
    u1 = 1.0 - uniform(key, index, 2 * draw)  # (0, 1]
    u2 = uniform(key, index, 2 * draw + 1)
    r = math.sqrt(-2.0 * math.log(u1))
    return r * math.cos(2.0 * math.pi * u2), r * math.sin(2.0 * math.pi * u2)


@njit(cache=True)
def _gamma_at_least_one(key, index, first_draw, shape):
    """Gamma(shape, 1) deviate for shape >= 1 (Marsaglia & Tsang, ACM TOMS 26, 363 (2000)).

    Uses draws ``first_draw, first_draw + 1, ...``: at most 64 tries, each two normals' worth.
    """
    d = shape - 1.0 / 3.0
    c = 1.0 / math.sqrt(9.0 * d)
    draw = first_draw
    for _ in range(64):
        x = normal(key, index, draw)
        u = uniform(key, index, 2 * draw + 1 + (1 << 30))
        draw += 1
        t = 1.0 + c * x
        if t <= 0.0:
            continue
        v = t * t * t
        if math.log(u + 1e-300) < 0.5 * x * x + d - d * v + d * math.log(v):
            return d * v
    return d  # practically unreachable (acceptance rate > 95 %)


@njit(cache=True)
def gamma(key, index, first_draw, shape):
    """Gamma(shape, 1) deviate for shape > 0 (Marsaglia & Tsang, ACM TOMS 26, 363 (2000));
    shape < 1 as Gamma(shape + 1) U^(1/shape), their section 6, with U from a draw of its own.

    Uses draws ``first_draw, first_draw + 1, ...`` (at most 64 tries, each two normals' worth)
    and, for shape < 1, the uniform draw 2^31 + ``first_draw``.
    """
    if shape < 1.0:
        u = 1.0 - uniform(key, index, (1 << 31) + first_draw)  # (0, 1]
        return _gamma_at_least_one(key, index, first_draw, shape + 1.0) * u ** (1.0 / shape)
    return _gamma_at_least_one(key, index, first_draw, shape)


@njit(cache=True)
def fill_uniform(seed, step, stream, out):
    """Fill a 1-D array with uniforms on [0, 1) (a helper for tests and set-up code)."""
    key = make_key(seed, step, stream)
    for i in range(out.shape[0]):
        out[i] = uniform(key, i, 0)


@njit(cache=True)
def fill_normal(seed, step, stream, out):
    """Fill a 1-D array with standard normal deviates."""
    key = make_key(seed, step, stream)
    for i in range(out.shape[0]):
        out[i] = normal(key, i, 0)


def key(seed: int, step: int, stream: int) -> np.uint64:
    """:func:`make_key` from Python, typed as uint64 for passing into kernels."""
    return np.uint64(make_key(seed, step, stream))
