"""Shear viscosity with block errors: Müller-Plathe (reverse non-equilibrium), Couette between
walls, and Lees–Edwards (imposed shear rate, measured momentum flux)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nanorheo.analysis._kernels import sheared_kinetic_flux
from nanorheo.analysis.blocks import blocked_jackknife_ratio
from nanorheo.analysis.profiles import SlabProfile
from nanorheo.core.errors import require
from nanorheo.operation import Operation
from nanorheo.trigger import On

#: fixed particle chunks of the sheared kinetic flux (thread-count independent sums)
_FLUX_CHUNKS = 16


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


def branch_windows(slabs: int, exclude: int, lengths) -> np.ndarray:
    """The z windows (2, 3) of (lo, hi, weight) of the two Müller-Plathe branches where
    :func:`branch_gradients` fits the profile, weighted +-1 / (2 V_window): the windowed pair
    virial with them (:func:`nanorheo.force._kernels.window_length`) is (Pi_lower - Pi_upper) / 2,
    minus the momentum flux j the branches carry [pressure]."""
    lx, ly, lz = (float(v) for v in lengths)
    width = lz / slabs
    h = slabs // 2
    spans = (((1 + exclude) * width, (h - exclude) * width),
             ((h + 1 + exclude) * width, (slabs - exclude) * width))
    return np.array([[lo, hi, sign / (2.0 * lx * ly * (hi - lo))]
                     for (lo, hi), sign in zip(spans, (1.0, -1.0), strict=True)])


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


class BlockViscosity(Operation):
    """Per profile block: a momentum flux j and a shear rate; eta = <j> / <gamma_dot>.

    Subclasses say where the momentum comes from (``momentum()``, cumulative [m a0/tau]) and how
    the shear rate is read off a block's profile (``block_shear_rate``). The flux of a block is
    j = dP / (2 A t_block): the momentum enters the fluid through two planes of area A (two swap
    slabs' faces, or the two walls counted as top minus bottom). Error: jackknife over blocks
    with a blocking analysis (:func:`blocked_jackknife_ratio`) so correlated blocks do not
    understate it.
    """

    def __init__(self, profile: SlabProfile, area: float | None = None):
        super().__init__(On(profile.start))  # marks the start; blocks close via the profile
        self.profile, self.area = profile, area
        self.flux: list[float] = []
        self.shear_rate: list[float] = []
        self._last_p = 0.0
        self._dt = None
        profile.on_block.append(self._close_block)

    def momentum(self) -> float:  # pragma: no cover - interface
        raise NotImplementedError

    def block_shear_rate(self, profile: np.ndarray) -> float:  # pragma: no cover - interface
        raise NotImplementedError

    def attach(self, sim) -> None:
        self._dt = sim.operations.integrator.dt
        if self.area is None:
            box = sim.state.box
            self.area = box.volume / box.lengths[self.profile.grad]

    def act(self, sim, timestep: int) -> None:
        self._last_p = self.momentum()

    def _close_block(self, timestep: int) -> None:
        p = self.momentum()
        dp, self._last_p = p - self._last_p, p
        t = self.profile.block_steps * self._dt
        self.flux.append(dp / (2.0 * self.area * t))
        self.shear_rate.append(self.block_shear_rate(self.profile.blocks[-1]))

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


class MullerPlatheViscosity(BlockViscosity):
    """Viscosity of a Müller-Plathe run: the swapped momentum and the branch slopes."""

    name = "mp_viscosity"

    def __init__(self, swapper, profile: SlabProfile, exclude: int = 1):
        super().__init__(profile)
        self.swapper, self.exclude = swapper, exclude

    def momentum(self) -> float:
        return self.swapper.transferred

    def block_shear_rate(self, profile: np.ndarray) -> float:
        return branch_gradients(profile, self.profile.centers, self.exclude)


def couette_fit(profile: np.ndarray, centers: np.ndarray, length: float,
                exclude: int = 1) -> tuple[float, float, float]:
    """Linear fit of a wall-bounded profile away from the walls (``exclude`` slabs left out at
    each wall): (slope [1/tau], value at z = 0, value at z = length) [a0/tau]."""
    idx = np.arange(exclude, len(profile) - exclude)
    slope, icpt = np.polyfit(centers[idx], profile[idx], 1)
    return float(slope), float(icpt), float(icpt + slope * length)


class CouetteViscosity(BlockViscosity):
    """Viscosity between moving walls: wall stress over the bulk shear rate, and wall slip.

    The stress is the x-momentum the walls give the fluid (bounce-backs and collisions with
    virtual wall particles, ``integrator.wall_momentum()``); the shear rate and the slip come
    from a linear fit of each block's profile away from the walls. ``slip_bottom`` /
    ``slip_top`` per block = fitted velocity at the wall minus the wall velocity.
    """

    name = "couette_viscosity"

    def __init__(self, integrator, profile: SlabProfile, exclude: int = 1):
        super().__init__(profile)
        self.integrator, self.exclude = integrator, exclude
        self.slip_bottom: list[float] = []
        self.slip_top: list[float] = []

    def momentum(self) -> float:
        return self.integrator.wall_momentum()

    def block_shear_rate(self, profile: np.ndarray) -> float:
        length = self.profile.centers[-1] + self.profile.centers[0]
        slope, v0, v1 = couette_fit(profile, self.profile.centers, length, self.exclude)
        w = self.integrator.walls
        self.slip_bottom.append(v0 - w.u_bottom)
        self.slip_top.append(v1 - w.u_top)
        return slope

    def state_dict(self) -> dict:
        return {**super().state_dict(), "slip_bottom": np.array(self.slip_bottom),
                "slip_top": np.array(self.slip_top)}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.slip_bottom = list(state["slip_bottom"])
        self.slip_top = list(state["slip_top"])


class LeesEdwardsViscosity(Operation):
    """Viscosity of a Lees–Edwards run: eta = -<Pi_xz> / gamma_dot with the imposed rate.

    Every ``period`` steps after the profile's start the kinetic momentum flux
    Pi_kin = (m/V) sum (v_x - gamma_dot (z_mid - Lz/2)) v_z is sampled (the velocities of the
    last streaming step, the flow at its midpoint z_mid); the collisional flux Pi_col comes
    from the integrator (``stress_sum`` over ``stress_samples`` collisions). Per profile block:
    eta_block = -(<Pi_kin> + <Pi_col>) / gamma_dot; the estimate is the mean of the blocks with
    their standard error. As for the other estimators, ``flux`` holds the block momentum
    fluxes j = -Pi_xz and ``shear_rate`` the block shear rates (here the imposed one).

    With colloids (``coupled``, a :class:`nanorheo.srd.coupled.ColloidSRDIntegrator`) the flux
    also holds the colloids' kinetic flux (sampled with the solvent's) and the coupling's
    collisional share: the bounces' sum of z dp_x and the pair virial (every step), the
    virtual particles' exchange (with the sampled collisions); all of it is the momentum flux
    of the whole suspension, so eta is the suspension's viscosity.
    """

    name = "le_viscosity"

    def __init__(self, integrator, profile: SlabProfile, period: int, coupled=None):
        super().__init__(period)
        self.integrator, self.profile, self.coupled = integrator, profile, coupled
        self.coupling: list[float] = []
        self._cpl_mark = (0.0, 0)
        self.rate = math.nan  # the box's shear rate, read at attach
        self.kinetic: list[float] = []
        self.collisional: list[float] = []
        self.flux: list[float] = []
        self.shear_rate: list[float] = []
        self._kin_sum, self._kin_n = 0.0, 0
        self._col_mark = (0.0, 0)
        profile.on_block.append(self._close_block)

    def attach(self, sim) -> None:
        self._dt = sim.operations.integrator.dt
        self._volume = sim.state.box.volume
        self.rate = sim.state.box.shear_rate
        require(self.rate != 0.0, "shear.method", "lees-edwards", "needs a box with a shear rate")

    def act(self, sim, timestep: int) -> None:
        if timestep <= self.profile.start:
            self._col_mark = (self.integrator.stress_sum, self.integrator.stress_samples)
            if self.coupled is not None:
                self._cpl_mark = (self.coupled.coupling_stress_sum, self.coupled.coupling_steps)
            return
        st = sim.state
        # the flow velocity at the middle of the last streaming step, z - v_z dt/2 (in the frame
        # the particle ends in): taken at the end point, <sum z v_z> = N kT dt / (2m) would
        # bias Pi_kin by -rho kT gamma_dot dt / 2
        m = st.species[0].mass
        kinetic = m * sheared_kinetic_flux(st.positions, st.velocities, self.rate, st.box.Lz,
                                           self._dt, _FLUX_CHUNKS)
        if self.coupled is not None:
            kinetic += self.coupled.colloid_kinetic_flux(self.rate, self._dt)
        self._kin_sum += kinetic / st.box.volume
        self._kin_n += 1

    def _close_block(self, timestep: int) -> None:
        s, n = self.integrator.stress_sum, self.integrator.stress_samples
        s0, n0 = self._col_mark
        self.collisional.append((s - s0) / max(n - n0, 1))
        self._col_mark = (s, n)
        self.kinetic.append(self._kin_sum / max(self._kin_n, 1))
        self._kin_sum, self._kin_n = 0.0, 0
        coupling = 0.0
        if self.coupled is not None:
            c, k = self.coupled.coupling_stress_sum, self.coupled.coupling_steps
            c0, k0 = self._cpl_mark
            coupling = (c - c0) / (max(k - k0, 1) * self._volume * self._dt)
            self._cpl_mark = (c, k)
        self.coupling.append(coupling)
        self.flux.append(-(self.kinetic[-1] + self.collisional[-1] + coupling))
        self.shear_rate.append(self.rate)

    def viscosity(self) -> Measured:
        from nanorheo.analysis.blocks import block_mean

        return Measured(*block_mean(np.array(self.flux) / self.rate), "m/(a0 tau)")

    def parts(self) -> dict[str, Measured]:
        """The kinetic and collisional contributions to eta (and, with colloids, the coupling's:
        bounces, pair forces)."""
        from nanorheo.analysis.blocks import block_mean

        parts = {"kinetic": Measured(*block_mean(-np.array(self.kinetic) / self.rate),
                                     "m/(a0 tau)"),
                 "collisional": Measured(*block_mean(-np.array(self.collisional) / self.rate),
                                         "m/(a0 tau)")}
        if self.coupled is not None:
            parts["coupling"] = Measured(*block_mean(-np.array(self.coupling) / self.rate),
                                         "m/(a0 tau)")
        return parts

    def state_dict(self) -> dict:
        return {"kinetic": np.array(self.kinetic), "collisional": np.array(self.collisional),
                "kin_sum": self._kin_sum, "kin_n": self._kin_n,
                "col_mark": np.array(self._col_mark), "coupling": np.array(self.coupling),
                "cpl_mark": np.array(self._cpl_mark)}

    def load_state_dict(self, state: dict) -> None:
        self.kinetic = list(state["kinetic"])
        self.collisional = list(state["collisional"])
        self.coupling = list(state.get("coupling", np.zeros(len(self.kinetic))))
        self.flux = [-(k + c + q) for k, c, q in zip(self.kinetic, self.collisional,
                                                     self.coupling, strict=True)]
        self.shear_rate = [self.rate] * len(self.flux)
        self._kin_sum, self._kin_n = float(state["kin_sum"]), int(state["kin_n"])
        mark = np.asarray(state["col_mark"])
        self._col_mark = (float(mark[0]), int(mark[1]))
        mark = np.asarray(state.get("cpl_mark", np.zeros(2)))
        self._cpl_mark = (float(mark[0]), int(mark[1]))


class PairStressShare(Operation):
    """The colloids' pair forces' share of a sheared suspension's viscosity.

    Per profile block, the pair part of the momentum flux, j_pair = -(pair Pi_xz): the pair
    virial the integrator (``coupled``) sums every MD sub-step, over the whole box
    (``windows`` None: Lees–Edwards) or over z windows it is given here (``windows`` from
    :func:`branch_windows`: the two Müller-Plathe branches, weights already per volume), with
    the Irving–Kirkwood flux of pairs that cross the windows' edges. ``viscosity`` (the run's
    estimator, whose ``flux`` and ``shear_rate`` per block it shares) gives
    eta_pair = <j_pair> / <gamma_dot> and the share <j_pair> / <j> with blocked jackknife
    errors.
    """

    name = "pair_stress"

    def __init__(self, coupled, viscosity, windows: np.ndarray | None = None):
        profile = viscosity.profile
        super().__init__(On(profile.start))
        coupled.stress_windows = windows
        self.coupled, self.estimator = coupled, viscosity
        self.flux: list[float] = []
        self._mark = (0.0, 0)
        profile.on_block.append(self._close_block)  # after the estimator's own block

    def attach(self, sim) -> None:
        self._dt = sim.operations.integrator.dt
        # the plain virial is sum z_ij F_x,ij = Pi_xz V; windowed, the weights hold 1/V
        self._scale = 1.0 / sim.state.box.volume if self.coupled.stress_windows is None else 1.0

    def act(self, sim, timestep: int) -> None:
        self._mark = (self.coupled.pair_stress_sum, self.coupled.pair_stress_steps)

    def _close_block(self, timestep: int) -> None:
        s, n = self.coupled.pair_stress_sum, self.coupled.pair_stress_steps
        s0, n0 = self._mark
        self.flux.append(-self._scale * (s - s0) / (max(n - n0, 1) * self._dt))
        self._mark = (s, n)

    def viscosity(self) -> Measured:
        """eta_pair = <j_pair> / <gamma_dot> [m/(a0 tau)]."""
        eta, err = blocked_jackknife_ratio(np.array(self.flux),
                                           np.array(self.estimator.shear_rate))
        return Measured(eta, err, "m/(a0 tau)")

    def share(self) -> Measured:
        """eta_pair / eta = <j_pair> / <j> (dimensionless)."""
        share, err = blocked_jackknife_ratio(np.array(self.flux), np.array(self.estimator.flux))
        return Measured(share, err, "")

    def state_dict(self) -> dict:
        return {"flux": np.array(self.flux), "mark": np.array(self._mark)}

    def load_state_dict(self, state: dict) -> None:
        self.flux = list(state["flux"])
        mark = np.asarray(state["mark"])
        self._mark = (float(mark[0]), int(mark[1]))
