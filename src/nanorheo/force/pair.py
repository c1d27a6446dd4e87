"""Pair forces as objects, in the manner of hoomd-blue: parameters and cutoffs per type pair.

::

    cell = nlist.Cell(buffer=0.3)
    wca = force.WCAExpand(cell)
    wca.params[("colloid", "colloid")] = dict(epsilon=2.5, sigma=0.5)
    wca.r_cut[("colloid", "colloid")] = 4.06

Each class is one form of :mod:`nanorheo.force.formulas` (energy U(r) and dU/dr at centre
distance r, the radii a_i, a_j of the two types); ``mode = "shift"`` shifts U so that
U(r_cut) = 0 (the force is not shifted); ``tail=True`` (LJ) adds the long-range corrections of
energy and pressure (:meth:`Pair.tail_correction`, LAMMPS ``pair_modify tail yes``). The WCA
forms end where their repulsion does and are never shifted; their ``r_cut`` may be larger than
that range (then it only sizes the list).
"""

from __future__ import annotations

import numpy as np

from nanorheo.core.errors import require
from nanorheo.force import _kernels, formulas

MODES = ("shift", "none")


class TypePairDict(dict):
    """A dict keyed by unordered pairs of type names: ``d[("A", "B")]`` is ``d[("B", "A")]``."""

    def __init__(self, label: str):
        super().__init__()
        self.label = label
        self.version = 0  # bumped on every change, so owners can cache their tables

    @staticmethod
    def key(pair) -> tuple[str, str]:
        require(isinstance(pair, tuple) and len(pair) == 2 and
                all(isinstance(t, str) for t in pair), "type pair", pair,
                "must be a tuple of two type names")
        return tuple(sorted(pair))

    def __setitem__(self, pair, value) -> None:
        self.version += 1
        super().__setitem__(self.key(pair), value)

    def __getitem__(self, pair):
        return super().__getitem__(self.key(pair))

    def __contains__(self, pair) -> bool:
        return super().__contains__(self.key(pair))

    def get(self, pair, default=None):
        return super().get(self.key(pair), default)


