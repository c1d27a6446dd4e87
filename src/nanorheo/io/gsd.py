"""GSD trajectories (readable by the gsd package, OVITO, freud and HOOMD-blue)."""

from __future__ import annotations

import os
from pathlib import Path

import gsd.hoomd
import numpy as np

from nanorheo.operation import Operation

#: diameter [length] written for SRD particles (point particles; for display only)
SOLVENT_DIAMETER = 0.2


class GSDWriter(Operation):
    """Write a frame every ``period`` steps: positions (centred box, as GSD expects),
    velocities, images, masses, diameters (2 x radius; ``point_diameter`` for particles of
    radius 0) and types of the ``max_particles`` lowest ids (in id order), preceded by every
    colloid (type ``"colloid"``, diameter 2a) when the integrator has colloids of its own.

    On resume, frames after the checkpoint step are dropped first.
    """

    name = "trajectory"

    def __init__(self, path: str | Path, period: int, max_particles: int = 10000,
                 point_diameter: float = SOLVENT_DIAMETER):
        super().__init__(period)
        self.path, self.max_particles = Path(path), int(max_particles)
        self.point_diameter = float(point_diameter)
        self._file = None

    def attach(self, sim) -> None:
        if sim.timestep > 0 and self.path.exists():
            with gsd.hoomd.open(self.path, "r") as old:
                keep = [f for f in old if f.configuration.step <= sim.timestep]
            tmp = self.path.with_name(f".{self.path.name}.resume.tmp")
            with gsd.hoomd.open(tmp, "w") as new:  # then renamed over: a kill leaves one
                for frame in keep:                  # whole file
                    new.append(frame)
            os.replace(tmp, self.path)
            self._file = gsd.hoomd.open(self.path, "a")
        else:
            self._file = gsd.hoomd.open(self.path, "w")

    def act(self, sim, timestep: int) -> None:
        st = sim.state
        sel = np.flatnonzero(st.ids < self.max_particles)
        sel = sel[np.argsort(st.ids[sel])]
        L = st.box.lengths
        types = [s.name for s in st.species]
        typeid = st.typeid[sel].astype(np.uint32)
        mass = st.masses[sel]
        radius = st.radius[sel]
        diameter = np.where(radius > 0, 2.0 * radius, self.point_diameter)
        pos, vel, img = st.positions[sel], st.velocities[sel], st.images[sel]
        col = getattr(sim.operations.integrator, "colloids", None)
        if col is not None:  # colloids first, all of them, as type "colloid"
            wrapped = col.positions - L * np.floor(col.positions / L)
            n = len(col.radius)
            types.append("colloid")
            typeid = np.concatenate([np.full(n, len(types) - 1, np.uint32), typeid])
            mass = np.concatenate([col.masses, mass])
            diameter = np.concatenate([2.0 * col.radius, diameter])
            pos = np.concatenate([wrapped, pos])
            vel = np.concatenate([col.velocities, vel])
            img = np.concatenate([np.floor(col.positions / L).astype(img.dtype), img])
        frame = gsd.hoomd.Frame()
        frame.configuration.step = timestep
        frame.configuration.box = [st.box.Lx, st.box.Ly, st.box.Lz, 0, 0, 0]
        frame.particles.N = len(typeid)
        frame.particles.types = types
        frame.particles.typeid = typeid
        frame.particles.mass = mass.astype(np.float32)
        frame.particles.diameter = diameter.astype(np.float32)
        frame.particles.position = (pos - 0.5 * L).astype(np.float32)
        frame.particles.velocity = vel.astype(np.float32)
        frame.particles.image = img
        self._file.append(frame)
        self._file.flush()

    def finish(self, sim) -> None:
        if self._file is not None:
            self._file.flush()

    def close(self) -> None:
        if self._file is not None:
            self._file.close()
            self._file = None
