"""Integration methods of the particle engine, each acting on the particles of a filter.

A method makes its first half of a step (before the forces at the new positions) and its second
half (after them); :class:`nanorheo.md.Integrator` calls them. ``kT`` [energy], ``damp`` and
``tau`` [time]. Stochastic methods draw counter-based random numbers on (seed, step, particle
id): bit-identical for any thread count and across a restart.
"""

from __future__ import annotations

import math

import numpy as np

from nanorheo.core import rng
from nanorheo.core.errors import require
from nanorheo.core.filter import All
from nanorheo.md import _kernels
from nanorheo.md.thermo import tail_corrections


class Method:
    """Base: the particles of ``filter`` (default all), their masses; half kicks and drifts.

    ``dof``: the degrees of freedom of the selection, 3 N - 3 when it is every particle and the
    method conserves momentum, else 3 N. ``energy()``: the method's reservoir energy (a
    thermostat's) for the conserved quantity; ``state_dict()``: what a checkpoint keeps."""

    conserves_momentum = True

    def __init__(self, filter=None):
        self.filter = All() if filter is None else filter
        self._select = None
        self._seed = 0

    @property
    def label(self) -> str:
        return type(self).__name__

    def attach(self, state, seed: int = 0) -> None:
        sel = self.filter(state)
        self._select, self._seed = sel, int(seed)
        every = isinstance(sel, slice)
        m = state.masses if every else state.masses[sel]
        self._m = np.ascontiguousarray(m)
        self._inv_m = np.ascontiguousarray(1.0 / m[:, None])
        self._index = np.arange(state.N) if every else np.asarray(sel, dtype=np.int64)
        n = len(self._index)
        self.dof = max(3 * n - (3 if every and self.conserves_momentum else 0), 1)

    def kick(self, state, forces: np.ndarray, h: float) -> None:
        """v += h F / m."""
        sel = self._select
        if isinstance(sel, slice):  # all particles: in place, no copies
            _kernels.kick_all(state.velocities, forces, h, self._inv_m[:, 0])
        else:
            state.velocities[sel] += h * forces[sel] * self._inv_m

    def drift(self, state, h: float) -> None:
        """x += h v."""
        sel = self._select
        if isinstance(sel, slice):
            _kernels.drift_all(state.positions, state.velocities, h)
        else:
            state.positions[sel] += h * state.velocities[sel]

    def twice_kinetic(self, state) -> float:
        """sum m v^2 over the selection [energy]."""
        v = state.velocities[self._select]
        return float((self._m[:, None] * v * v).sum())

    def first_half(self, state, forces: np.ndarray, dt: float, timestep: int) -> None:
        raise NotImplementedError

    def second_half(self, state, forces: np.ndarray, dt: float, timestep: int) -> None:
        raise NotImplementedError

    def energy(self) -> float:
        return 0.0

    def state_dict(self) -> dict:
        return {}

    def load_state_dict(self, state: dict) -> None:
        """Restore what :meth:`state_dict` returned (after :meth:`attach`)."""


class NVE(Method):
    """Velocity Verlet in the microcanonical ensemble (Swope et al., J. Chem. Phys. 76, 637
    (1982)): half a kick, a drift, (the forces at the new positions), half a kick.

    ``limit`` [length]: no particle moves more than this per step, its velocity scaled down to
    limit / dt before the drift (LAMMPS ``fix nve/limit``; for relaxing a freshly built
    configuration, not for production: it changes the dynamics)."""

    def __init__(self, filter=None, limit: float | None = None):
        super().__init__(filter)
        require(limit is None or (limit > 0 and math.isfinite(limit)), "nve.limit", limit,
                "must be > 0 (a length) or None")
        self.limit = limit

    def cap(self, state, dt: float) -> None:
        """Scale down every selected velocity faster than limit / dt to that speed."""
        if self.limit is None:
            return
        v = state.velocities[self._select]
        speed = np.sqrt((v * v).sum(axis=1))
        fast = speed * dt > self.limit
        if fast.any():
            v[fast] *= (self.limit / dt / speed[fast])[:, None]
            state.velocities[self._select] = v

    def first_half(self, state, forces, dt, timestep=0):
        self.kick(state, forces, 0.5 * dt)
        self.cap(state, dt)
        self.drift(state, dt)

    def second_half(self, state, forces, dt, timestep=0):
        self.kick(state, forces, 0.5 * dt)


