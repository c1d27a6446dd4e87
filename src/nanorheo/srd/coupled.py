"""The coupled SRD–colloid method (the report's section II.2; Padding & Louis, PRE 74, 031402
(2006)): per SRD step the solvent collides (the colloids take the impulse of their virtual
particles), the colloids move by velocity Verlet under their pair forces with ``md_steps``
sub-steps, the solvent streams, and SRD particles that entered a colloid are bounced off its
path (slip or no-slip) with the exchanged momentum given to the colloid.

Total linear momentum is conserved to rounding. Angular momentum is exchanged exactly at the
colloid surfaces, but the standard SRD collision (rotation of relative velocities in a cell)
does not conserve it; with ``srd.angular_momentum`` (SRD+a, Noguchi & Gompper, PRE 78, 016706
(2008)) every cell does, and without pair forces the whole suspension keeps it up to the
periodic image terms (tests/srd/test_angular_momentum.py). Collision cells cut by colloids get
virtual particles moving with the colloid (``virtual=True``: cell sums for the standard rule,
point particles inside the colloid for SRD+a), whose impulse goes to the colloid.

Lees–Edwards boxes (a box with ``shear_rate``): everything that meets through the sheared z
boundary meets the other's image, displaced by delta(t) along x and moving U = gamma_dot Lz
faster — pair forces, bounces, the colloid map and the virtual particles of cut cells; a
colloid leaving through z = Lz (0) re-enters at z - Lz (+ Lz), x - delta (+ delta), with
v_x - U (+ U) at the end of the SRD step. The coupling's share of the momentum flux Pi_xz (the
bounces' sum of z dp_x, the pair virial, the virtual particles' exchange, the colloids' kinetic
flux) is collected for :class:`nanorheo.analysis.viscosity.LeesEdwardsViscosity`.
"""

from __future__ import annotations

import math
import warnings

import numpy as np

from nanorheo.core import rng
from nanorheo.core.errors import SimulationError, require
from nanorheo.core.state import State
from nanorheo.force.pair import Pair
from nanorheo.md import methods
from nanorheo.md.build import check_no_overlap
from nanorheo.md.integrator import Integrator as MDIntegrator
from nanorheo.operation import Integrator
from nanorheo.srd._colloid_kernels import (
    VIRTUAL_CELL_BITS,
    compact_virtual,
    midpoint_virtual,
    take_virtual_impulse,
    virtual_cells,
    virtual_particles,
)
from nanorheo.srd._kernels import virtual_impulse
from nanorheo.srd.colloids import RULES, BounceWork, bounce_back
from nanorheo.srd.integrator import SRDIntegrator

#: the default virtual-particle density / M for colloids (docs/colloids.md, "Surface
#: coupling"), and the largest accepted
VIRTUAL_DENSITY_RATIO = 3.0
MAX_VIRTUAL_DENSITY_RATIO = 20.0
#: the default colloid velocity-Verlet sub-steps per SRD step, and the most accepted
MD_STEPS, MAX_MD_STEPS = 4, 1000


