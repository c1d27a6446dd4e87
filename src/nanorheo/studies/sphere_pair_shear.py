"""Two force- and torque-free spheres passing each other in simple shear (Couette flow between
moving walls), re-meshed at every step: the NS/DEM coupling at Re = 0 with the mobility of
:mod:`nanorheo.fem.mobility`.

Stokes flow is reversible, so an open trajectory of the pair is fore–aft symmetric: the
gradient-direction offset after the spheres have passed equals the one before (Batchelor &
Green, J. Fluid Mech. 56, 375 (1972)). Between walls close enough, pairs at small offsets
swap instead (they turn back, each taking the other's streamline: Zurita-Gotor, Bławzdziewicz
& Wajnryb, J. Fluid Mech. 592, 447 (2007)); then the final offset is minus the initial one.
The positions advance by the second-order Adams–Bashforth rule with variable steps (one
mobility solve per step; the first step by the midpoint rule; near contact the step shrinks so
the relative displacement stays below a fraction of the gap), and a new mesh is built around
the spheres' new positions each time.
Units: sphere radius a, shear rate gamma = 1, mu = 1.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from nanorheo.analysis.plots import save_figure
from nanorheo.core.errors import require
from nanorheo.fem.health import dem_checks
from nanorheo.fem.mesh import channel
from nanorheo.fem.mobility import free_sphere_motion
from nanorheo.health import HealthMonitor
from nanorheo.io.files import atomic_write_json
from nanorheo.io.table import write_table

#: largest relative displacement per step as a fraction of the surface gap, and the smallest
#: step as a fraction of ``dt``
GAP_FRACTION = 0.3
MIN_DT_FRACTION = 0.05


def pair_positions(separation: float, offset: float, box) -> np.ndarray:
    """Centres (2, 3) with x-separation ``separation`` (sphere 1 minus sphere 0) and
    z-offset ``offset`` symmetric about the box centre: sphere 0 below (moves towards -x),
    sphere 1 above (towards +x) for a positive shear rate."""
    length, width, height = box
    return np.array([[length / 2 - separation / 2, width / 2, height / 2 - offset / 2],
                     [length / 2 + separation / 2, width / 2, height / 2 + offset / 2]])


class PairInShear:
    """The pair's state and one mobility evaluation per call of :meth:`velocities`."""

    def __init__(self, centers, *, radius: float = 1.0, box=(16.0, 8.0, 8.0),
                 shear_rate: float = 1.0, maxh: float = 1.2, sphere_maxh: float = 0.3,
                 threads: int | None = None):
        require(shear_rate != 0 and math.isfinite(shear_rate), "shear_rate", shear_rate,
                "must be a non-zero number")
        self.health = HealthMonitor(dem_checks(float(radius), float(box[2])), period=1)
        self.centers = np.asarray(centers, dtype=float).copy()
        self.radius, self.box, self.shear_rate = float(radius), tuple(box), float(shear_rate)
        self.maxh, self.sphere_maxh, self.threads = maxh, sphere_maxh, threads
        self.solves = 0
        #: the last solve's SphereMotion and the centres it was solved at (for the health
        #: checks, which read ``centers``, ``motion``, ``timestep`` and ``wall_time``)
        self.motion = None
        self.timestep = 0
        self.wall_time = 0.0

    def velocities(self, centers) -> tuple[np.ndarray, np.ndarray, int]:
        """(U, Omega, unknowns) of free spheres at ``centers``, on a mesh built for them."""
        length, width, height = self.box
        domain = channel(length, width, height, maxh=self.maxh, centers=centers,
                         radius=self.radius, sphere_maxh=self.sphere_maxh)
        wall = 0.5 * self.shear_rate * height
        motion = free_sphere_motion(domain, threads=self.threads,
                                    boundary_velocity={"bottom": (-wall, 0.0, 0.0),
                                                       "top": (wall, 0.0, 0.0)})
        self.solves += 1
        self.centers, self.motion, self.timestep = np.array(centers, float), motion, self.solves
        self.wall_time += motion.info["wall_s"]
        self.health.act(self, self.timestep)
        return motion.velocity, motion.angular_velocity, motion.info["unknowns"]