def _require_bath(label: str, kT: float, time: float, time_name: str) -> None:
    require(kT > 0 and math.isfinite(kT), f"{label}.kT", kT, "must be > 0")
    require(time > 0 and math.isfinite(time), f"{label}.{time_name}", time,
            "must be > 0 (a time)")


class Langevin(NVE):
    """Velocity Verlet with the drag and random forces of LAMMPS ``fix langevin`` (the
    weak-coupling form of the report: ``damp`` = 100 tau is a friction 0.01 / tau): the forces
    are drawn after the force computation from the half-kicked velocities and act in the
    second half kick and the next step's first (Schneider & Stoll, PRB 17, 1302 (1978))."""

    conserves_momentum = False

    def __init__(self, kT: float, damp: float, filter=None, limit: float | None = None):
        super().__init__(filter, limit)
        _require_bath("langevin", kT, damp, "damp")
        self.kT, self.damp = float(kT), float(damp)
        self._bath = None

    def attach(self, state, seed=0):
        super().attach(state, seed)
        self._bath = np.zeros((len(self._index), 3))

    def _total(self, forces):
        f = forces if isinstance(self._select, slice) else forces[self._select]
        return f + self._bath

    def first_half(self, state, forces, dt, timestep=0):
        sel = self._select
        state.velocities[sel] += 0.5 * dt * self._total(forces) * self._inv_m
        self.cap(state, dt)
        self.drift(state, dt)

    def second_half(self, state, forces, dt, timestep=0):
        key = rng.key(self._seed, timestep, rng.STREAM_LANGEVIN)
        _kernels.langevin_forces(key, self._index, state.ids, state.velocities, self._m,
                                 self.damp, self.kT, dt, self._bath)
        state.velocities[self._select] += 0.5 * dt * self._total(forces) * self._inv_m

    def state_dict(self):
        return {"bath_forces": self._bath.copy()}

    def load_state_dict(self, state):
        if "bath_forces" in state:
            self._bath[...] = state["bath_forces"]


class BAOAB(Method):
    """Langevin dynamics by BAOAB splitting (Leimkuhler & Matthews, Appl. Math. Res. Express
    2013, 34): half kick, half drift, the exact Ornstein–Uhlenbeck step of friction 1/``damp``
    over dt, half drift, (forces), half kick. Configurational averages are exact to O(dt^2)
    with a small prefactor."""

    conserves_momentum = False

    def __init__(self, kT: float, damp: float, filter=None):
        super().__init__(filter)
        _require_bath("baoab", kT, damp, "damp")
        self.kT, self.damp = float(kT), float(damp)

    def first_half(self, state, forces, dt, timestep=0):
        self.kick(state, forces, 0.5 * dt)
        self.drift(state, 0.5 * dt)
        key = rng.key(self._seed, timestep, rng.STREAM_LANGEVIN)
        _kernels.ornstein_uhlenbeck(key, self._index, state.ids, state.velocities, self._m,
                                    math.exp(-dt / self.damp), self.kT)
        self.drift(state, 0.5 * dt)

    def second_half(self, state, forces, dt, timestep=0):
        self.kick(state, forces, 0.5 * dt)


