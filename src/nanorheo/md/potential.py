"""Pair potentials as objects: choose a form, give parameters, compute forces on colloids."""

from __future__ import annotations

import numpy as np

from nanorheo.core.box import Box
from nanorheo.core.errors import require
from nanorheo.md import _kernels
from nanorheo.md.nlist import NeighborList

FORMS = {"wca": (_kernels.KIND_WCA, ("eps", "sigma_add")),
         "wca-expand": (_kernels.KIND_WCA_EXPAND, ("eps", "sigma")),
         "lj": (_kernels.KIND_LJ, ("eps", "sigma")),
         "colloid": (_kernels.KIND_COLLOID, ("A", "sigma")),
         "yukawa": (_kernels.KIND_YUKAWA, ("A", "kappa")),
         "dlvo": (_kernels.KIND_DLVO, ("A_yukawa", "kappa", "A_hamaker", "sigma"))}


class PairPotential:
    """One pair form for all colloid pairs, cut at ``rcut`` (centre distance) and shifted so
    U(rcut) = 0 (``shift``; the force is not shifted).

    Forms and parameters (see :mod:`nanorheo.md.pair`): ``wca`` (eps, sigma_add: contact at
    a_i + a_j + sigma_add, cut at 2^(1/6) of that), ``wca-expand`` (eps, sigma: WCA of the
    surface gap, U(a_i + a_j) = eps, cut at a gap of (2^(1/6) - 1) sigma), ``lj`` (eps,
    sigma), ``colloid`` (A, sigma: Everaers–Ejtehadi), ``yukawa`` (A, kappa), ``dlvo``
    (A_yukawa, kappa, A_hamaker, sigma: yukawa/colloid + colloid, the report's DLVO).
    """

    def __init__(self, form: str, rcut: float, shift: bool = True, **params):
        require(form in FORMS, "potential.form", form, f"must be one of {list(FORMS)}")
        kind, names = FORMS[form]
        missing = [p for p in names if p not in params]
        extra = [p for p in params if p not in names]
        require(not missing and not extra, f"potential.{form}", sorted(params),
                f"needs exactly the parameters {list(names)}")
        require(rcut > 0, "potential.rcut", rcut, "must be > 0")
        self.form, self.kind, self.rcut, self.shift = form, kind, float(rcut), bool(shift)
        self.params = np.array([float(params[p]) for p in names])

    def energy(self, r: float, ai: float, aj: float) -> tuple[float, float]:
        """(U, dU/dr) of one pair, unshifted."""
        return _kernels.pair_energy(self.kind, float(r), float(ai), float(aj), self.params)

    def wca_range(self, a: float) -> float:
        """Centre distance where the WCA forms reach zero for two spheres of radius ``a``."""
        if self.form == "wca":
            return 2.0 ** (1.0 / 6.0) * (2.0 * a + self.params[1])
        sigma = self.params[1]
        return 2.0 * a + (2.0 ** (1.0 / 6.0) - 1.0) * sigma

    def compute(self, x: np.ndarray, radius: np.ndarray, box: Box, nlist: NeighborList,
                forces: np.ndarray, energy: np.ndarray, delta: float = 0.0,
                virial: np.ndarray | None = None, windows: np.ndarray | None = None
                ) -> float:
        """Fill forces (N, 3) and per-particle energies (N,); returns min r/(a_i + a_j).
        ``delta``: the Lees–Edwards offset [length] (0: plain periodic box); ``virial`` (N,):
        if given, per-particle halves of sum_j z_ij F_x,ij [energy] (the pair part of
        Pi_xz V); ``windows`` (W, 3) of (lo, hi, weight) along z: the pair flux through those
        windows instead (:func:`nanorheo.md._kernels.window_length`; ``x`` wrapped)."""
        nlist.update(x, box, delta=delta)
        if virial is None:
            virial = np.empty(len(x))
        shift = 0.0
        if self.shift and self.form not in ("wca", "wca-expand"):
            a = float(radius.max()) if len(radius) else 0.0
            shift = self.energy(self.rcut, a, a)[0]
        rcut = self.rcut
        if self.form in ("wca", "wca-expand"):
            rcut = self.wca_range(float(radius.max()))
            require(rcut <= self.rcut * (1 + 1e-12), "potential.rcut", self.rcut,
                    f"must be >= the WCA range {rcut:.6g} of radius {float(radius.max()):g}")
        return _kernels.pair_forces(x, box.lengths, radius, nlist.start, nlist.neigh, self.kind,
                                    self.params, rcut, shift, forces, energy, float(delta),
                                    virial, _kernels.NO_WINDOWS if windows is None else windows)
