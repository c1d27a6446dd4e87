"""Shear viscosity from a reverse non-equilibrium (Müller-Plathe) run, with block errors."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nanorheo.analysis.blocks import blocked_jackknife_ratio
from nanorheo.analysis.profiles import SlabProfile
from nanorheo.operation import Operation
from nanorheo.trigger import On


def branch_gradients(profile: np.ndarray, centers: np.ndarray, exclude: int = 1) -> float:
    """Shear rate |dv/dz| of a Müller-Plathe profile (slabs,) [1/time].

    Least-squares slopes of the lower branch (slabs ``1+exclude .. n/2-1-exclude``) and the upper
    branch (``n/2+1+exclude .. n-1-exclude``); returns (lower - upper)/2, positive when the
    momentum is pumped towards the middle slab.
    """
    n = len(profile)
    h = n // 2
    lower = np.arange(1 + exclude, h - exclude)
    upper = np.arange(h + 1 + exclude, n - exclude)
    s_lo = np.polyfit(centers[lower], profile[lower], 1)[0]
    s_up = np.polyfit(centers[upper], profile[upper], 1)[0]
    return 0.5 * (s_lo - s_up)


@dataclass
class Measured:
    """A measured quantity: value, standard error and units."""

    value: float
    stderr: float
    units: str

    def to_dict(self) -> dict:
        return {"value": self.value, "stderr": self.stderr, "units": self.units}

    def __format__(self, spec: str) -> str:
        spec = spec or ".5g"
        return f"{self.value:{spec}} ± {self.stderr:.2g} {self.units}".rstrip()


class MullerPlatheViscosity(Operation):
    """Records, per profile block, the swapped momentum and the shear rate.

    eta = <j> / <gamma_dot> with j = dP / (2 A t_block); jackknife error over blocks, with a
    blocking analysis (:func:`blocked_jackknife_ratio`) so correlated blocks do not understate it.
    """

    name = "mp_viscosity"

    def __init__(self, swapper, profile: SlabProfile, exclude: int = 1):
        super().__init__(On(profile.start))  # marks the start; blocks close via the profile
        self.swapper, self.profile, self.exclude = swapper, profile, exclude
        self.flux: list[float] = []
        self.shear_rate: list[float] = []
        self._last_p = 0.0
        self._dt = None
        profile.on_block.append(self._close_block)

    def attach(self, sim) -> None:
        self._dt = sim.operations.integrator.dt

    def act(self, sim, timestep: int) -> None:
        self._last_p = self.swapper.transferred

    def _close_block(self, timestep: int) -> None:
        dp = self.swapper.transferred - self._last_p
        self._last_p = self.swapper.transferred
        t = self.profile.block_steps * self._dt
        self.flux.append(dp / (2.0 * self.swapper.area * t))
        self.shear_rate.append(branch_gradients(self.profile.blocks[-1], self.profile.centers,
                                                self.exclude))

    def viscosity(self) -> Measured:
        eta, err = blocked_jackknife_ratio(np.array(self.flux), np.array(self.shear_rate))
        return Measured(eta, err, "m/(a0 tau)")

    def state_dict(self) -> dict:
        return {"flux": np.array(self.flux), "shear_rate": np.array(self.shear_rate),
                "last_p": self._last_p}

    def load_state_dict(self, state: dict) -> None:
        self.flux = list(state["flux"])
        self.shear_rate = list(state["shear_rate"])
        self._last_p = float(state["last_p"])
