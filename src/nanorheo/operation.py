"""Operations a Simulation runs each step: one integrator, then updaters, computes, writers.

Each operation may carry state that a checkpoint must keep (accumulators, counters); it exposes
that through ``state_dict()`` / ``load_state_dict()`` with plain numpy arrays and scalars.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from nanorheo.trigger import Trigger, as_trigger


class Operation:
    """Base class. ``trigger`` says on which steps ``act`` runs; ``name`` keys checkpoints."""

    name = "operation"

    def __init__(self, trigger: Trigger | int = 1):
        self.trigger = as_trigger(trigger)

    def attach(self, sim) -> None:
        """Called once by ``Simulation.run`` before the first step (allocate, validate)."""

    def act(self, sim, timestep: int) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def finish(self, sim) -> None:
        """Called at the end of ``run`` and on interruption: flush files."""

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        """Restore what ``state_dict`` returned."""


class Integrator:
    """Advances the state by one time step: ``advance(sim, timestep)``."""

    name = "integrator"
    dt: float

    def attach(self, sim) -> None:
        pass

    def advance(self, sim, timestep: int) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        pass


@dataclass
class Operations:
    """The operations of a Simulation, run in this order after the integrator each step."""

    integrator: Integrator | None = None
    updaters: list = field(default_factory=list)
    computes: list = field(default_factory=list)
    writers: list = field(default_factory=list)

    def all(self) -> list:
        return [*self.updaters, *self.computes, *self.writers]

    def named(self) -> dict:
        """Every operation by a unique name (for checkpoints)."""
        out = {}
        if self.integrator is not None:
            out["integrator"] = self.integrator
        for op in self.all():
            key, k = op.name, 1
            while key in out:
                k += 1
                key = f"{op.name}{k}"
            out[key] = op
        return out
