"""Triggers decide on which time steps an operation acts (in the spirit of hoomd-blue)."""

from __future__ import annotations

from nanorheo.core.errors import require


class Trigger:
    """Base class: ``trigger(timestep) -> bool``."""

    def __call__(self, timestep: int) -> bool:  # pragma: no cover - interface
        raise NotImplementedError

    def __and__(self, other: Trigger) -> Trigger:
        return _And(self, other)


class Periodic(Trigger):
    """True when ``(timestep - phase) % period == 0`` and ``timestep >= phase``."""

    def __init__(self, period: int, phase: int = 0):
        require(int(period) >= 1, "trigger.period", period, "must be an integer >= 1")
        require(int(phase) >= 0, "trigger.phase", phase, "must be an integer >= 0")
        self.period, self.phase = int(period), int(phase)

    def __call__(self, timestep: int) -> bool:
        return timestep >= self.phase and (timestep - self.phase) % self.period == 0

    def __repr__(self) -> str:
        return f"Periodic(period={self.period}, phase={self.phase})"


class After(Trigger):
    """True for every timestep strictly after ``timestep``."""

    def __init__(self, timestep: int):
        self.timestep = int(timestep)

    def __call__(self, timestep: int) -> bool:
        return timestep > self.timestep


class On(Trigger):
    """True on exactly one timestep."""

    def __init__(self, timestep: int):
        self.timestep = int(timestep)

    def __call__(self, timestep: int) -> bool:
        return timestep == self.timestep


class _And(Trigger):
    def __init__(self, a: Trigger, b: Trigger):
        self.a, self.b = a, b

    def __call__(self, timestep: int) -> bool:
        return self.a(timestep) and self.b(timestep)


def as_trigger(value: Trigger | int) -> Trigger:
    """Accept a Trigger or a period (int)."""
    return value if isinstance(value, Trigger) else Periodic(int(value))
