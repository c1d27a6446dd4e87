"""Coupling of the SRD solvent to colloids by bounce-back (the report's section II.2).

This module holds the exchange step: after the solvent streamed for dt, SRD particles that
entered a colloid are bounced off it at the time of impact (slip or stochastic no-slip, see
:mod:`nanorheo.srd._colloid_kernels`), and the colloids receive the impulse, the angular
impulse and the matching position correction. The colloids' MD sub-steps and the virtual
particles of collision cells cut by colloids are built on top of this
(:mod:`nanorheo.srd.coupled`).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from nanorheo.core import rng
from nanorheo.core.box import Box
from nanorheo.core.errors import SimulationError, require
from nanorheo.core.state import Species, State
from nanorheo.srd import _colloid_kernels as K
from nanorheo.theory import periodic

RULES = {"slip": K.RULE_SLIP, "no-slip": K.RULE_NO_SLIP, "bounce-back": K.RULE_BOUNCE_BACK}


def stokes_coefficient(rule: str) -> float:
    """c of the Stokes drag c pi eta R U on a sphere with this surface rule: 6 for the no-slip
    rules (stochastic no-slip, bounce-back), 4 for slip."""
    require(rule in RULES, "colloids.rule", rule, f"must be one of {list(RULES)}")
    return periodic.stokes_coefficient(slip=rule == "slip")


#: the type name of the colloids of an SRD suspension
COLLOID_TYPE = "colloid"


def colloid_state(positions, velocities, angular_velocities, radius: float, mass: float,
                  box: Box | None = None) -> State:
    """Colloids for the SRD coupling: spheres of one ``radius`` [length] and ``mass``, with
    continuous (unwrapped) positions [length], velocities and angular velocities (n, 3). The
    box may be left out: the coupling sets the solvent's."""
    n = len(positions)
    require(np.ndim(radius) == 0 and float(radius) > 0, "colloids.radius", radius,
            "must be one number > 0")
    require(np.ndim(mass) == 0 and float(mass) > 0, "colloids.mass", mass, "must be one number > 0")
    for name, arr in (("positions", positions), ("velocities", velocities),
                      ("angular_velocities", angular_velocities)):
        require(np.shape(arr) == (n, 3), f"colloids.{name}.shape", np.shape(arr),
                f"must be ({n}, 3)")
    return State(box, positions, velocities,
                 species=[Species(COLLOID_TYPE, mass=float(mass), radius=float(radius))],
                 angular_velocities=angular_velocities, wrapped=False)


_EVERYBODY = np.arange(0, dtype=np.int64)


def _everybody(n: int) -> np.ndarray:
    """0..n-1 (int64), kept between steps (read-only)."""
    global _EVERYBODY
    if _EVERYBODY.shape[0] != n:
        _EVERYBODY = np.arange(n, dtype=np.int64)
        _EVERYBODY.flags.writeable = False
    return _EVERYBODY


