"""Transport coefficients of the 3D SRD fluid with random grid shift (kinetic theory).

For the random-axis rule these are the standard results (Kikuchi, Pooley, Ryder & Yeomans,
J. Chem. Phys. 119, 6388 (2003), doi:10.1063/1.1603721; Ihle, Tüzel & Kroll, PRE 72, 046707
(2005); review: Gompper et al., Adv. Polym. Sci. 221 (2009), eqs. for d = 3):

    nu_kin = (kT dt / 2m) [5M / ((M - 1 + e^-M)(2 - cos a - cos 2a)) - 1]
    nu_col = (a0^2 / 18 dt) (1 - cos a) (M - 1 + e^-M) / M
    D      = (kT dt / 2m) [3M / ((1 - cos a)(M - 1 + e^-M)) - 1]

They follow from two averages over the random rotation R of one collision: the decay factor
f = <R_xx R_zz + R_xz R_zx> of an off-diagonal velocity product w_x w_z (kinetic stress) and
<R_xx> (diffusion, collisional stress). With P = (M - 1 + e^-M)/M the particle-weighted Poisson
average of (n - 1)/n,

    nu_kin = (kT dt / 2m) [2 / ((1 - f) P) - 1]
    nu_col = (a0^2 / 12 dt) (1 - <R_xx>) P
    D      = (kT dt / 2m) [2 / ((1 - <R_xx>) P) - 1]

Random axis, angle a: f = (1 + 2 cos a + 2 cos 2a)/5 (the l = 2 character over 5),
<R_xx> = (1 + 2 cos a)/3, which gives the formulas above. LAMMPS ``fix srd`` rule (+-90 degrees
about a random Cartesian axis): a rotation about the gradient or flow axis maps w_x w_z onto
another off-diagonal product (averaging to zero over the sign), one about the third axis maps it
to -w_x w_z, so f = -1/3; <R_xx> = 1/3. Hence the LAMMPS rule has the same nu_col and D as the
random-axis rule at 90 degrees but a smaller kinetic viscosity (2/(4/3 P) instead of 2/(6/5 P)).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

from nanorheo.core.errors import require

RULES = ("random-axis", "lammps")


@dataclass(frozen=True)
class SRDTransport:
    """Transport coefficients of one SRD parameter set (units of a0, m, kT)."""

    rule: str
    M: float
    alpha: float
    dt: float
    a0: float
    kT: float
    mass: float
    mean_free_path: float  # lambda = dt sqrt(kT/m) [a0]
    nu_kin: float  # kinematic viscosity, kinetic part [a0^2/time]
    nu_col: float  # kinematic viscosity, collisional part [a0^2/time]
    nu: float
    eta_kin: float  # dynamic viscosity [m/(a0 time)]
    eta_col: float
    eta: float
    D: float  # self-diffusion coefficient [a0^2/time]
    Sc: float  # Schmidt number nu/D
    density: float  # mass density M m / a0^3
    sound_speed: float  # ideal gas, adiabatic: sqrt(5 kT / 3 m)

    def to_dict(self) -> dict:
        return asdict(self)


def rotation_averages(rule: str, alpha_deg: float) -> tuple[float, float]:
    """(f, <R_xx>) for a collision rule: stress-product decay factor and mean diagonal."""
    require(rule in RULES, "rule", rule, f"must be one of {list(RULES)}")
    if rule == "lammps":
        require(alpha_deg == 90.0, "alpha", alpha_deg, "must be 90 for the lammps rule")
        return -1.0 / 3.0, 1.0 / 3.0
    a = math.radians(alpha_deg)
    f = (1.0 + 2.0 * math.cos(a) + 2.0 * math.cos(2.0 * a)) / 5.0
    return f, (1.0 + 2.0 * math.cos(a)) / 3.0


def transport(M: float, dt: float, alpha: float = 90.0, rule: str = "random-axis",
              a0: float = 1.0, kT: float = 1.0, mass: float = 1.0) -> SRDTransport:
    """Kinetic-theory transport coefficients (see module docstring).

    Parameters: M mean particles per cell (> 1); dt collision time step; alpha rotation angle
    [degrees]; rule ``"random-axis"`` or ``"lammps"``; a0 cell size; kT; mass of a particle.
    """
    require(M > 1, "M", M, "must be > 1 particles per cell")
    require(dt > 0, "dt", dt, "must be > 0")
    require(0 < alpha <= 180, "alpha", alpha, "must be in (0, 180] degrees")
    require(a0 > 0 and kT > 0 and mass > 0, "a0/kT/mass", (a0, kT, mass), "must be > 0")
    f, rxx = rotation_averages(rule, alpha)
    P = (M - 1.0 + math.exp(-M)) / M
    c = kT * dt / (2.0 * mass)
    nu_kin = c * (2.0 / ((1.0 - f) * P) - 1.0)
    nu_col = a0**2 / (12.0 * dt) * (1.0 - rxx) * P
    D = c * (2.0 / ((1.0 - rxx) * P) - 1.0)
    rho = M * mass / a0**3
    nu = nu_kin + nu_col
    return SRDTransport(rule=rule, M=M, alpha=alpha, dt=dt, a0=a0, kT=kT, mass=mass,
                        mean_free_path=dt * math.sqrt(kT / mass) / a0, nu_kin=nu_kin,
                        nu_col=nu_col, nu=nu, eta_kin=rho * nu_kin, eta_col=rho * nu_col,
                        eta=rho * nu, D=D, Sc=nu / D, density=rho,
                        sound_speed=math.sqrt(5.0 * kT / (3.0 * mass)))