class Pair:
    """Base of the pair forces: the form's ``kind`` and parameter names, per-type-pair ``params``
    and ``r_cut`` [length] (``default_r_cut`` for pairs not given), the neighbour list ``nlist``.
    ``closest``: the smallest r / (a_i + a_j) of the last computation (< 1: cores overlap),
    ``closest_index`` the particle where it is (-1: none). ``hard_core``: the form diverges at
    r = a_i + a_j (the integrated colloid forms), so a pair at or inside it is an error."""

    kind: int
    names: tuple[str, ...]
    #: the form ends at :meth:`range` by itself (WCA): never shifted
    finite_range = False
    hard_core = False

    def __init__(self, nlist, default_r_cut: float | None = None, mode: str = "shift",
                 tail: bool = False):
        require(mode in MODES, f"{self.label}.mode", mode, f"must be one of {list(MODES)}")
        require(not tail or type(self).tail_integrals is not Pair.tail_integrals,
                f"{self.label}.tail", tail, "is available for the LJ form only")
        require(default_r_cut is None or default_r_cut > 0, f"{self.label}.default_r_cut",
                default_r_cut, "must be > 0")
        self.nlist, self.mode, self.tail = nlist, mode, bool(tail)
        if hasattr(nlist, "newton"):  # the Newton kernels' forms only
            nlist.newton = nlist.newton and self.kind in _kernels.NEWTON_KINDS
            nlist.sphere_rows = nlist.sphere_rows and self.kind == _kernels.OWNER_KIND
        self.default_r_cut = None if default_r_cut is None else float(default_r_cut)
        self.params = TypePairDict(f"{self.label}.params")
        self.r_cut = TypePairDict(f"{self.label}.r_cut")
        self.closest = np.inf
        self.closest_index = -1
        self._tables = None
        self._tables_key = None

    @property
    def label(self) -> str:
        return type(self).__name__.lower()

    def range(self, p: np.ndarray, ai: float, aj: float) -> float:
        """Centre distance where a finite-range form reaches zero [length]."""
        raise NotImplementedError

    def tail_integrals(self, p: np.ndarray, rc: float) -> tuple[float, float]:
        """(int r^2 U dr, int r^3 dU/dr dr) beyond the cutoff ``rc`` for parameters ``p``."""
        raise NotImplementedError

    def tail_correction(self, typeid: np.ndarray, species, volume: float) -> tuple[float, float]:
        """(energy [energy], pressure [energy/length^3]) of the pairs beyond their cutoffs for
        a uniform fluid (g = 1 there): U = (2 pi / V) sum_ab N_a N_b int r^2 U_ab dr and
        P = -(2 pi / (3 V^2)) sum_ab N_a N_b int r^3 U_ab' dr; (0, 0) without ``tail``."""
        if not self.tail:
            return 0.0, 0.0
        params, rc2, _ = self.tables(species)
        counts = np.bincount(typeid, minlength=len(species)).astype(np.float64)
        energy = virial = 0.0
        for a in range(len(species)):
            for b in range(len(species)):
                if rc2[a, b] > 0.0:
                    iu, iw = self.tail_integrals(params[a, b], float(np.sqrt(rc2[a, b])))
                    energy += counts[a] * counts[b] * iu
                    virial += counts[a] * counts[b] * iw
        return (2.0 * np.pi / volume * energy, -2.0 * np.pi / (3.0 * volume**2) * virial)

    def energy(self, r: float, ai: float, aj: float, pair) -> tuple[float, float]:
        """(U, dU/dr) of one pair at distance ``r``, radii ``ai``, ``aj``, unshifted; ``pair``:
        a type pair of :attr:`params` or a dict of parameters."""
        p = self._vector(pair if isinstance(pair, dict) else self.params[pair], pair)
        return _kernels.pair_energy(self.kind, float(r), float(ai), float(aj), p)

    def _vector(self, params: dict, where) -> np.ndarray:
        require(isinstance(params, dict) and sorted(params) == sorted(self.names),
                f"{self.label}.params[{where}]",
                sorted(params) if isinstance(params, dict) else params,
                f"needs exactly the parameters {list(self.names)}")
        return np.array([float(params[n]) for n in self.names])

    def _cut(self, pair) -> float:
        rc = self.r_cut.get(pair, self.default_r_cut)
        require(rc is not None and rc > 0, f"{self.label}.r_cut[{pair}]", rc,
                "must be given (> 0) for every type pair with parameters")
        return float(rc)

    def tables(self, species) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(params (T, T, P), squared cutoffs (T, T), energy shifts (T, T)) for the types of
        ``species``; a pair without parameters does not interact (cutoff 0)."""
        key = (id(species), len(species), self.params.version, self.r_cut.version,
               self.default_r_cut)
        if self._tables_key == key:
            return self._tables
        t = len(species)
        vectors = {(i, j): self._vector(self.params[(si.name, sj.name)], (si.name, sj.name))
                   for i, si in enumerate(species) for j, sj in enumerate(species)
                   if (si.name, sj.name) in self.params}
        params = np.zeros((t, t, max([len(v) for v in vectors.values()], default=0)))
        rc2 = np.zeros((t, t))
        shift = np.zeros((t, t))
        for i, si in enumerate(species):
            for j, sj in enumerate(species):
                pair = (si.name, sj.name)
                if (i, j) not in vectors:
                    continue
                p = vectors[(i, j)]
                rc = self._cut(pair)
                self.nlist.require(rc, (si.name, sj.name))
                params[i, j, :len(p)] = p
                if self.finite_range:
                    reach = self.range(p, si.radius, sj.radius)
                    require(reach <= rc * (1 + 1e-12), f"{self.label}.r_cut[{pair}]", rc,
                            f"must be >= the range {reach:.6g} of radii {si.radius:g}, "
                            f"{sj.radius:g}")
                    rc = reach
                elif self.mode == "shift":
                    shift[i, j] = _kernels.pair_energy(self.kind, rc, si.radius, sj.radius, p)[0]
                rc2[i, j] = rc * rc
        self._tables, self._tables_key = (params, rc2, shift), key
        return self._tables

    def closest_pair(self, x: np.ndarray, radius: np.ndarray, box) -> tuple[int, int, float]:
        """(i, j, r) of the pair with the smallest r / (a_i + a_j) of the last computation
        (indices into the state; (-1, -1, inf) if none)."""
        i = self.closest_index
        if i < 0:
            return -1, -1, np.inf
        js = self.nlist.row(i)
        d = box.nearest_image(x[i] - x[js])
        r = np.sqrt((d * d).sum(axis=1))
        k = int(np.argmin(r / (radius[i] + radius[js])))
        return int(i), int(js[k]), float(r[k])

    def compute(self, x: np.ndarray, typeid: np.ndarray, radius: np.ndarray, species, box,
                forces: np.ndarray, energy: np.ndarray, virial: np.ndarray,
                windows: np.ndarray | None = None, accumulate: bool = False,
                tensor: np.ndarray | None = None) -> float:
        """Fill (or with ``accumulate`` add to) forces (N, 3), per-particle energies (N,) and
        the per-particle halves of sum_j z_ij F_x,ij (N,) [energy] for wrapped positions ``x``
        in ``box`` (its Lees–Edwards offset included); ``windows`` (W, 3) of (lo, hi, weight)
        along z: the pair flux through those windows instead of the virial
        (:func:`nanorheo.force._kernels.window_length`); ``tensor`` (N, 6): the per-particle
        virial tensor xx, yy, zz, xy, xz, yz as well. The per-particle energies and virials
        are shares whose sums are the system's (half of each pair to each particle; a pair the
        list keeps once with Newton's third law goes whole to its row's particle). Returns
        min r / (a_i + a_j)."""
        params, rc2, shift = self.tables(species)
        self.nlist.update(x, box, typeid, species)
        tensor = _kernels.NO_TENSOR if tensor is None else tensor
        if hasattr(self.nlist, "segment") and windows is None and not box.sheared:
            nl = self.nlist
            radii = np.array([s.radius for s in species])
            if ((rc2 > 0) & ~nl.half).any():  # type pairs kept in both rows
                self.closest, self.closest_index = _kernels.typed_pair_forces(
                    x, box.lengths, typeid, radii, nl.start, nl.segment, nl.neigh, self.kind,
                    params, rc2, shift, forces, energy, virial, accumulate, tensor, nl.half)
            else:
                self.closest, self.closest_index = np.inf, -1
                if not accumulate:
                    for a in (forces, energy, virial, tensor):
                        a.fill(0.0)
            if len(nl.slab_members) or len(nl.owner_groups):  # the vectorised kernels
                xt = np.ascontiguousarray(x.T)  # positions by coordinate
            if len(nl.slab_members):  # the point pairs kept once, with Newton's third law
                _kernels.half_pair_forces(
                    xt, box.lengths, typeid, nl.start, nl.segment,
                    nl.neigh, self.kind, params, rc2, shift, forces, energy, virial, tensor,
                    nl.slab_start, nl.slab_members, max(nl.longest_row, 1))
            if len(nl.owner_groups):  # the sphere-point pairs kept once, in the spheres' rows
                pairs = nl.owner_first[-1]
                pair_f = np.empty((3, pairs))
                sums = np.zeros((len(nl.owner_groups), 12))
                _kernels.owner_colloid_pairs(
                    xt, box.lengths, typeid, radii, nl.start, nl.segment, nl.neigh, params, rc2,
                    shift, nl.owner_groups, nl.owner_first, pair_f[0], pair_f[1], pair_f[2],
                    sums, tensor.shape[0] > 0)
                closest, which = _kernels.owner_apply(
                    typeid, radii, nl.start, nl.segment, nl.neigh, nl.owner_groups,
                    nl.owner_first, pair_f[0], pair_f[1], pair_f[2], sums, forces, energy,
                    virial, tensor)
                if closest < self.closest:
                    self.closest, self.closest_index = closest, which
            return self.closest
        self.closest, self.closest_index = _kernels.pair_forces(
            x, box.lengths, typeid, radius, self.nlist.start, self.nlist.neigh, self.kind,
            params, rc2, shift, forces, energy, float(box.shear_offset), virial,
            _kernels.NO_WINDOWS if windows is None else windows, accumulate, tensor)
        return self.closest


class LJ(Pair):
    """Lennard-Jones 12-6, 4 epsilon [(sigma/r)^12 - (sigma/r)^6] (LAMMPS ``lj/cut``)."""

    kind, names = _kernels.KIND_LJ, ("epsilon", "sigma")

    def tail_integrals(self, p, rc):
        return formulas.lj_tail(p[0], p[1], rc)


class WCA(Pair):
    """Weeks–Chandler–Andersen repulsion of contact distance a_i + a_j + sigma_add: LJ of
    sigma = a_i + a_j + sigma_add cut at 2^(1/6) sigma and shifted up by epsilon."""

    kind, names, finite_range = _kernels.KIND_WCA, ("epsilon", "sigma_add"), True

    def range(self, p, ai, aj):
        return 2.0 ** (1.0 / 6.0) * (ai + aj + p[1])


class WCAExpand(Pair):
    """WCA of the surface gap r - (a_i + a_j - sigma) (LAMMPS ``lj/expand`` cut at its
    minimum): U(a_i + a_j) = epsilon, zero beyond a gap of (2^(1/6) - 1) sigma."""

    kind, names, finite_range = _kernels.KIND_WCA_EXPAND, ("epsilon", "sigma"), True

    def range(self, p, ai, aj):
        return ai + aj + (2.0 ** (1.0 / 6.0) - 1.0) * p[1]


class Colloid(Pair):
    """LAMMPS ``pair_style colloid`` (Everaers & Ejtehadi, PRE 67, 041710 (2003)): Hamaker
    constant A [energy] and the LJ sigma of the material per type pair; the branch follows the
    two types' radii — both > 0: two integrated LJ spheres; one 0: an LJ particle and a
    sphere; both 0: A/36 [(sigma/r)^12 - (sigma/r)^6]. A LAMMPS ``pair_coeff i j A sigma d1 d2
    rc`` maps to ``params[(i, j)] = dict(A=A, sigma=sigma)``, ``r_cut[(i, j)] = rc`` and the
    types' radii d1/2, d2/2; ``pair_modify shift yes`` is ``mode="shift"``."""

    kind, names, hard_core = _kernels.KIND_COLLOID, ("A", "sigma"), True


