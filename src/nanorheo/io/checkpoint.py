"""Checkpoints: the whole simulation state in one .npz, written atomically.

A run restarted from a checkpoint continues bit-identically to an uninterrupted run: the state
arrays are saved in their current (sorted) order, the random numbers are counter-based on the
time step, and every operation saves its accumulators through ``state_dict()``.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from nanorheo.core.errors import ConfigError
from nanorheo.io.files import atomic_write_bytes
from nanorheo.operation import Operation

FORMAT = 1


def save(path: str | Path, sim, fingerprint: str = "") -> None:
    """Write the state of ``sim`` (arrays, timestep, operations) to ``path`` atomically."""
    st = sim.state
    arrays = {
        "format": np.array(FORMAT), "fingerprint": np.array(fingerprint),
        "timestep": np.array(sim.timestep), "seed": np.array(sim.seed),
        "wall_time": np.array(sim.wall_time),
        "positions": st.positions, "velocities": st.velocities, "images": st.images,
        "ids": st.ids, "typeid": st.typeid,
        "box_lengths": np.array([st.box.Lx, st.box.Ly, st.box.Lz]) if st.box is not None
        else np.zeros(0),
    }
    for name, op in sim.operations.named().items():
        for k, v in op.state_dict().items():
            arrays[f"op/{name}/{k}"] = np.asarray(v)
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    atomic_write_bytes(path, buf.getvalue())


def load(path: str | Path, sim, fingerprint: str = "") -> None:
    """Restore ``sim`` (already built with the same operations) from a checkpoint."""
    with np.load(path, allow_pickle=False) as data:
        if int(data["format"]) != FORMAT:
            raise ConfigError("checkpoint", str(path), f"format {int(data['format'])} != {FORMAT}")
        if fingerprint and str(data["fingerprint"]) != fingerprint:
            raise ConfigError("checkpoint", str(path),
                              "was written by a different configuration; use --fresh")
        st = sim.state
        for name in ("positions", "velocities", "images", "ids", "typeid"):
            setattr(st, name, np.ascontiguousarray(data[name]))
        if "box_lengths" in data.files and len(data["box_lengths"]) == 3:  # NPT moves them
            st.box.Lx, st.box.Ly, st.box.Lz = (float(v) for v in data["box_lengths"])
        sim.timestep = int(data["timestep"])
        sim.seed = int(data["seed"])
        sim.wall_time = float(data["wall_time"])
        ops = sim.operations.named()
        grouped: dict[str, dict] = {}
        for key in data.files:
            if key.startswith("op/"):
                _, name, field = key.split("/", 2)
                grouped.setdefault(name, {})[field] = data[key]
        for name, state in grouped.items():
            if name in ops:
                ops[name].load_state_dict(state)


class CheckpointWriter(Operation):
    """Write a checkpoint every ``period`` steps (add it to the writers only if period > 0)."""

    name = "checkpoint"

    def __init__(self, path: str | Path, period: int, fingerprint: str = ""):
        super().__init__(period)
        self.path, self.fingerprint = Path(path), fingerprint

    def act(self, sim, timestep: int) -> None:
        save(self.path, sim, self.fingerprint)
