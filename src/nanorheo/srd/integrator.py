"""The SRD integrator: stream every step, collide every ``collision_period`` steps."""

from __future__ import annotations

import math

import numpy as np

from nanorheo.core import _kernels as core_kernels
from nanorheo.core import rng
from nanorheo.core.cells import CellGrid
from nanorheo.core.errors import require
from nanorheo.operation import Integrator
from nanorheo.srd import _angular_kernels, _kernels
from nanorheo.srd.walls import Walls

COLLISION_RULES = {"random-axis": _kernels.RULE_RANDOM_AXIS, "lammps": _kernels.RULE_LAMMPS}
THERMOSTATS = {"none": _kernels.THERMO_NONE, "mbs": _kernels.THERMO_MBS,
               "rescale": _kernels.THERMO_RESCALE}


class SRDIntegrator(Integrator):
    """Stochastic Rotation Dynamics of point particles of equal mass.

    Every ``collision_period`` steps, at the start of the step: shift the cell grid by a random
    vector in [-a0/2, a0/2)^3 (if ``shift``), and in each cell rotate the velocities relative to
    the cell mean by the collision ``rule``, then apply the cell ``thermostat``. Every step then
    streams x += v dt (collide-then-stream, as LAMMPS ``fix srd``). Before every
    ``sort_every``-th collision (the first included) the particles are reordered by cell for
    memory locality.

    A collision is three passes (see ``nanorheo.srd._kernels``): per-particle scatter-add of
    cell sums over a fixed split of the particles (thread-count independent), per-cell mean
    velocity and rotation, then per particle rotate, stream and bin for the next collision.

    Parameters
    ----------
    dt : streaming time step [time]; the SRD (collision) time step is ``dt * collision_period``.
    a0 : collision cell size [length]; the box must hold a whole number of cells.
    rule : ``"random-axis"`` (angle alpha about a random axis) or ``"lammps"`` (+-90 degrees
        about a random Cartesian axis, as LAMMPS ``fix srd``).
    alpha : rotation angle [degrees], random-axis rule only.
    shift : random grid shift (needed for Galilean invariance when lambda < a0/2).
    thermostat : ``"none"``, ``"mbs"`` (Maxwell–Boltzmann cell scaling), ``"rescale"``.
    kT : thermostat temperature [energy].
    walls : no-slip walls at z = 0 and z = Lz (Couette flow).
    Lees–Edwards boundaries (:mod:`nanorheo.srd.lees_edwards`) come from the box: a State whose
    ``box.shear_rate`` is non-zero is sheared (``sheared`` after attaching).
    stress_every : with Lees–Edwards, add the collisional momentum flux of every
        ``stress_every``-th collision to ``stress_sum`` (0: never; default 1, every
        collision: successive collisions' stresses are nearly uncorrelated, so each sample
        adds information; docs/colloids.md, "Parameters and defaults").
    angular_momentum : the angular-momentum-conserving collision (SRD+a,
        :mod:`nanorheo.srd._angular_kernels`): each cell keeps its angular momentum as well;
        periodic boxes only (no walls, no Lees–Edwards), thermostat ``"none"``, ``"mbs"`` or
        ``"rescale"`` (of the velocities relative to the cell's rigid motion; ``"mbs"`` keeps
        them Maxwellian, ``"rescale"`` does not at small lambda: docs/srd.md).
    """

    def __init__(self, dt: float, a0: float = 1.0, rule: str = "random-axis",
                 alpha: float = 90.0, shift: bool = True, thermostat: str = "none",
                 kT: float = 1.0, collision_period: int = 1, sort_every: int = 20,
                 walls: Walls | None = None,
                 stress_every: int = 1, angular_momentum: bool = False):
        require(dt > 0 and math.isfinite(dt), "srd.dt", dt, "must be > 0")
        require(a0 > 0, "srd.a0", a0, "must be > 0")
        require(rule in COLLISION_RULES, "srd.rule", rule,
                f"must be one of {list(COLLISION_RULES)}")
        require(0 < alpha <= 180, "srd.alpha", alpha, "must be in (0, 180] degrees")
        require(rule != "lammps" or alpha == 90.0, "srd.alpha", alpha,
                "must be 90 for the lammps rule")
        require(thermostat in THERMOSTATS, "srd.thermostat", thermostat,
                f"must be one of {list(THERMOSTATS)}")
        require(kT > 0, "srd.kT", kT, "must be > 0")
        require(int(collision_period) >= 1, "srd.collision_period", collision_period,
                "must be an integer >= 1")
        require(int(sort_every) >= 0, "srd.sort_every", sort_every,
                "must be an integer >= 0 (0: never sort)")
        self.dt, self.a0, self.rule, self.alpha = float(dt), float(a0), rule, float(alpha)
        self.shift, self.thermostat, self.kT = bool(shift), thermostat, float(kT)
        self.collision_period, self.sort_every = int(collision_period), int(sort_every)
        require(walls is None or self.collision_period == 1, "srd.collision_period",
                collision_period, "must be 1 with walls")
        self.walls = walls
        require(int(stress_every) >= 0, "srd.stress_every", stress_every, "must be >= 0")
        self.stress_every = int(stress_every)
        self.angular_momentum = bool(angular_momentum)
        if self.angular_momentum:
            require(walls is None, "srd.angular_momentum", True,
                    "needs a periodic box (no walls, no Lees–Edwards shear)")
        #: Lees–Edwards boundaries (the box's shear rate is non-zero), set by attach
        self.sheared = False
        #: sum of the collisional momentum flux Pi_xz [m/(a0 tau^2)] over ``stress_samples``
        #: sampled collisions (Lees–Edwards)
        self.stress_sum = 0.0
        self.stress_samples = 0
        self._le: np.ndarray | None = None  # image flags (Lees–Edwards only)
        #: optional provider of virtual particles in cells cut by obstacles (colloids), with
        #: ``virtual_sums(timestep, shift, grid) -> (cells, sums)``, ``take_impulse(dp,
        #: has_real=None) -> refund | None`` (``has_real`` per cell when ``slip_exchange``:
        #: the refund goes back to the cells' real particles), ``slip_exchange``,
        #: ``implicit_exchange`` with ``midpoint_exchange(data, counts, cells, sums, dp,
        #: mass)`` (moves the virtual particles to the source's midpoint velocity and
        #: recomputes dp) and ``virtual_moment(dp)`` (their share of the collisional stress,
        #: Lees–Edwards); for
        #: SRD+a ``virtual_particles(timestep, shift, grid) -> (positions, velocities)``
        self.virtual_source = None
        #: x-momentum per unit mass given to the fluid by the top minus the bottom wall, folded
        #: from bounce-backs (per particle, ``_bounce_dp``) and wall-cell collisions
        self._wall_dp = np.zeros(1)
        self._bounce_dp = np.zeros(0)
        self.grid: CellGrid | None = None
        self._binned_for = -1
        self._binned_positions: np.ndarray | None = None
        self.collisions = 0
        self._collided = -1  # the step whose collision half ran last
        self._spare: np.ndarray | None = None
        self._rule = COLLISION_RULES[rule]
        self._thermo = THERMOSTATS[thermostat]
        a = math.radians(self.alpha)
        self._cos_a, self._sin_a = math.cos(a), math.sin(a)
        self._cell = np.empty(0, dtype=np.int32)
        self._partial = np.zeros((0, 0, 4))
        self._data = np.empty((0, _kernels.CELL_DATA_COLS))
        self._moments = np.empty((0, _angular_kernels.MOMENT_COLS))
        self._records = np.empty((0, _angular_kernels.RECORD_COLS))

    @property
    def srd_dt(self) -> float:
        """Time between collisions [time]."""
        return self.dt * self.collision_period

    def attach(self, sim) -> None:
        state = sim.state
        self.grid = CellGrid(state.box, self.a0, walls_z=self.walls is not None)
        require(len(state.species) == 1, "state.species", [s.name for s in state.species],
                "the SRD integrator needs a single species of equal masses")
        self._mass = state.species[0].mass
        self._L = state.box.lengths.copy()
        self._box = state.box
        self.sheared = state.box.sheared
        if self.sheared:
            require(self.walls is None and self.collision_period == 1, "shear.method",
                    "lees-edwards", "needs no walls and srd.collision_period = 1")
            require(not self.angular_momentum, "srd.angular_momentum", True,
                    "needs a periodic box (no walls, no Lees–Edwards shear)")
        self._seed = sim.seed
        self._binned_for = -1  # the step whose collision cells self._cell holds
        self._binned_positions = None  # ... for this positions array

    def grid_shift(self, timestep: int) -> np.ndarray:
        """The grid shift [length] (3,) of the collision at the start of step ``timestep``."""
        if not self.shift:
            return np.zeros(3)
        u = np.empty(3)
        rng.fill_uniform(self._seed, timestep, rng.STREAM_GRID_SHIFT, u)
        return (u - 0.5) * self.a0

    def collides(self, timestep: int) -> bool:
        """Whether step ``timestep`` starts with a collision."""
        return timestep % self.collision_period == 0

    def _ensure_buffers(self, n: int) -> None:
        """(Re)allocate the work arrays for ``n`` particles and the current thread count."""
        ncells = self.grid.ncells
        if self._cell.shape[0] != n:
            require(n < 2**31, "particles", n, "must be < 2**31")
            self._cell = np.empty(n, dtype=np.int32)
            self._binned_for = -1
        if self._partial.shape[1] != ncells:
            # zero on entry is an invariant of the kernels (they zero what they used); pages
            # of cells a chunk never touches are never mapped (calloc)
            self._partial = np.zeros((_kernels.SUM_CHUNKS, ncells, 4))
            nblocks = (ncells + _kernels._BLOCK - 1) // _kernels._BLOCK
            self._touched = np.zeros((_kernels.SUM_CHUNKS, nblocks), dtype=np.uint8)
        if self._data.shape[0] != ncells:
            self._data = _kernels.cell_data_array(ncells)
            self._counts = np.empty(ncells, dtype=np.int32)
            self._block_max = np.zeros((ncells + _kernels._BLOCK - 1) // _kernels._BLOCK,
                                       dtype=np.int32)
            nxy = self.grid.layers[0] * self.grid.layers[1]
            self._ubar = np.zeros((2, nxy if self.walls is not None else 0, 3))
        if self.angular_momentum and self._moments.shape[0] != ncells:
            self._moments = np.empty((ncells, _angular_kernels.MOMENT_COLS))
            self._records = np.empty((ncells, _angular_kernels.RECORD_COLS))
        if self.walls is not None and self._bounce_dp.shape[0] != n:
            self._bounce_dp = np.zeros(n)
        if self.sheared and (self._le is None or self._le.shape[0] != n):
            self._le = np.zeros(n, dtype=np.int8)
            self._binned_for = -1

    def _offsets(self, timestep: int) -> tuple[float, float, float]:
        """Binning offsets of the grid of the collision at ``timestep``."""
        return self.grid.offsets(self.grid_shift(timestep) if self.shift else None)

    def _le_frame(self, timestep: int) -> tuple[float, float]:
        """(U, delta) of the Lees–Edwards images at the start of ``timestep`` ((0, 0) without)."""
        if not self.sheared:
            return 0.0, 0.0
        return self._box.shear_velocity, self._box.offset_at(timestep * self.dt)

    def _bin(self, st, timestep: int) -> None:
        """Cells (and Lees–Edwards image flags) of ``timestep``'s collision, afresh."""
        ox, oy, oz = self._offsets(timestep)
        inv_a0, tab = 1.0 / self.a0, self.grid.tables
        if not self.sheared:
            core_kernels.bin_cells(st.positions, inv_a0, ox, oy, oz, tab, self._cell)
        else:
            _kernels.le_bin_cells(st.positions, inv_a0, ox, oy, oz, tab, self._L[0],
                                  self.grid.shape[2], self._le_frame(timestep)[1], self._cell,
                                  self._le)
        self._binned_for, self._binned_positions = timestep, st.positions

    def _cells_valid(self, st, timestep: int) -> bool:
        """Whether ``_cell`` holds the cells of ``timestep``'s collision for these positions."""
        return (self._binned_for == timestep and self._binned_positions is st.positions
                and self._cell.shape[0] == st.N)

    def advance(self, sim, timestep: int) -> None:
        """Step ``timestep``: collide (if due), then stream; bin for the next collision.

        The cells of a collision are those of the positions at the start of the step in the grid
        shifted by ``grid_shift(timestep)``; they are computed while streaming the step before
        (fused kernel), or afresh when the positions array changed in between (start,
        restart). Velocities are read at collision time, so updaters may change them.
        """
        if self.collides(timestep):
            self.collide(sim, timestep)
        self.stream(sim, timestep)
        if self.sheared:
            self._box.set_time((timestep + 1) * self.dt)

    def collide(self, sim, timestep: int) -> None:
        """The collision half of step ``timestep`` (which must collide): the cell records, the
        virtual particles' impulses to their source (colloids) and the stress samples. The
        velocities change in :meth:`stream` (plain rule: fused with streaming), or here (SRD+a).
        Between the two halves only the virtual source's own state may change (a coupled
        integrator moves its colloids there, after they took the impulse at the collision)."""
        st = sim.state
        self._ensure_buffers(st.N)
        if not self._cells_valid(st, timestep):
            self._bin(st, timestep)
        if self.sort_every and self.collisions % self.sort_every == 0:
            self.sort_by_cell(st)  # by this collision's cells (counted in collisions: restarts)
            if self.sheared:  # the image flags follow the particles
                self._bin(st, timestep)
        self._collided = timestep
        if self.angular_momentum:
            self._collide_angular(st, timestep)
            return
        vsrc = self.virtual_source
        le_u, _ = self._le_frame(timestep)
        if vsrc is not None:  # virtual particles of cells cut by colloids join the cell sums
            v_cells, v_sums = vsrc.virtual_sums(timestep, self.grid_shift(timestep), self.grid)
            _kernels.add_cell_sums(self._partial, self._touched, v_cells, v_sums)
        wall_m, nxy, jb, jt = self._wall_layers(timestep)
        w = self.walls
        u_bot, u_top = (w.u_bottom, w.u_top) if w is not None else (0.0, 0.0)
        _kernels.collide_cells(
            st.velocities, self._cell, self._partial, self._touched, self._counts,
            self._data, self._block_max,
            rng.key(self._seed, timestep, rng.STREAM_ROTATION),
            rng.key(self._seed, timestep, rng.STREAM_THERMOSTAT), self._rule, self._cos_a,
            self._sin_a, self._thermo, self.kT / self._mass, wall_m, nxy, jb, jt, u_bot, u_top,
            rng.key(self._seed, timestep, rng.STREAM_WALL), self._ubar, self._wall_dp,
            self._le, le_u)
        if vsrc is not None:  # what the real particles gained, the colloids lose
            dp = np.empty((len(v_cells), 3))
            _kernels.virtual_impulse(self._data, v_cells, v_sums, dp)
            if vsrc.slip_exchange:  # the part the colloids do not take stays in the cells
                n_real = _kernels.real_counts(self._counts, v_cells, v_sums)
                refund = vsrc.take_impulse(self._mass * dp, n_real > 0.5) / self._mass
                _kernels.shift_cells(self._data, v_cells, n_real, refund)
                dp -= refund
            else:
                if vsrc.implicit_exchange:
                    vsrc.midpoint_exchange(self._data, self._counts, v_cells, v_sums, dp,
                                           self._mass)
                vsrc.take_impulse(self._mass * dp)
        if self.sheared and self.stress_every and \
                self.collisions % self.stress_every == 0:
            flux = _kernels.collisional_stress(st.positions, st.velocities, self._cell,
                                               self._data, self._le, le_u, self._L[2],
                                               _kernels.SUM_CHUNKS)
            if vsrc is not None:  # the momentum the virtual particles gave, at their colloids
                flux += vsrc.virtual_moment(dp)
            self.stress_sum += self._mass * flux / (st.box.volume * self.srd_dt)
            self.stress_samples += 1

    def stream(self, sim, timestep: int) -> None:
        """The streaming half of step ``timestep`` (after :meth:`collide` if it collides):
        x += v dt, with the collision's rotation applied on the way (plain rule), and the
        cells of the next collision binned."""
        st = sim.state
        self._ensure_buffers(st.N)
        tab = self.grid.tables
        inv_a0 = 1.0 / self.a0
        collided, collide_next = self.collides(timestep), self.collides(timestep + 1)
        if collided:
            require(self._collided == timestep, "srd step", timestep,
                    "must collide (SRDIntegrator.collide) before it streams")
        if not collided or self.angular_momentum:  # no rotation left to apply on the way
            if not collide_next:
                _kernels.stream(st.positions, st.velocities, st.images, self.dt, self._L)
                if collided:  # SRD+a: the cells are stale now
                    self._binned_for = -1
            else:
                ox, oy, oz = self._offsets(timestep + 1)
                _kernels.stream_and_bin(st.positions, st.velocities, st.images, self.dt,
                                        self._L, inv_a0, ox, oy, oz, tab, self._cell)
                self._binned_for, self._binned_positions = timestep + 1, st.positions
            if collided:
                self.collisions += 1
            return
        le_u, _ = self._le_frame(timestep)
        w = self.walls
        u_bot, u_top = (w.u_bottom, w.u_top) if w is not None else (0.0, 0.0)
        ox, oy, oz = self._offsets(timestep + 1) if collide_next else self.grid.offsets(None)
        lx, ly, lz = self._L
        _kernels.rotate_stream_bin(st.positions, st.velocities, st.images, self._cell,
                                   self._data, self.dt, lx, ly, lz, inv_a0, ox, oy, oz, tab,
                                   w is not None, u_bot, u_top, self._bounce_dp, self._le, le_u,
                                   self._le_frame(timestep + 1)[1])
        # without a collision next step the cells are the unshifted grid's: still good for sorting
        self._binned_for = timestep + 1 if collide_next else -1
        self._binned_positions = st.positions
        self.collisions += 1

    def _collide_angular(self, st, timestep: int) -> None:
        """The SRD+a collision of ``timestep`` (cells valid): velocities change here."""
        inv_a0 = 1.0 / self.a0
        offsets = self._offsets(timestep)
        vsrc, virtual = self.virtual_source, None
        if vsrc is not None:  # point virtual particles inside the colloids join the collision
            xv, vv = vsrc.virtual_particles(timestep, self.grid_shift(timestep), self.grid)
            cv = np.empty(len(xv), dtype=np.int32)
            core_kernels.bin_cells(xv, inv_a0, *offsets, self.grid.tables, cv)
            virtual, v_before = (xv, vv, cv), vv.copy()
        _angular_kernels.collide(
            st.positions, st.velocities, self._cell, inv_a0, offsets, self.a0,
            rng.key(self._seed, timestep, rng.STREAM_ROTATION),
            rng.key(self._seed, timestep, rng.STREAM_THERMOSTAT), self._rule, self._cos_a,
            self._sin_a, self._thermo, self.kT / self._mass, self._moments, self._records,
            virtual)
        if vsrc is not None:  # the colloids gain what their virtual particles gained
            vsrc.take_impulse(self._mass * (v_before - vv))

    def _wall_layers(self, timestep: int) -> tuple[int, int, int, int]:
        """(virtual density, cells per layer, bottom and top wall layers) of a collision.

        The layer of the shifted grid holding z = 0+ is int(1 - s_z/a0) (0 for s_z > 0, 1 for
        s_z < 0), the one holding Lz- is nz more; with s_z = 0 no cell is cut (virtual density 0).
        """
        if self.walls is None or not self.walls.virtual_density:
            return 0, 1, -1, -1
        sz = self.grid_shift(timestep)[2]
        if sz == 0.0:
            return 0, 1, -1, -1
        nxy = self.grid.layers[0] * self.grid.layers[1]
        jb = 0 if sz > 0 else 1
        return int(self.walls.virtual_density), nxy, jb, jb + self.grid.shape[2]

    def wall_momentum(self) -> float:
        """Total x-momentum [m a0/tau] given to the fluid by the top minus the bottom wall so far.

        At steady Couette flow this grows as 2 sigma_xz A t (A = Lx Ly). Summed over fixed
        particle chunks, so it is the same for any thread count.
        """
        if self.walls is None:
            return 0.0
        return self._mass * (float(self._wall_dp[0]) + _fixed_order_sum(self._bounce_dp))

    def sort_by_cell(self, state) -> None:
        """Reorder the particles by cell for memory locality (stable counting sort).

        Sorts by the integrator's current cell array (the next collision's cells) when it belongs
        to these positions, else by the unshifted grid; afterwards ``grid.order``/``grid.start``
        describe that sort. Bit-identity across thread counts does not depend on the order
        (cell sums run over fixed index chunks), but results do change with the order, so the
        sort schedule follows the collision counter, which checkpoints keep.
        """
        g = self.grid
        self._ensure_buffers(state.N)
        if self._binned_positions is not state.positions:
            g.bin_into(state.positions, None, self._cell)
            self._binned_for = -1
        g.sort_cells(self._cell)
        order = g.order
        if self.walls is not None and self._bounce_dp.shape[0] == state.N:
            self._wall_dp[0] += _fixed_order_sum(self._bounce_dp)  # fold before reordering
            self._bounce_dp[:] = 0.0
        if self._spare is None or self._spare.shape != state.positions.shape:
            self._spare = np.empty_like(state.positions)
        for name in ("positions", "velocities"):
            old = getattr(state, name)
            core_kernels.gather_rows(old, order, self._spare)
            setattr(state, name, self._spare)
            self._spare = old
        # the integer columns are permuted in place through the spare buffer (no allocation)
        n = state.N
        flat = self._spare.reshape(-1)
        for name, tmp in (("images", flat.view(np.int32)[:3 * n].reshape(n, 3)),
                          ("ids", flat.view(np.int64)[:n]), ("typeid", flat.view(np.int32)[:n])):
            arr = getattr(state, name)
            if arr.dtype != tmp.dtype:  # not the documented dtypes: fall back to numpy
                setattr(state, name, np.ascontiguousarray(arr[order]))
                continue
            if arr.ndim == 2:
                core_kernels.gather_rows(arr, order, tmp)
            else:
                core_kernels.gather(arr, order, tmp)
            arr[...] = tmp
        # the sorted cells, as a gather (faster than filling from ``g.start``: no branch per cell)
        tmp = flat.view(np.int32)[:n]
        core_kernels.gather(self._cell, order, tmp)
        self._cell[...] = tmp
        self._binned_positions = state.positions

    def positions_changed(self, moved: np.ndarray | None = None) -> None:
        """Tell the integrator that particle positions were moved outside its kernels (e.g.
        bounced off colloids): the particles ``moved`` (indices; None: any) get their cells
        for the next collision again, or all are binned afresh at the next collision."""
        cells_valid = self._binned_for >= 0 and not self.sheared
        if moved is None or not cells_valid or self._binned_positions is None:
            self._binned_for = -1
            return
        ox, oy, oz = self._offsets(self._binned_for)
        core_kernels.bin_subset(self._binned_positions, moved, 1.0 / self.a0, ox, oy, oz,
                                self.grid.tables, self._cell)

    def state_dict(self) -> dict:
        # everything else (cells, sums) is recomputed from the particle arrays
        out = {"collisions": self.collisions}
        if self.sheared:
            out.update(stress_sum=self.stress_sum, stress_samples=self.stress_samples)
        if self.walls is not None:
            out.update(wall_dp=self._wall_dp.copy(), bounce_dp=self._bounce_dp.copy())
        return out

    def load_state_dict(self, state: dict) -> None:
        self.collisions = int(state["collisions"])
        if "stress_sum" in state:  # a sheared run's (loaded before attach sets ``sheared``)
            self.stress_sum = float(state["stress_sum"])
            self.stress_samples = int(state["stress_samples"])
        if self.walls is not None and "wall_dp" in state:
            self._wall_dp = np.array(state["wall_dp"], dtype=np.float64)
            self._bounce_dp = np.array(state["bounce_dp"], dtype=np.float64)


def _fixed_order_sum(x: np.ndarray) -> float:
    """Sum of a 1-D array in 64 fixed chunks, added in order (thread-count independent)."""
    if x.shape[0] == 0:
        return 0.0
    return float(sum(float(part.sum()) for part in np.array_split(x, 64)))