class YukawaColloid(Pair):
    """Screened Coulomb repulsion (A/kappa) exp(-kappa (r - a_i - a_j)) (LAMMPS
    ``yukawa/colloid``)."""

    kind, names = _kernels.KIND_YUKAWA, ("A", "kappa")


class DLVO(Pair):
    """The report's DLVO pair: :class:`YukawaColloid` (A_yukawa, kappa) plus :class:`Colloid`
    (A_hamaker, sigma)."""

    kind, names, hard_core = _kernels.KIND_DLVO, ("A_yukawa", "kappa", "A_hamaker", "sigma"), True


class Table(Pair):
    """A tabulated pair potential (LAMMPS ``pair_style table`` with spline interpolation):
    ``params[(a, b)] = dict(r=r, U=U, F=F)`` on a uniform, increasing grid of at least 4
    points (F = -dU/dr [force]); :func:`nanorheo.force.formulas.table` interpolates U with a
    cubic Hermite spline whose derivative is the force, so energy is conserved. ``r_cut``
    defaults to the last grid point and may not exceed it."""

    kind, names = _kernels.KIND_TABLE, ("r", "U", "F")

    def _vector(self, params, where):
        require(isinstance(params, dict) and sorted(params) == sorted(self.names),
                f"{self.label}.params[{where}]",
                sorted(params) if isinstance(params, dict) else params,
                f"needs exactly the arrays {list(self.names)}")
        r, u, f = (np.asarray(params[k], dtype=np.float64) for k in self.names)
        label = f"{self.label}.params[{where}]"
        require(r.ndim == 1 and len(r) >= 4 and r.shape == u.shape == f.shape, label,
                f"{len(r)} points", "needs r, U, F of one length >= 4")
        dr = (r[-1] - r[0]) / (len(r) - 1)
        require(r[0] > 0 and dr > 0 and np.allclose(np.diff(r), dr, rtol=1e-9, atol=0),
                f"{label}.r", f"{r[0]:g}..{r[-1]:g}", "must be a uniform increasing grid > 0")
        require(bool(np.isfinite(u).all() and np.isfinite(f).all()), f"{label}.U/F",
                "not finite", "must be finite")
        return np.concatenate([[r[0], dr, len(r)], u, -f])

    def _cut(self, pair) -> float:
        last = float(np.asarray(self.params[pair]["r"])[-1])
        rc = self.r_cut.get(pair, self.default_r_cut)
        rc = last if rc is None else float(rc)
        require(0 < rc <= last * (1 + 1e-12), f"{self.label}.r_cut[{pair}]", rc,
                f"must be in (0, {last:g}] (the table's last point)")
        return rc
