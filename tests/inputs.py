"""Small inputs the tests share: a 6 x 6 x 12 SRD fluid under gentle Müller-Plathe shear (one
swap per 6 steps keeps the flow's share of the kinetic energy small, so its health is ok)."""

from __future__ import annotations

import tomli_w

SMALL_FLUID = {"system": {"cells": [6, 6, 12]}, "shear": {"slabs": 12, "swap_period": 6}}


def small_fluid(seed: int | None = None, **run) -> dict:
    """The small fluid as a config dict, with ``seed`` and the ``[run]`` fields given."""
    return {**({} if seed is None else {"seed": seed}), **SMALL_FLUID, "run": run}


def small_fluid_toml(seed: int | None = None, **run) -> str:
    """The same as TOML text."""
    return tomli_w.dumps(small_fluid(seed, **run))


def one_type_pair(cls, r_cut: float, buffer: float = 0.3, type_name: str = "colloid",
                  **params):
    """A pair force of class ``cls`` (:mod:`nanorheo.force`) for one type with ``params``."""
    from nanorheo.nlist import Cell

    force = cls(Cell(buffer=buffer), default_r_cut=r_cut)
    force.params[(type_name, type_name)] = params
    return force


def compute_one_type(force, x, radius: float, box, windows=None, type_name: str = "colloid"):
    """(forces, per-particle energies, per-particle virial) of spheres of one ``radius`` at
    wrapped positions ``x`` under ``force``."""
    import numpy as np

    from nanorheo.core.state import Species

    n = len(x)
    f, e, w = np.zeros((n, 3)), np.zeros(n), np.zeros(n)
    force.compute(x, np.zeros(n, dtype=np.int32), np.full(n, radius),
                  [Species(type_name, radius=radius)], box, f, e, w, windows)
    return f, e, w
