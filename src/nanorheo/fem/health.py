"""The health checks of NS/DEM runs: the spheres' motion from each mobility solve.

Stokes' resistance matrix R, (F, T) = (F, T)_0 + R (U, Omega), is symmetric and negative
definite (Happel & Brenner, Low Reynolds Number Hydrodynamics, 1965, ch. 5): the Galerkin
forces of :mod:`nanorheo.fem.forces` keep both to solver precision, so a departure means a
broken solve or mesh. The spheres must not overlap and must stay inside the channel.
"""

from __future__ import annotations

import numpy as np

from nanorheo.health import Check, Finite, Gauge

#: ||R - R^T|| / ||R||: warn, stop
SYMMETRY_WARN, SYMMETRY_STOP = 1e-6, 1e-2


def dem_checks(radius: float, height: float) -> list[Check]:
    """Checks of a run whose state (the ``sim`` of the monitor) has ``centers`` (n, 3) and the
    last :class:`~nanorheo.fem.mobility.SphereMotion` as ``motion``; walls at z = 0, height."""

    def arrays(run):
        m = run.motion
        return {"centre of sphere": (run.centers, None), "velocity of sphere": (m.velocity, None),
                "angular velocity of sphere": (m.angular_velocity, None),
                "force on sphere": (m.force_fixed, None),
                "resistance matrix row": (m.resistance, None)}

    def symmetry(run):
        r = run.motion.resistance
        asym = float(np.linalg.norm(r - r.T) / np.linalg.norm(r))
        return asym, f"{asym:.3g}"

    def definite(run):
        r = run.motion.resistance
        eig = np.linalg.eigvalsh(-0.5 * (r + r.T))
        bad = max(0.0, -float(eig.min()) / float(eig.max()))
        return bad, f"eigenvalues of -R in [{eig.min():.4g}, {eig.max():.4g}]"

    def overlap(run):
        x = run.centers
        d = np.linalg.norm(x[:, None] - x[None, :], axis=-1) + np.eye(len(x)) * 1e300
        i, j = np.unravel_index(np.argmin(d), d.shape)
        depth = max(0.0, 1.0 - float(d[i, j]) / (2 * radius)) if len(x) > 1 else 0.0
        return depth, f"spheres {min(i, j)} and {max(i, j)} at centre distance {d[i, j]:.6g}"

    def outside(run):
        z = run.centers[:, 2]
        out = (z < radius) | (z > height - radius)
        return float(out.sum()), (f"sphere {int(np.flatnonzero(out)[0])} at z = "
                                  f"{z[out][0]:.6g}" if out.any() else "none")

    return [Finite(arrays),
            Gauge("resistance-symmetry", "||R - R^T|| / ||R|| of the resistance matrix",
                  symmetry, SYMMETRY_WARN, SYMMETRY_STOP),
            Gauge("resistance-definite", "-lambda_min / lambda_max of -(R + R^T)/2 (must be "
                  "positive definite)", definite, 0.0, 0.0),
            Gauge("sphere-overlap", "1 - closest centre distance / 2a", overlap, 0.0, 0.0),
            Gauge("sphere-outside", "spheres through a wall (count)", outside, 0.0, 0.0)]
