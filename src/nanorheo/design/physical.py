"""A physical suspension and its colloidal forces (SI units throughout).

Electrostatics: weak-overlap Derjaguin result for equal spheres at constant surface potential,
U_el(h) = 2 pi eps eps0 R psi0^2 exp(-kappa h) (h = r - 2R the surface gap; Russel, Saville &
Schowalter, Colloidal Dispersions (1989), eq. 4.10.13 for kappa R >> 1), i.e. the LAMMPS
``yukawa/colloid`` form E = (A/kappa) exp(-kappa (r - 2R)) with A = 2 pi eps eps0 R psi0^2 kappa.
Van der Waals: Hamaker's sphere–sphere result (Hamaker, Physica 4, 1058 (1937)),
U_vdW = -(A_H/6) [2R^2/(r^2 - 4R^2) + 2R^2/r^2 + ln((r^2 - 4R^2)/r^2)].
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from nanorheo.core.errors import require
from nanorheo.core.units import BOLTZMANN

EPSILON_0 = 8.8541878128e-12
"""Vacuum permittivity [F/m] (CODATA 2018)."""

SOLVENTS = {
    # name: (viscosity [Pa s], density [kg/m^3], relative permittivity, self-diffusion [m^2/s])
    # at 298.15 K (CRC Handbook; water self-diffusion: Mills, J. Phys. Chem. 77, 685 (1973))
    "water": (0.890e-3, 997.05, 78.4, 2.30e-9),
}


@dataclass(frozen=True)
class Suspension:
    """Spherical colloids in a Newtonian solvent (SI units).

    radius [m]; solvent_viscosity [Pa s]; solvent_density [kg/m^3]; temperature [K];
    phi volume fraction; colloid_density [kg/m^3]; zeta surface potential [V]; debye_length
    [m]; hamaker constant [J]; permittivity (relative); solvent_diffusion (self-diffusion of the
    solvent molecules [m^2/s], for the Schmidt number).
    """

    radius: float
    solvent_viscosity: float
    solvent_density: float
    temperature: float
    phi: float = 0.0
    colloid_density: float | None = None
    zeta: float | None = None
    debye_length: float | None = None
    hamaker: float | None = None
    permittivity: float = 78.4
    solvent_diffusion: float | None = None

    def __post_init__(self) -> None:
        require(self.radius > 0, "radius", self.radius, "must be > 0 m")
        require(self.solvent_viscosity > 0, "solvent viscosity", self.solvent_viscosity,
                "must be > 0 Pa s")
        require(self.solvent_density > 0, "solvent density", self.solvent_density,
                "must be > 0 kg/m^3")
        require(self.temperature > 0, "temperature", self.temperature, "must be > 0 K")
        require(0 <= self.phi < 0.64, "phi", self.phi,
                "must be in [0, 0.64) (random close packing)")
        require(self.debye_length is None or self.debye_length > 0, "debye length",
                self.debye_length, "must be > 0 m")
        require((self.zeta is None) == (self.debye_length is None), "zeta/debye length",
                (self.zeta, self.debye_length), "give both or neither")

    @classmethod
    def in_solvent(cls, solvent: str, radius: float, temperature: float, **kw) -> Suspension:
        """Spheres of ``radius`` [m] in a tabulated solvent (see ``SOLVENTS``)."""
        require(solvent in SOLVENTS, "solvent", solvent, f"must be one of {list(SOLVENTS)}")
        eta, rho, eps, dself = SOLVENTS[solvent]
        kw.setdefault("solvent_viscosity", eta)
        kw.setdefault("solvent_density", rho)
        kw.setdefault("permittivity", eps)
        kw.setdefault("solvent_diffusion", dself)
        return cls(radius=radius, temperature=temperature, **kw)

    @property
    def kT(self) -> float:
        """Thermal energy [J]."""
        return BOLTZMANN * self.temperature

    def stokes_einstein(self, no_slip: bool = True) -> float:
        """Colloid diffusion coefficient kT/(6 pi eta R) (no-slip) or kT/(4 pi eta R) [m^2/s]."""
        return self.kT / ((6.0 if no_slip else 4.0) * math.pi * self.solvent_viscosity
                          * self.radius)

    def yukawa_prefactor(self) -> float:
        """A of LAMMPS ``yukawa/colloid``, E = (A/kappa) exp(-kappa (r - 2R)) [J/m]."""
        require(self.zeta is not None, "zeta", None, "needed for electrostatics")
        kappa = 1.0 / self.debye_length
        return 2.0 * math.pi * self.permittivity * EPSILON_0 * self.radius * self.zeta**2 * kappa

    def electrostatic(self, gap: float) -> float:
        """Screened-Coulomb repulsion at surface gap h = r - 2R [m] -> [J]."""
        return self.yukawa_prefactor() * self.debye_length * math.exp(-gap / self.debye_length)

    def van_der_waals(self, gap: float) -> float:
        """Hamaker sphere–sphere attraction at surface gap h [m] -> [J] (0 without A_H)."""
        if self.hamaker is None:
            return 0.0
        R = self.radius
        r2 = (2.0 * R + gap) ** 2
        return -self.hamaker / 6.0 * (2 * R * R / (r2 - 4 * R * R) + 2 * R * R / r2
                                      + math.log((r2 - 4 * R * R) / r2))

    def dlvo(self, gap: float) -> float:
        """DLVO pair energy [J] at surface gap h [m]."""
        el = self.electrostatic(gap) if self.zeta is not None else 0.0
        return el + self.van_der_waals(gap)

    def dlvo_barrier(self) -> tuple[float, float]:
        """(height [J], gap [m]) of the DLVO maximum for gaps in (0.05, 10) Debye lengths."""
        require(self.zeta is not None, "zeta", None, "needed for a DLVO barrier")
        import numpy as np

        gaps = self.debye_length * np.geomspace(0.05, 10.0, 2000)
        u = np.array([self.dlvo(h) for h in gaps])
        k = int(np.argmax(u))
        return float(u[k]), float(gaps[k])

    def to_dict(self) -> dict:
        return asdict(self)


#: keys of a ``[suspension]`` table / CLI options, with their SI units
QUANTITIES = {"radius": "m", "diameter": "m", "temperature": "K",
              "solvent_viscosity": "Pa*s", "solvent_density": "kg/m^3",
              "colloid_density": "kg/m^3", "zeta": "V", "debye_length": "m", "hamaker": "J",
              "solvent_diffusion": "m^2/s"}


def parse_suspension(table: dict) -> Suspension:
    """Build a Suspension from strings with units, e.g. ``{"diameter": "390 nm",
    "solvent": "water", "temperature": "298 K", "zeta": "33 mV", "phi": 0.35}``.

    Unknown keys and quantities with wrong dimensions are rejected with one-line errors.
    """
    import pint

    from nanorheo.core.units import to_si

    allowed = set(QUANTITIES) | {"solvent", "phi", "permittivity", "shear_rates"}
    for key in table:
        require(key in allowed, f"suspension.{key}", table[key],
                f"unknown key (allowed: {', '.join(sorted(allowed))})")
    kw = {}
    for key, unit in QUANTITIES.items():
        if key in table:
            try:
                value = table[key]
                kw[key] = to_si(value, unit) if isinstance(value, str) else float(value)
            except (pint.errors.DimensionalityError, pint.errors.UndefinedUnitError,
                    ValueError, TypeError) as err:
                require(False, f"suspension.{key}", table[key],
                        f"must be a quantity in {unit}-compatible units ({err})")
    require(("radius" in kw) != ("diameter" in kw), "suspension.radius", kw.get("radius"),
            "give exactly one of radius and diameter")
    if "diameter" in kw:
        kw["radius"] = kw.pop("diameter") / 2.0
    for key in ("phi", "permittivity"):
        if key in table:
            kw[key] = float(table[key])
    require("temperature" in kw, "suspension.temperature", None, "is required (e.g. '298 K')")
    solvent = table.get("solvent")
    if solvent is not None:
        return Suspension.in_solvent(solvent, **kw)
    return Suspension(**kw)
