"""Simulation: a State, a seed and the Operations that act on it, advanced by ``run``."""

from __future__ import annotations

import sys
import time
import warnings

import numba

from nanorheo.core.errors import require
from nanorheo.core.state import State
from nanorheo.operation import Operations


def set_threads(threads: int | None) -> int:
    """Set the numba thread count (None: leave as is); returns the count in force."""
    if threads is not None:
        require(1 <= int(threads) <= numba.config.NUMBA_NUM_THREADS, "threads", threads,
                f"must be in 1..{numba.config.NUMBA_NUM_THREADS}")
        numba.set_num_threads(int(threads))
    return numba.get_num_threads()


class Simulation:
    """Advance ``state`` with ``operations``; all randomness derives from ``seed``.

    Examples
    --------
    >>> sim = Simulation(state, seed=1)                       # doctest: +SKIP
    >>> sim.operations.integrator = SRDIntegrator(dt=0.1)     # doctest: +SKIP
    >>> sim.run(1000)                                         # doctest: +SKIP
    """

    def __init__(self, state: State, seed: int | None = None, threads: int | None = None):
        if seed is None:
            warnings.warn("no seed given: using seed=0; pass seed= for an independent run",
                          stacklevel=2)
            seed = 0
        require(0 <= int(seed) < 2**63, "seed", seed, "must be an integer in 0..2**63-1")
        self.state = state
        self.seed = int(seed)
        self.timestep = 0
        self.threads = set_threads(threads)
        self.operations = Operations()
        self._wall_before = 0.0  # wall time of finished run() calls [s]
        self._run_started: float | None = None
        self._attached: set[int] = set()
        self._bar: _ProgressBar | None = None

    def notify(self, line: str) -> None:
        """Show a one-line message (a health warning) above the progress bar, or on stderr."""
        if self._bar is not None:
            self._bar.note(line)
        else:
            print(line, file=sys.stderr, flush=True)

    @property
    def wall_time(self) -> float:
        """Wall-clock seconds spent in :meth:`run` so far, the current call included."""
        if self._run_started is None:
            return self._wall_before
        return self._wall_before + time.perf_counter() - self._run_started

    @wall_time.setter
    def wall_time(self, seconds: float) -> None:
        self._wall_before = float(seconds)

    @property
    def time(self) -> float:
        """Simulated time [time units] = timestep * dt."""
        return self.timestep * self.operations.integrator.dt

    def _attach(self) -> None:
        require(self.operations.integrator is not None, "operations.integrator", None,
                "an integrator must be set before run()")
        for op in [self.operations.integrator, *self.operations.all()]:
            if id(op) not in self._attached:
                op.attach(self)
                self._attached.add(id(op))

    def run(self, steps: int, progress: bool | None = None, description: str = "running") -> None:
        """Advance ``steps`` time steps.

        ``progress``: show a progress bar (default: only when stderr is a terminal). On
        KeyboardInterrupt the writers are flushed before the exception propagates, so nothing
        written so far is lost.
        """
        require(int(steps) >= 0, "steps", steps, "must be >= 0")
        self._attach()
        if progress is None:
            progress = sys.stderr.isatty()
        ops = self.operations
        bar = self._bar = (_ProgressBar(int(steps), description) if progress and steps > 0
                           else None)
        t0 = self._run_started = time.perf_counter()
        try:
            for _ in range(int(steps)):
                ops.integrator.advance(self, self.timestep)
                self.timestep += 1
                ts = self.timestep
                for op in ops.updaters:
                    if op.trigger(ts):
                        op.act(self, ts)
                for op in ops.computes:
                    if op.trigger(ts):
                        op.act(self, ts)
                for op in ops.writers:
                    if op.trigger(ts):
                        op.act(self, ts)
                if bar is not None:
                    bar.advance()
        finally:
            self._wall_before += time.perf_counter() - t0
            self._run_started = None
            self._bar = None
            if bar is not None:
                bar.close()
            for op in ops.all():
                op.finish(self)


class _ProgressBar:
    """A rich progress bar refreshed at most a few times a second."""

    def __init__(self, total: int, description: str):
        from rich.console import Console
        from rich.progress import (
            BarColumn,
            MofNCompleteColumn,
            Progress,
            TextColumn,
            TimeElapsedColumn,
            TimeRemainingColumn,
        )

        self._progress = Progress(TextColumn("{task.description}"), BarColumn(),
                                  MofNCompleteColumn(), TimeElapsedColumn(),
                                  TimeRemainingColumn(), transient=False,
                                  console=Console(stderr=True))
        self._task = self._progress.add_task(description, total=total)
        self._description = description
        self._pending = 0
        self._last = time.perf_counter()
        self._progress.start()

    def advance(self) -> None:
        self._pending += 1
        now = time.perf_counter()
        if now - self._last > 0.2:
            self._progress.advance(self._task, self._pending)
            self._pending, self._last = 0, now

    def note(self, line: str) -> None:
        """Print ``line`` above the bar and mark the bar's description."""
        self._progress.console.print(line, markup=False, highlight=False)
        self._progress.update(self._task, description=f"{self._description} [WARNING]")

    def close(self) -> None:
        self._progress.advance(self._task, self._pending)
        self._progress.stop()
