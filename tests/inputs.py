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
