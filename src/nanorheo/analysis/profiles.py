"""Velocity profiles across slabs, accumulated in blocks."""

from __future__ import annotations

import numpy as np

from nanorheo.analysis import _kernels
from nanorheo.core.errors import require
from nanorheo.operation import Operation

PROFILE_CHUNKS = 64


class SlabProfile(Operation):
    """Mean of ``v[flow]`` in ``slabs`` slabs along ``grad``, one profile per block of steps.

    Sampling starts after step ``start``; each block spans ``block_steps`` steps and is closed
    into ``self.blocks`` (n_blocks, slabs) [velocity]. ``on_block`` callbacks get the step.
    """

    name = "profile"

    def __init__(self, slabs: int, period: int, start: int, block_steps: int,
                 flow: int = 0, grad: int = 2):
        require(int(block_steps) >= int(period), "run.block_steps", block_steps,
                f"must be >= the sampling period {period}")
        super().__init__(int(period))
        self.slabs, self.start, self.block_steps = int(slabs), int(start), int(block_steps)
        self.flow, self.grad = flow, grad
        self.blocks: list[np.ndarray] = []
        self.block_counts: list[np.ndarray] = []
        self._sums = np.zeros(self.slabs)
        self._counts = np.zeros(self.slabs, dtype=np.int64)
        self.on_block = []

    def attach(self, sim) -> None:
        self._length = sim.state.box.lengths[self.grad]

    def act(self, sim, timestep: int) -> None:
        if timestep <= self.start:
            return
        st = sim.state
        _kernels.slab_sums(st.positions, st.velocities, self.flow, self.grad, self._length,
                           self.slabs, PROFILE_CHUNKS, self._sums, self._counts)
        if (timestep - self.start) % self.block_steps == 0:
            self.blocks.append(self._sums / np.maximum(self._counts, 1))
            self.block_counts.append(self._counts.copy())
            self._sums[:] = 0.0
            self._counts[:] = 0
            for callback in self.on_block:
                callback(timestep)

    @property
    def centers(self) -> np.ndarray:
        """Slab centres along the gradient axis [length]."""
        return (np.arange(self.slabs) + 0.5) * self._length / self.slabs

    def mean_profile(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean profile over blocks and its standard error (slabs,)."""
        b = np.array(self.blocks)
        if len(b) < 2:
            return (b.mean(axis=0) if len(b) else np.full(self.slabs, np.nan),
                    np.full(self.slabs, np.nan))
        return b.mean(axis=0), b.std(axis=0, ddof=1) / np.sqrt(len(b))

    def state_dict(self) -> dict:
        return {"blocks": np.array(self.blocks).reshape(-1, self.slabs),
                "block_counts": np.array(self.block_counts).reshape(-1, self.slabs),
                "sums": self._sums.copy(), "counts": self._counts.copy()}

    def load_state_dict(self, state: dict) -> None:
        self.blocks = [np.array(b) for b in state["blocks"]]
        self.block_counts = [np.array(b) for b in state["block_counts"]]
        self._sums[:] = state["sums"]
        self._counts[:] = state["counts"]
