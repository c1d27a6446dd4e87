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