class Chain:
    """A Nosé–Hoover chain of ``length`` thermostats at ``kT`` with period ``tau`` on ``dof``
    degrees of freedom (Martyna, Klein & Tuckerman, J. Chem. Phys. 97, 2635 (1992)): masses
    Q_1 = dof kT tau^2, Q_k = kT tau^2; the time-reversible half-step update of Martyna et al.,
    Mol. Phys. 87, 1117 (1996) (LAMMPS ``fix nvt``, one loop)."""

    def __init__(self, dof: int, kT: float, tau: float, length: int = 3):
        self.dof, self.kT, self.length = dof, kT, length
        self.Q = np.full(length, kT * tau**2)
        self.Q[0] *= dof
        self.xi = np.zeros(length)
        self.v_xi = np.zeros(length)

    def _force(self, k: int, twice_ke: float) -> float:
        if k == 0:
            return (twice_ke - self.dof * self.kT) / self.Q[0]
        return (self.Q[k - 1] * self.v_xi[k - 1] ** 2 - self.kT) / self.Q[k]

    def advance(self, twice_ke: float, h: float) -> float:
        """The chain over a time ``h`` for a system of kinetic energy ``twice_ke`` / 2: v_xi
        from the top down, xi moved, v_xi from the bottom up; returns the factor
        exp(-h v_xi_1) by which the system's velocities are to be scaled."""
        vx, last = self.v_xi, self.length - 1
        vx[last] += 0.5 * h * self._force(last, twice_ke)
        for k in range(last - 1, -1, -1):
            e = math.exp(-0.25 * h * vx[k + 1])
            vx[k] = (vx[k] * e + 0.5 * h * self._force(k, twice_ke)) * e
        scale = math.exp(-h * vx[0])
        twice_ke *= scale * scale
        self.xi += h * vx
        for k in range(last):
            e = math.exp(-0.25 * h * vx[k + 1])
            vx[k] = (vx[k] * e + 0.5 * h * self._force(k, twice_ke)) * e
        vx[last] += 0.5 * h * self._force(last, twice_ke)
        return scale

    def energy(self) -> float:
        """sum Q_k v_k^2 / 2 + dof kT xi_1 + kT sum_(k>1) xi_k [energy]."""
        return float(0.5 * (self.Q * self.v_xi**2).sum() + self.dof * self.kT * self.xi[0]
                     + self.kT * self.xi[1:].sum())

    def state_dict(self, prefix: str = "") -> dict:
        return {f"{prefix}xi": self.xi.copy(), f"{prefix}v_xi": self.v_xi.copy()}

    def load_state_dict(self, state: dict, prefix: str = "") -> None:
        if f"{prefix}xi" in state:
            self.xi[...] = state[f"{prefix}xi"]
            self.v_xi[...] = state[f"{prefix}v_xi"]


def _require_chain(label: str, chain) -> None:
    require(isinstance(chain, int) and 1 <= chain <= 10, f"{label}.chain", chain,
            "must be an integer in 1..10")


class NoseHoover(NVE):
    """Nosé–Hoover chain NVT (:class:`Chain`, as LAMMPS ``fix nvt`` with ``tchain`` 3) on the
    particles of the filter: the chain acts for dt/2 before the first half kick and after the
    second. ``energy()`` is the chain's, so kinetic + potential + energy() is conserved."""

    def __init__(self, kT: float, tau: float, filter=None, chain: int = 3):
        super().__init__(filter)
        _require_bath("nose_hoover", kT, tau, "tau")
        _require_chain("nose_hoover", chain)
        self.kT, self.tau, self.length = float(kT), float(tau), chain
        self.chain: Chain | None = None

    def attach(self, state, seed=0):
        super().attach(state, seed)
        self.chain = Chain(self.dof, self.kT, self.tau, self.length)

    def _thermostat(self, state, h):
        state.velocities[self._select] *= self.chain.advance(self.twice_kinetic(state), h)

    def first_half(self, state, forces, dt, timestep=0):
        self._thermostat(state, 0.5 * dt)
        super().first_half(state, forces, dt, timestep)

    def second_half(self, state, forces, dt, timestep=0):
        super().second_half(state, forces, dt, timestep)
        self._thermostat(state, 0.5 * dt)

    def energy(self):
        return self.chain.energy()

    def state_dict(self):
        return self.chain.state_dict()

    def load_state_dict(self, state):
        self.chain.load_state_dict(state)


def _sinhc(x: float) -> float:
    """sinh(x) / x, by its series near 0."""
    return math.sinh(x) / x if abs(x) > 1e-4 else 1.0 + x * x / 6.0 * (1.0 + x * x / 20.0)