def pair_in_shear(*, separation: float = 6.0, offset: float = 2.0, radius: float = 1.0,
                  box=(16.0, 8.0, 10.0), dt: float = 0.5, maxh: float = 1.2,
                  sphere_maxh: float = 0.3, max_steps: int = 200, threads: int | None = None,
                  out: str | Path | None = None, echo=None) -> dict:
    """Follow the pair from x-separation -``separation`` (sphere 1 minus 0) at gradient offset
    ``offset`` until |x-separation| is ``separation`` again (passed: +, swapped: -); returns the
    trajectory and the offset after against the one before."""
    require(separation > 2 * radius, "separation", separation,
            f"must exceed the contact distance 2 radius = {2 * radius:g}")
    require(0 < offset < box[2] - 4 * radius, "offset", offset,
            f"must lie in (0, {box[2] - 4 * radius:g}) (spheres clear of the walls)")
    require(dt > 0 and math.isfinite(dt), "dt", dt, "must be positive")
    t0 = time.perf_counter()
    pair = PairInShear(pair_positions(-separation, offset, box), radius=radius, box=box,
                       maxh=maxh, sphere_maxh=sphere_maxh, threads=threads)
    x = pair.centers
    rows = []

    def record(t, x, u, w, unknowns):
        d = x[1] - x[0]
        rows.append({"t": t, "dx": d[0], "dy": d[1], "dz": d[2],
                     "distance": float(np.linalg.norm(d)),
                     "u0_x": u[0, 0], "u1_x": u[1, 0], "w0_y": w[0, 1], "w1_y": w[1, 1],
                     "unknowns": unknowns})
        if echo is not None:
            echo(f"t = {t:6.2f}  dx = {d[0]:+7.3f}  dz = {d[2]:.4f}  r = {rows[-1]['distance']:.4f}"
                 f"  Omega_y = {w[0, 1]:.4f}, {w[1, 1]:.4f}  ({unknowns} unknowns)")

    def step_size(x, u):
        """dt, or less near contact: the relative displacement stays below GAP_FRACTION of
        the surface gap (the trajectory bends on the scale of the gap there)."""
        d = x[1] - x[0]
        gap = float(np.linalg.norm(d)) - 2 * radius
        speed = float(np.linalg.norm(u[1] - u[0]))
        return min(dt, max(GAP_FRACTION * gap / max(speed, 1e-12), MIN_DT_FRACTION * dt))

    u, w, nu = pair.velocities(x)
    record(0.0, x, u, w, nu)
    # first step: midpoint rule; then variable-step Adams–Bashforth 2 (one solve per step)
    h_prev = step_size(x, u)
    um, _, _ = pair.velocities(x + 0.5 * h_prev * u)
    x = x + h_prev * um
    u_prev = u
    t = h_prev
    for _ in range(max_steps):
        u, w, nu = pair.velocities(x)
        record(t, x, u, w, nu)
        if abs(rows[-1]["dx"]) >= separation:  # passed (dx > 0) or swapped back (dx < 0)
            break
        h = step_size(x, u)
        ratio = h / h_prev
        x = x + h * ((1 + 0.5 * ratio) * u - 0.5 * ratio * u_prev)
        u_prev, h_prev = u, h
        t += h
    else:
        require(False, "max_steps", max_steps, "must let the spheres pass each other")
    a, b = rows[-2], rows[-1]
    passed = b["dx"] > 0
    end = separation if passed else -separation
    frac = (end - a["dx"]) / (b["dx"] - a["dx"])
    dz_after = a["dz"] + frac * (b["dz"] - a["dz"])
    result = {"separation": separation, "offset_before": offset, "offset_after": dz_after,
              "kind": "passing" if passed else "swapping",
              "reversibility_error": abs(dz_after) / offset - 1.0,
              "min_distance": min(r["distance"] for r in rows), "dt": dt, "box": list(box),
              "radius": radius, "maxh": maxh, "sphere_maxh": sphere_maxh,
              "solves": pair.solves, "trajectory": rows, "wall_s": time.perf_counter() - t0,
              "health": pair.health.report(pair)}
    if out is not None:
        _write(Path(out), result)
    return result


def _write(out: Path, result: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out.mkdir(parents=True, exist_ok=True)
    rows = result["trajectory"]
    cols = {k: np.array([r[k] for r in rows], dtype=float) for k in rows[0]}
    write_table(out / "pair_trajectory.csv", cols)
    fig, ax = plt.subplots(figsize=(6, 3.2), dpi=120)
    a = result["radius"]
    ax.plot(cols["dx"] / a, cols["dz"] / a, "o-", ms=3, color="k", label="nanorheo (re-meshed)")
    ax.plot(-cols["dx"] / a, cols["dz"] / a, "--", color="C1", label="mirror image x -> -x")
    ax.set_xlabel("x-separation / a")
    ax.set_ylabel("z-separation / a")
    ax.legend(frameon=False, fontsize=8)
    fig.tight_layout()
    save_figure(fig, out / "pair_trajectory.png")
    plt.close(fig)
    atomic_write_json(out / "pair_trajectory.json", result)
