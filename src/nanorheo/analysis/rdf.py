"""Radial distribution function g(r) of particles in a periodic box (freud)."""

from __future__ import annotations

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require


def rdf(frames: list[np.ndarray], box: Box, r_max: float, bins: int = 100
        ) -> tuple[np.ndarray, np.ndarray]:
    """g(r) averaged over frames of (N, 3) wrapped positions in ``box``.

    Uses freud.density.RDF (Ramasubramani et al., Comput. Phys. Commun. 254, 107275 (2020));
    returns the bin centres [length] and g(r).
    """
    import freud

    require(0 < r_max <= min(box.lengths) / 2, "r_max", r_max,
            f"must be in (0, {min(box.lengths) / 2}] (half the shortest box edge)")
    fbox = freud.box.Box(box.Lx, box.Ly, box.Lz)
    calc = freud.density.RDF(bins=bins, r_max=r_max)
    for x in frames:
        calc.compute((fbox, np.asarray(x) - 0.5 * box.lengths), reset=False)
    return np.asarray(calc.bin_centers), np.asarray(calc.rdf)


def rdf_frame(points: np.ndarray, box: Box, r_max: float, bins: int,
              query: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(bin centres, g(r)) of one frame of wrapped ``points``; with ``query`` the partial
    g(r) of ``points`` around the ``query`` points (freud ``query_points``; e.g. solvent
    around nanoparticles)."""
    import freud

    require(0 < r_max < min(box.lengths) / 2, "r_max", r_max,
            f"must be in (0, {min(box.lengths) / 2}) (half the shortest box edge)")
    fbox = freud.box.Box(box.Lx, box.Ly, box.Lz)
    calc = freud.density.RDF(bins=bins, r_max=r_max)
    half = 0.5 * box.lengths
    q = None if query is None else np.asarray(query, dtype=np.float64) - half
    calc.compute((fbox, np.asarray(points, dtype=np.float64) - half), query_points=q)
    return np.asarray(calc.bin_centers), np.asarray(calc.rdf, dtype=np.float64)


def first_peak(r: np.ndarray, g: np.ndarray) -> tuple[float, float]:
    """(position, height) of the highest point of g(r) (the first peak of a liquid's g),
    refined by the parabola through it and its two neighbours."""
    k = int(np.argmax(g))
    if 0 < k < len(g) - 1:
        a, b, c = g[k - 1], g[k], g[k + 1]
        curve = a - 2.0 * b + c
        if curve < 0:
            shift = 0.5 * (a - c) / curve
            dr = r[1] - r[0]
            return float(r[k] + shift * dr), float(b - 0.25 * (a - c) * shift)
    return float(r[k]), float(g[k])