class ColloidSRDIntegrator(Integrator):
    """SRD solvent (``srd``) plus colloids (``colloids``), stepped together.

    Parameters
    ----------
    srd : the solvent integrator; its dt is the SRD step (collision every step).
    colloids : the spheres, a State of continuous positions
        (:func:`nanorheo.srd.colloids.colloid_state`).
    potential : colloid–colloid pair force (:mod:`nanorheo.force`, with its neighbour list),
        or None for non-interacting colloids.
    md_steps : velocity-Verlet sub-steps of the colloids per SRD step (an
        :class:`nanorheo.md.Integrator` with :class:`~nanorheo.md.methods.NVE`).
    rule : ``"no-slip"`` (stochastic), ``"bounce-back"`` (deterministic no-slip) or ``"slip"``.
    inside : what to do with SRD particles left inside a colloid: ``"push-out"``, ``"warn"``,
        ``"error"``.
    virtual : fill the parts of collision cells covered by colloids with virtual particles
        moving with the colloid surface (at kT), ``virtual_density_ratio`` x M per full cell;
        their collision impulse goes to the colloid.
    virtual_density_ratio : density of the virtual particles / the solvent's M (1: Lamura et
        al.'s M per full cell). Larger values couple the surface more strongly to the fluid;
        3 gives Stokes' drag within 10 % at R = 2 and 4 a0 (docs/colloids.md, "Surface
        coupling"). It also sets the SRD+a point virtual particles, whose exchange stays
        explicit (not measured at 3).
    """

    name = "integrator"

    def __init__(self, srd: SRDIntegrator, colloids: State,
                 potential: Pair | None = None, md_steps: int = MD_STEPS,
                 rule: str = "no-slip", inside: str = "push-out", virtual: bool = True,
                 virtual_density_ratio: float = VIRTUAL_DENSITY_RATIO):
        require(srd.collision_period == 1, "srd.collision_period", srd.collision_period,
                "must be 1 with colloids")
        require(srd.walls is None, "srd.walls", srd.walls, "are not supported with colloids")
        require(int(md_steps) >= 1, "colloids.md_steps", md_steps, "must be an integer >= 1")
        require(rule in RULES, "colloids.rule", rule, f"must be one of {list(RULES)}")
        require(not (rule == "slip" and virtual and srd.angular_momentum), "colloids.virtual",
                virtual, "must be false for slip colloids with srd.angular_momentum (their "
                "normal-only exchange is built for the standard collision; in SRD+a it lowered the "
                "friction: docs/colloids.md)")
        require(0.0 < float(virtual_density_ratio) <= MAX_VIRTUAL_DENSITY_RATIO,
                "colloids.virtual_density_ratio", virtual_density_ratio,
                f"must be in (0, {MAX_VIRTUAL_DENSITY_RATIO:g}]")
        self.srd, self.colloids, self.potential = srd, colloids, potential
        self.virtual_density_ratio = float(virtual_density_ratio)
        self._bounce_work = BounceWork()
        self._vp_work = None  # slot arrays of the SRD+a virtual point particles, reused
        self.md_steps, self.rule, self.inside = int(md_steps), rule, inside
        self.virtual = bool(virtual)
        #: colloids whose velocity an updater imposes (PulledColloid): infinitely heavy in the
        #: implicit exchange
        self.held = np.zeros(colloids.N, dtype=bool)
        #: no-slip rules: the virtual particles move with the colloid's midpoint velocity of
        #: their exchange (:meth:`midpoint_exchange`); False: with its velocity before it
        #: (explicit: the colloid runs hot, docs/colloids.md)
        self.implicit_exchange = rule != "slip"
        self.dt = srd.dt
        self.bounces = 0
        self.pushed = 0
        #: Lees–Edwards: sum over SRD steps of the bounces' and the pair forces' share of
        #: Pi_xz V dt [mass length^2/time], and the number of steps summed
        self.coupling_stress_sum = 0.0
        self.coupling_steps = 0
        #: the colloids' MD: velocity Verlet of md_steps sub-steps per SRD step
        self.md = MDIntegrator(self.dt / self.md_steps, methods=[methods.NVE()],
                               forces=[] if potential is None else [potential],
                               stop_overlap=None)
        #: sum over SRD steps of the pair forces' virial (windowed) times dt [mass length^2/time
        #: per the windows' weight], and the number of steps summed
        self.pair_stress_sum = 0.0
        self.pair_stress_steps = 0
        #: Lees–Edwards: net passes of each colloid upwards through z = Lz (each took U from
        #: its v_x; x and y stay unwrapped)
        self.z_crossings = np.zeros(colloids.N, dtype=np.int64)
        self._box = None  # set by attach

    @property
    def stress_windows(self) -> np.ndarray | None:
        """z windows (W, 3) of (lo, hi, weight) for the pair stress (None: the whole box); a
        Müller-Plathe run sets its two branches (:func:`nanorheo.analysis.viscosity.
        branch_windows`)."""
        return self.md.stress_windows

    @stress_windows.setter
    def stress_windows(self, windows: np.ndarray | None) -> None:
        self.md.stress_windows = windows

    @property
    def nlist(self):
        """The colloids' neighbour list (None without a potential)."""
        return self.md.nlist

    @property
    def closest(self) -> float:
        """The smallest colloid centre distance / (a_i + a_j) of any force computation so far
        (< 1: overlapping cores)."""
        return self.md.closest

    def attach(self, sim) -> None:
        self.srd.attach(sim)
        box = sim.state.box
        col = self.colloids
        require(self.stress_windows is None or not box.sheared,
                "stress_windows", "set", "must be None in a Lees–Edwards box (its pair stress "
                "is the whole box's)")
        if self.rule == "slip" and not self.srd.angular_momentum:
            warnings.warn("slip colloids with the standard collision: their friction comes out "
                          "~19 % low at R = 2 a0 (the collision does not keep angular momentum; "
                          "Theers et al., PRE 93, 032604 (2016)); with srd.angular_momentum = "
                          "true, srd.thermostat = 'mbs' and colloids.virtual = false it is "
                          "6 % low at R = 2 a0 (drag 0.94, D 0.94; docs/colloids.md)",
                          stacklevel=2)
        srd = self.srd
        lam = srd.dt * (srd.kT / sim.state.species[0].mass) ** 0.5 / srd.a0
        if srd.angular_momentum and srd.thermostat == "rescale" and lam < 0.5:
            warnings.warn(f"srd.thermostat = 'rescale' with srd.angular_momentum at "
                          f"srd.mean_free_path = {lam:g} < 0.5: the velocities are not "
                          "Maxwellian there and colloids run cold (a slip colloid 10 % at 0.1); "
                          "use 'mbs' (docs/srd.md)", stacklevel=2)
        if self.rule == "slip" and lam >= 0.5:
            warnings.warn(f"slip colloids at srd.mean_free_path = {lam:g} >= 0.5: their friction "
                          "falls with the Knudsen number lambda/R (SRD+a, R = 2 a0: ~0.75 of "
                          "Stokes' at 0.6, ~0.92 at 0.05-0.3; docs/colloids.md)",
                          stacklevel=2)
        if float(col.radius.min()) < self.srd.a0:
            warnings.warn(f"colloid radius {col.radius.min():g} < a0 = {self.srd.a0:g}: the "
                          "hydrodynamics of a colloid smaller than a collision cell is not "
                          "resolved (the report uses a0 = R/2)", stacklevel=2)
        if sim.timestep == 0:  # a start, not a restart: soft potentials allow overlaps later
            check_no_overlap(col.positions - box.lengths * np.floor(col.positions / box.lengths),
                             col.radius, box)
        self._box = box
        self._seed = sim.seed
        self._density = sim.state.N * self.srd.a0**3 / box.volume / (
            1.0 - 4.0 / 3.0 * np.pi * float((col.radius**3).sum()) / box.volume)
        #: virtual particles per a0^3 of the covered parts of cut cells
        self._virtual_density = self._density * self.virtual_density_ratio
        if self.virtual:
            self.srd.virtual_source = self
        self._kT = self.srd.kT
        col.box = box
        box.set_time(sim.timestep * self.dt)
        self.md.bind(col, sim.timestep)

    @property
    def _le_u(self) -> float:
        """U = gamma_dot Lz [length/time] of a Lees–Edwards box (0 without)."""
        return self._box.shear_velocity if self._box.sheared else 0.0

    @property
    def forces(self) -> np.ndarray:
        """Pair forces on the colloids (n, 3) [force]."""
        return self.md.forces

    @property
    def potential_energy(self) -> float:
        return self.md.potential_energy

    def virtual_sums(self, timestep: int, shift: np.ndarray, grid):
        """Virtual particles of the cells cut by colloids at the start of the step (the SRD
        collision's grid): flat cells (K,) and sums (K, 4) of momentum/m and count."""
        col, L = self.colloids, self._box.lengths
        a0 = self.srd.a0
        max_cells = (math.ceil(2 * float(col.radius.max()) / a0) + 1) ** 3  # bounding box
        delta = self._box.offset_at(timestep * self.dt)
        c = self._box.wrapped(self._c0, delta)
        cells, sums, lever, frame = virtual_cells(
            c, self._v0, self._w0, col.radius, a0, np.asarray(shift, float),
            np.array(grid.layers, dtype=np.int64), self._virtual_density,
            self._kT / self._srd_mass,
            rng.key(self._seed, timestep, rng.STREAM_VIRTUAL), 3, max_cells, delta, self._le_u)
        flat, used_sums, self._v_owner, self._v_lever, v_frame, self._v_first = \
            compact_virtual(cells, sums, lever, frame)
        # the z of each cut cell's colloid (image) in the frame of the cell's particles
        self._v_z = c[self._v_owner, 2] + v_frame * L[2]
        return flat, used_sums

    def virtual_particles(self, timestep: int, shift: np.ndarray, grid):
        """Point virtual particles inside the colloids at the start of the step, for the SRD+a
        collision (:func:`nanorheo.srd._colloid_kernels.virtual_particles`): positions and
        velocities (K, 3) in colloid order; their owners and levers are kept for
        :meth:`take_impulse`."""
        col, L = self.colloids, self._box.lengths
        a0 = self.srd.a0
        span = int(math.floor(2 * float(col.radius.max()) / a0)) + 2
        require(span**3 <= 1 << VIRTUAL_CELL_BITS, "colloids.radius", float(col.radius.max()),
                f"must be < {(1 << VIRTUAL_CELL_BITS) ** (1 / 3) / 2 - 1:.0f} a0 with SRD+a")
        slots = span**3 * (int(self._virtual_density) + 1)
        nc = len(col.radius)
        if self._vp_work is None or self._vp_work[0].shape != (nc, slots, 3):
            # (pos, vel, lever); every used slot is written each step, the rest never read
            self._vp_work = tuple(np.empty((nc, slots, 3)) for _ in range(3))
        pos, vel, lever = self._vp_work
        used = np.empty(nc, dtype=np.int64)
        virtual_particles(self._c0 % L, self._v0, self._w0, col.radius, a0,
                          np.asarray(shift, float), L, self._virtual_density,
                          self._kT / self._srd_mass,
                          rng.key(self._seed, timestep, rng.STREAM_VIRTUAL), pos, vel, lever,
                          used)
        assert (used >= 0).all(), "virtual-particle slots overflowed"
        keep = np.arange(slots)[None, :] < used[:, None]
        self._v_owner = np.repeat(np.arange(nc), used)
        self._v_lever = lever[keep]
        return pos[keep], vel[keep]

    def virtual_moment(self, dp: np.ndarray) -> float:
        """The virtual particles' share of sum z dp_x of a collision [velocity length]: minus
        the momentum per unit mass ``dp`` (K, 3) the real particles gained from them, at the
        height of their colloid's centre (in the cell's frame). Added to the real particles'
        sum it makes the collisional momentum flux independent of the origin of z."""
        return -float(dp[:, 0] @ self._v_z)

    @property
    def slip_exchange(self) -> bool:
        """Whether :meth:`take_impulse` keeps only the normal part of the virtual particles'
        exchange (slip colloids) and needs, per cut cell, whether it holds real particles."""
        return self.rule == "slip"

    def take_impulse(self, dp: np.ndarray, has_real: np.ndarray | None = None
                     ) -> np.ndarray | None:
        """The colloids lose the momentum the real particles of their cut cells gained,
        ``dp`` (K, 3). Slip colloids (standard collision: ``has_real`` given) take only its
        part along each cell's surface normal (the lever from the centre to the covered
        part's centroid) and return the rest, (K, 3), for the cell's real particles to give
        back: a slip surface exchanges no tangential momentum with the fluid, and its friction
        and its noise both lie along the normal. In a cell without real particles (``has_real``
        False) the colloids sharing it would only trade momentum along their surfaces; slip
        colloids skip it (its rows sum to zero). Other rules take all of it and return
        None."""
        col = self.colloids
        refund = None
        if self.rule == "slip" and has_real is not None:
            lever = self._v_lever
            norm = np.linalg.norm(lever, axis=1)
            ok = (norm > 0) & has_real
            n = np.divide(lever, norm[:, None], out=np.zeros_like(lever), where=ok[:, None])
            normal = n * np.einsum("kd,kd->k", n, dp)[:, None]  # 0 where not ok
            refund = np.where(ok[:, None], dp - normal, 0.0)
            dp = normal
        take_virtual_impulse(col.velocities, col.angular_velocities, col.masses, col.inertia,
                             self._v_owner, self._v_lever, dp)
        return refund

    def midpoint_exchange(self, data: np.ndarray, counts: np.ndarray, cells: np.ndarray,
                          sums: np.ndarray, dp: np.ndarray, srd_mass: float) -> None:
        """Let the virtual particles of the cut cells move with their colloid's midpoint
        velocity of the exchange (:func:`nanorheo.srd._colloid_kernels.midpoint_virtual`),
        in place: ``sums``, the cut cells' records in ``data`` and ``dp`` (K, 3), the
        momentum per unit mass the real particles gained, recomputed from them."""
        if len(cells) == 0:
            return
        col = self.colloids
        midpoint_virtual(data, counts, cells, sums, dp, self._v_first, self._v_lever, col.masses,
                         col.inertia, self.held, srd_mass)
        virtual_impulse(data, cells, sums, dp)

    def advance(self, sim, timestep: int) -> None:
        col = self.colloids
        c0 = col.positions.copy()
        self._c0, self._v0 = c0, col.velocities.copy()
        self._w0 = col.angular_velocities.copy()
        self._srd_mass = sim.state.species[0].mass
        h = self.dt / self.md_steps
        t0 = timestep * self.dt
        box = self._box
        sheared = box.sheared
        pair_virial = 0.0
        # the collision at the start of the step (the colloids take their virtual particles'
        # impulses now and move with them through the step), then the MD sub-steps, then the
        # solvent streams and bounces off the colloids' paths
        self.srd.collide(sim, timestep)
        md = self.md
        md.select(col)  # the masses may have changed (a pulled colloid is held)
        for k in range(self.md_steps):
            md.step(col, t0 + (k + 1) * h, timestep)
            pair_virial += h * md.virial_xz
        self.pair_stress_sum += pair_virial
        self.pair_stress_steps += 1
        self._check_step(col.positions - c0, timestep)
        self.srd.stream(sim, timestep)
        delta_end = box.set_time(t0 + self.dt)
        stats = bounce_back(sim.state, col, c0, self.dt, self.rule, self._kT, self._seed,
                            timestep, inside=self.inside, work=self._bounce_work)
        self.bounces += stats.bounces
        self.pushed += stats.pushed
        if sheared:
            self._remap_colloids(delta_end, self._le_u)
            self.coupling_stress_sum += stats.virial_xz + pair_virial
            self.coupling_steps += 1
        if stats.bounces or stats.pushed or sheared:
            self.srd.positions_changed(stats.moved)
            md.compute_forces(col, timestep)  # the bounce moved the colloids a little

    def _check_step(self, moved: np.ndarray, timestep: int) -> None:
        """Stop before the solvent meets a colloid that moved more than its radius (or to
        NaN) in one SRD step: the bounce-back geometry assumes small steps, and what follows
        such a step is an MD blow-up, not a trajectory."""
        d2 = np.einsum("ij,ij->i", moved, moved)
        bad = ~(d2 <= self.colloids.radius**2)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise SimulationError(
                f"step {timestep}: colloid {i} moved {math.sqrt(d2[i]):.4g} in one SRD step, "
                f"more than its radius {self.colloids.radius[i]:g} (an MD blow-up: lower "
                "srd.mean_free_path, raise colloids.md_steps or soften the potential)")

    def _remap_colloids(self, delta: float, le_u: float) -> None:
        """Colloids that left through the sheared z boundary re-enter in the image frame:
        z - f Lz, x - f delta, v_x - f U for f passes upwards (x, y stay unwrapped)."""
        col, lz = self.colloids, self._box.Lz
        f = np.floor(col.positions[:, 2] / lz)
        if f.any():
            col.positions[:, 2] -= f * lz
            col.positions[:, 0] -= f * delta
            col.velocities[:, 0] -= f * le_u
            self.z_crossings += f.astype(np.int64)

    def colloid_kinetic_flux(self, shear_rate: float, dt: float) -> float:
        """sum M (V_x - gamma_dot (z_mid - Lz/2)) V_z [mass length^2/time^2] of the colloids:
        their kinetic share of Pi_xz V, the flow taken at the middle of the last step,
        z_mid = z - V_z dt/2 (as for the solvent)."""
        col, lz = self.colloids, self._box.Lz
        v = col.velocities
        mid = col.positions[:, 2] - 0.5 * dt * v[:, 2]
        return float((col.masses * (v[:, 0] - shear_rate * (mid - 0.5 * lz))) @ v[:, 2])

    def state_dict(self) -> dict:
        c = self.colloids
        return {**{f"srd_{k}": v for k, v in self.srd.state_dict().items()},
                "positions": c.positions.copy(), "velocities": c.velocities.copy(),
                "angular_velocities": c.angular_velocities.copy(), "bounces": self.bounces,
                "pushed": self.pushed, "coupling_stress_sum": self.coupling_stress_sum,
                "coupling_steps": self.coupling_steps, "delta": self._box.shear_offset,
                "pair_stress_sum": self.pair_stress_sum,
                "pair_stress_steps": self.pair_stress_steps,
                "z_crossings": self.z_crossings.copy(), "closest": self.closest}

    def load_state_dict(self, state: dict) -> None:
        self.srd.load_state_dict({k[4:]: v for k, v in state.items() if k.startswith("srd_")})
        c = self.colloids
        c.positions = np.array(state["positions"], dtype=np.float64)
        c.velocities = np.array(state["velocities"], dtype=np.float64)
        c.angular_velocities = np.array(state["angular_velocities"], dtype=np.float64)
        self.bounces, self.pushed = int(state["bounces"]), int(state["pushed"])
        self.coupling_stress_sum = float(state.get("coupling_stress_sum", 0.0))
        self.coupling_steps = int(state.get("coupling_steps", 0))
        self.pair_stress_sum = float(state.get("pair_stress_sum", 0.0))
        self.pair_stress_steps = int(state.get("pair_stress_steps", 0))
        self.z_crossings = np.array(state.get("z_crossings", np.zeros_like(self.z_crossings)),
                                    dtype=np.int64)
        self.srd.positions_changed()
        self.md.closest = float(state.get("closest", self.md.closest))
        if self._box is not None:  # loaded into an attached run (else attach computes them)
            self._box.shear_offset = float(state.get("delta", 0.0))
            self.md.compute_forces(c)
