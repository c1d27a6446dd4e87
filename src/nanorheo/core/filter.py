"""Particle filters: which particles of a State an integration method or a compute acts on."""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import require


class All:
    """Every particle."""

    def __call__(self, state) -> slice:
        return slice(None)

    def __repr__(self) -> str:
        return "All()"


class Type:
    """The particles of the named types."""

    def __init__(self, *names: str):
        require(len(names) > 0, "filter.Type", names, "needs at least one type name")
        self.names = tuple(names)

    def __call__(self, state) -> np.ndarray:
        known = [s.name for s in state.species]
        for name in self.names:
            require(name in known, "filter.Type", name, f"must be one of the types {known}")
        ids = [known.index(n) for n in self.names]
        return np.flatnonzero(np.isin(state.typeid, ids))

    def __repr__(self) -> str:
        return f"Type{self.names}"