class BounceWork:
    """Per-particle work arrays of :func:`bounce_back` (last bounce time, zeroed per step; hit
    colloid, hit time, near flag), kept between steps by their owner (one per simulation):
    allocating ~5 MB afresh each step cost more than filling them (page faults)."""

    def __init__(self) -> None:
        self.n = -1

    def arrays(self, n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        if self.n != n:
            self.n = n
            self.t_last, self.hit_t = np.zeros(n), np.empty(n)
            self.hit_col = np.empty(n, dtype=np.int64)
            self.near = np.empty(n, dtype=np.bool_)
        self.t_last[:] = 0.0
        return self.t_last, self.hit_col, self.hit_t, self.near


def bounce_back(state, colloids: State, c0: np.ndarray, dt: float, rule: str,
                kT: float, seed: int, timestep: int, rounds: int = 8,
                inside: str = "push-out", work: BounceWork | None = None,
                ) -> BounceStats:
    """Bounce the SRD particles of ``state`` (just streamed by dt) off the colloids, which moved
    from ``c0`` to their current positions during the step (a straight path at the mean
    velocity); the colloids take the impulses in time order (see
    :func:`nanorheo.srd._colloid_kernels.process_hits`). A particle bounced into another colloid
    is handled in the next round. Particles still inside after that (nearly touching colloids)
    are pushed out radially and counted; ``inside`` = ``"push-out"`` (silently), ``"warn"`` or
    ``"error"`` (SimulationError naming the step). ``work``: reusable work arrays.
    In a Lees–Edwards box the state's box holds the offset and the speed of the image above at
    the end of the step.
    """
    require(rule in RULES, "colloids.rule", rule, f"must be one of {list(RULES)}")
    require(inside in ("push-out", "warn", "error"), "colloids.inside", inside,
            "must be 'push-out', 'warn' or 'error'")
    box: Box = state.box
    L = box.lengths
    delta, le_u = box.shear_offset, (box.shear_velocity if box.sheared else 0.0)
    radius, col_mass, inertia = colloids.radius, colloids.masses, colloids.inertia
    # a grid of cells half a radius wide: each particle checks only the colloids reaching into
    # its own cell (usually none)
    ncell = np.maximum(1, np.floor(L / (0.5 * radius.min()))).astype(np.int64)
    inv_h = ncell / L
    c_end = np.ascontiguousarray(colloids.positions, dtype=np.float64).copy()
    v_mean = np.ascontiguousarray((c_end - np.asarray(c0)) / dt)
    vc = v_mean.copy()
    t_col = np.zeros(len(c_end))
    t_last, hit_col_all, hit_t_all, near_all = (work or BounceWork()).arrays(state.N)
    mass = state.species[0].mass
    key = rng.key(seed, timestep, rng.STREAM_COLLOID)
    # one colloid map for the whole step, valid while colloids move less than the margin
    margin = 0.1 * float(radius.min())
    mapped_at = c_end.copy()
    cstart, corder = K.colloid_map(c_end, radius, L, ncell, margin, delta)
    virial = np.zeros(len(c_end))
    everybody = _everybody(state.N)
    candidates = everybody  # first round: everybody
    near = everybody  # the particles a colloid can engulf by moving less than the margin
    bounces = 0
    for rnd in range(rounds):
        if np.abs(c_end - mapped_at).max(initial=0.0) > margin:
            mapped_at = c_end.copy()
            cstart, corder = K.colloid_map(c_end, radius, L, ncell, margin, delta)
            near = everybody  # moved too far for the shell found in the first round
        k = len(candidates)
        hit_col, hit_t, near_k = hit_col_all[:k], hit_t_all[:k], near_all[:k]
        K.find_hits(state.positions, state.velocities, t_last, dt, L, c_end, vc, t_col,
                    radius, cstart, corder, inv_h, ncell, candidates, hit_col, hit_t,
                    margin, near_k, delta, le_u)
        if rnd == 0:
            near = np.flatnonzero(near_k)
        ev_start, ev = K.group_events(candidates, hit_col, hit_t, len(c_end))
        if len(ev) == 0:
            break
        bounces += int(K.process_hits(
            state.positions, state.velocities, state.images, t_last, dt, L, mass, c_end, vc,
            colloids.angular_velocities, t_col, radius, col_mass,
            inertia, ev_start, ev, RULES[rule], np.sqrt(kT / mass), key, rnd, delta,
            le_u, virial))
        # after the first round, the colloids' own moves (the impulses) may have engulfed a
        # particle of the shell: scan the shell once more; later, only a particle that just
        # bounced can have been sent into another colloid (every bounced particle started in
        # the shell, so the shell also covers the final push-out)
        candidates = ev if rnd >= 1 else near
    colloids.velocities += vc - v_mean
    colloids.positions = c_end
    if np.abs(c_end - mapped_at).max(initial=0.0) > margin:
        cstart, corder = K.colloid_map(c_end, radius, L, ncell, margin, delta)
        near = everybody
    pushed = int(K.push_out(state.positions, state.velocities, state.images, c_end,
                            radius, L, cstart, corder, inv_h, ncell, near, delta, le_u))
    if pushed:
        if inside == "error":
            raise SimulationError(f"step {timestep}: {pushed} SRD particles left inside "
                                  "colloids after bounce-back (colloids.inside = 'error')")
        if inside == "warn":
            warnings.warn(f"step {timestep}: {pushed} SRD particles pushed out of colloids",
                          stacklevel=2)
    return BounceStats(bounces, pushed, near, float(virial.sum()))


@dataclass(frozen=True)
class BounceStats:
    """What one bounce-back step did: bounces, particles pushed out as a last resort, and the
    indices of the particles it may have moved (the shell near colloids, or all), and the
    bounces' sum over exchanges of z dp_x [mass length^2/time] (the collisional momentum flux
    Pi_xz times V dt, summed per colloid in colloid order: thread-count independent)."""

    bounces: int
    pushed: int
    moved: np.ndarray
    virial_xz: float = 0.0