class NPT(Method):
    """Isotropic NPT of Martyna, Tobias & Klein (J. Chem. Phys. 101, 4177 (1994)) in the
    time-reversible factorisation of Tuckerman et al. (J. Phys. A 39, 5629 (2006)), as LAMMPS
    ``fix npt ... iso``: the box edges scale by exp(eps), the barostat momentum p_eps (mass
    W = (dof + 3) kT tau_p^2) is driven by G = (1 + 3/dof) sum m v^2 + sum r.F - 3 V P, and
    Nosé–Hoover chains of period ``tau`` hold the particles and the barostat at ``kT``. Acts on
    every particle; the forces' tail corrections enter the pressure. ``energy()`` = the chains'
    + p_eps^2 / (2 W) + P V, so kinetic + potential + energy() is conserved."""

    conserves_momentum = True
    needs_virial = True

    def __init__(self, kT: float, pressure: float, tau: float, tau_p: float, chain: int = 3):
        super().__init__(None)
        _require_bath("npt", kT, tau, "tau")
        require(tau_p > 0 and math.isfinite(tau_p), "npt.tau_p", tau_p, "must be > 0 (a time)")
        require(math.isfinite(pressure), "npt.pressure", pressure, "must be finite")
        _require_chain("npt", chain)
        self.kT, self.pressure, self.tau, self.tau_p = float(kT), float(pressure), tau, tau_p
        self.length = chain
        self.p_eps = 0.0
        self.integrator = None

    def attach(self, state, seed=0):
        super().attach(state, seed)
        self.W = (self.dof + 3) * self.kT * self.tau_p**2
        self.particles = Chain(self.dof, self.kT, self.tau, self.length)
        self.barostat = Chain(1, self.kT, self.tau, self.length)
        self._alpha = 1.0 + 3.0 / self.dof

    def _drive(self, state) -> float:
        """G = (1 + 3/dof) sum m v^2 + sum r.F (+ the tail virial) - 3 V P [energy]."""
        volume = state.box.volume
        tail_pressure = tail_corrections(state, self.integrator.force_list)[1]
        virial = float(self.integrator.virial[:3].sum()) + 3.0 * volume * tail_pressure
        return self._alpha * self.twice_kinetic(state) + virial - 3.0 * volume * self.pressure

    def _thermostats(self, state, h):
        state.velocities *= self.particles.advance(self.twice_kinetic(state), h)
        self.p_eps *= self.barostat.advance(self.p_eps**2 / self.W, h)

    def _kick(self, state, forces, h):
        a = self._alpha * self.p_eps / self.W * h
        state.velocities *= math.exp(-a)
        state.velocities += (h * math.exp(-0.5 * a) * _sinhc(0.5 * a)) * forces * self._inv_m

    def _drift(self, state, dt):
        b = self.p_eps / self.W * dt
        grow = math.exp(b)
        state.positions *= grow
        state.positions += (dt * math.exp(0.5 * b) * _sinhc(0.5 * b)) * state.velocities
        box = state.box
        box.Lx, box.Ly, box.Lz = box.Lx * grow, box.Ly * grow, box.Lz * grow

    def first_half(self, state, forces, dt, timestep=0):
        h = 0.5 * dt
        self._thermostats(state, h)
        self.p_eps += h * self._drive(state)
        self._kick(state, forces, h)
        self._drift(state, dt)

    def second_half(self, state, forces, dt, timestep=0):
        h = 0.5 * dt
        self._kick(state, forces, h)
        self.p_eps += h * self._drive(state)
        self._thermostats(state, h)

    def energy(self):
        box_energy = self.p_eps**2 / (2.0 * self.W)
        volume = self.integrator._state.box.volume
        return (self.particles.energy() + self.barostat.energy() + box_energy
                + self.pressure * volume)

    def state_dict(self):
        return {"p_eps": np.array(self.p_eps), **self.particles.state_dict("particles_"),
                **self.barostat.state_dict("barostat_")}

    def load_state_dict(self, state):
        if "p_eps" in state:
            self.p_eps = float(state["p_eps"])
            self.particles.load_state_dict(state, "particles_")
            self.barostat.load_state_dict(state, "barostat_")
