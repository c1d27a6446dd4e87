"""Physical units at the edges of the program (pint). Solvers work in reduced units inside."""

from functools import lru_cache

import pint


@lru_cache(maxsize=1)
def registry() -> pint.UnitRegistry:
    """The one shared pint registry of nanorheo."""
    return pint.UnitRegistry()


def quantity(value, unit: str | None = None) -> pint.Quantity:
    """Parse ``"195 nm"`` or ``(195, "nm")`` into a pint quantity."""
    ureg = registry()
    if unit is None:
        return ureg.Quantity(value)
    return ureg.Quantity(value, unit)


def to_si(value, unit: str) -> float:
    """Magnitude of a quantity (a string like ``"298 K"`` or a Quantity) in the given SI unit."""
    q = quantity(value) if isinstance(value, str) else value
    return float(q.to(unit).magnitude)


BOLTZMANN = 1.380649e-23
"""Boltzmann constant k_B [J/K] (exact, SI 2019)."""
