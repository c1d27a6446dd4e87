"""GSD trajectories (readable by the gsd package, OVITO, freud and HOOMD-blue)."""

from __future__ import annotations

from pathlib import Path

import gsd.hoomd
import numpy as np

from nanorheo.operation import Operation


class GSDWriter(Operation):
    """Write a frame every ``period`` steps: positions (centred box, as GSD expects),
    velocities, images and types of the ``max_particles`` lowest ids (in id order).

    On resume, frames after the checkpoint step are dropped first.
    """

    name = "trajectory"

    def __init__(self, path: str | Path, period: int, max_particles: int = 10000):
        super().__init__(period)
        self.path, self.max_particles = Path(path), int(max_particles)
        self._file = None

    def attach(self, sim) -> None:
        if sim.timestep > 0 and self.path.exists():
            with gsd.hoomd.open(self.path, "r") as old:
                keep = [f for f in old if f.configuration.step <= sim.timestep]
            with gsd.hoomd.open(self.path, "w") as new:
                for frame in keep:
                    new.append(frame)
            self._file = gsd.hoomd.open(self.path, "a")
        else:
            self._file = gsd.hoomd.open(self.path, "w")

    def act(self, sim, timestep: int) -> None:
        st = sim.state
        sel = np.flatnonzero(st.ids < self.max_particles)
        sel = sel[np.argsort(st.ids[sel])]
        frame = gsd.hoomd.Frame()
        frame.configuration.step = timestep
        frame.configuration.box = [st.box.Lx, st.box.Ly, st.box.Lz, 0, 0, 0]
        frame.particles.N = len(sel)
        frame.particles.types = [s.name for s in st.species]
        frame.particles.typeid = st.typeid[sel].astype(np.uint32)
        frame.particles.mass = st.masses[sel].astype(np.float32)
        frame.particles.position = (st.positions[sel] - 0.5 * st.box.lengths).astype(np.float32)
        frame.particles.velocity = st.velocities[sel].astype(np.float32)
        frame.particles.image = st.images[sel]
        self._file.append(frame)
        self._file.flush()

    def finish(self, sim) -> None:
        if self._file is not None:
            self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
