"""Map a physical suspension onto SRD parameters (the report's procedure, section II.2).

Rules (Padding & Louis, PRE 74, 031402 (2006); the LDRD report): cell size a0 = R/2 (the
``resolution`` R/a0 = 2; R = 3 a0 resolves the suspension's eta(phi) better, at (R/a0)^6
the work); M = 3..6
particles per cell; mean free path lambda = 0.6 a0 (> 0.5 a0); SRD fluid mass density equal to
the solvent's, m_f = rho a0^3 / M; and the SRD time step chosen so that the colloid diffusion
coefficient of the model, D = kT_model / (6 pi eta_model R), equals the real one. With
kT_model = m_f (lambda/dt)^2 and eta_model = rho nu(dt) from kinetic theory
(nanorheo.srd.theory) this has the closed form

    dt = lambda^2 a0^3 / (c pi M R D (lambda^2 A / 2 + a0^2 B)),   c = 6 (no-slip) or 4 (slip),

with nu = (lambda^2 A / 2 + a0^2 B) / dt, A = 2/((1 - f) P) - 1 and B = (1 - <R_xx>) P / 12
(theory module docstring). For a0 = R/2, lambda = 0.6 a0, M = 5, alpha = 90 degrees, no-slip:
dt = 0.00200 R^2/D. The report prints dt = 0.003125 R^2/D; see docs/design-srd.md for why
full transport theory does not give that number.

Time is not rescaled (D is matched in SI), so shear rates carry over unchanged and the Peclet
number is exact; the model temperature kT_model differs from the real kT, so energies are
scaled by kT_model / kT (epsilon/kT is kept), and Re, Sc, Ma differ from the real ones (the
'telescoping' of time scales). Relative viscosities eta/eta_s carry over directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from nanorheo.core.errors import require
from nanorheo.design.physical import Suspension
from nanorheo.srd import theory

#: rules checked by :func:`design`: (name, test on the design, message)
RULES = {
    "M": "M should be 3..6 particles per cell (fewer: empty cells; more: cost)",
    "lambda": "lambda should be > 0.5 a0 (Galilean invariance without relying on the shift)",
    "Re": "particle Reynolds number > 0.1: inertia not negligible",
    "Ma": "Mach number > 0.2: compressibility effects",
    "Sc": "Schmidt number < 1: gas-like solvent, momentum diffuses slower than particles",
    "Kn": "Knudsen number lambda/R > 0.1: rarefied flow around the colloid (slip colloids, "
          "SRD+a, R = 2 a0: drag ~0.75 of Stokes' at Kn = 0.3, ~0.92 at Kn 0.025-0.15; "
          "docs/colloids.md)",
    "hierarchy": "time scales out of order: need t_collision < t_sound < t_nu < t_D",
    "resolution": "colloid radius < 3 a0: one colloid's drag is Stokes' (0.985 at R = 2 a0, "
                  "lambda = 0.1 a0), but the suspension's eta(phi) misses the Krieger–Dougherty "
                  "form (fitted [eta] = 2.13 at R = 2 a0; 2.41 at 3 a0, where [eta] = 2.5 fits "
                  "with phi_c 0.595; docs/colloids.md, Resolution); the work per unit of physical "
                  "time grows as (R/a0)^6",
    "slip": "slip colloids: the standard collision, which does not keep angular momentum, "
            "lowers their friction ~19 % at R = 2 a0 (Theers et al., PRE 93, 032604 (2016)), "
            "so a run needs srd.angular_momentum = true (and colloids.virtual = false): then "
            "the measured D is 1.07 and the drag 0.94 of Stokes' at R = 2 a0 "
            "(docs/colloids.md). This dt assumes "
            "the standard collision's viscosity: SRD+a's is lower (nanorheo theory srd "
            "--angular-momentum)",
}


@dataclass
class SRDDesign:
    """The SRD model of a suspension: parameters in SI and reduced units, numbers, warnings.

    Reduced units: length a0, mass m_f, energy kT_model, time tau = a0 sqrt(m_f / kT_model).
    """

    suspension: Suspension
    M: float
    mean_free_path: float  # lambda / a0
    alpha: float
    rule: str
    no_slip: bool
    a0: float  # [m]
    m_f: float  # [kg]
    dt: float  # SRD time step [s]
    kT_model: float  # [J]
    tau: float  # reduced time unit [s]
    transport: theory.SRDTransport  # in reduced units
    D_colloid: float  # matched diffusion coefficient [m^2/s]
    shear_rates: list[float]  # [1/s]
    numbers: dict = field(default_factory=dict)
    timescales: dict = field(default_factory=dict)
    interactions: dict = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    @property
    def dt_over_R2_D(self) -> float:
        """The SRD time step in units of R^2/D (the report's 0.003125)."""
        return self.dt * self.D_colloid / self.suspension.radius**2

    @property
    def eta_model(self) -> float:
        """Solvent viscosity of the model [Pa s]."""
        return self.transport.eta * self.m_f / (self.a0 * self.tau)

    def viscosity_to_si(self, eta_reduced: float) -> dict:
        """A measured suspension viscosity (reduced units) in SI: the model's own value and the
        prediction for the real solvent through the relative viscosity eta/eta_s."""
        relative = eta_reduced / self.transport.eta
        return {"model_Pa_s": eta_reduced * self.m_f / (self.a0 * self.tau),
                "relative": relative,
                "real_Pa_s": relative * self.suspension.solvent_viscosity}

    def reduced(self) -> dict:
        """The inputs of an SRD run in reduced units (a0 = m_f = kT_model = 1)."""
        return {"a0": 1.0, "mass": 1.0, "kT": 1.0, "density": self.M,
                "mean_free_path": self.mean_free_path, "dt": self.dt / self.tau,
                "colloid_radius": self.suspension.radius / self.a0,
                "shear_rates": [g * self.tau for g in self.shear_rates],
                **{k: v["reduced"] for k, v in self.interactions.items()}}

    def to_dict(self) -> dict:
        return {"suspension": self.suspension.to_dict(), "M": self.M,
                "mean_free_path": self.mean_free_path, "alpha": self.alpha, "rule": self.rule,
                "no_slip": self.no_slip, "a0_m": self.a0, "m_f_kg": self.m_f, "dt_s": self.dt,
                "dt_over_R2_D": self.dt_over_R2_D, "kT_model_J": self.kT_model,
                "tau_s": self.tau, "eta_model_Pa_s": self.eta_model,
                "D_colloid_m2_s": self.D_colloid, "shear_rates_1_s": self.shear_rates,
                "reduced": self.reduced(), "theory_reduced": self.transport.to_dict(),
                "numbers": self.numbers, "timescales_s": self.timescales,
                "interactions": self.interactions, "warnings": self.warnings}


def time_step(R: float, D: float, M: float, mean_free_path: float = 0.6, alpha: float = 90.0,
              rule: str = "random-axis", no_slip: bool = True, a0: float | None = None) -> float:
    """SRD time step [s] that gives colloids of radius R [m] the diffusion coefficient D [m^2/s]
    (closed form in the module docstring; a0 defaults to R/2)."""
    a0 = R / 2.0 if a0 is None else a0
    f, rxx = theory.rotation_averages(rule, alpha)
    P = (M - 1.0 + math.exp(-M)) / M
    A = 2.0 / ((1.0 - f) * P) - 1.0
    B = (1.0 - rxx) * P / 12.0
    lam = mean_free_path * a0
    c = 6.0 if no_slip else 4.0
    return lam**2 * a0**3 / (c * math.pi * M * R * D * (lam**2 * A / 2.0 + a0**2 * B))


def design(s: Suspension, M: float = 5.0, mean_free_path: float = 0.6, alpha: float = 90.0,
           rule: str = "random-axis", no_slip: bool = True, shear_rates=(),
           box_length: float | None = None, resolution: float = 2.0) -> SRDDesign:
    """Choose the SRD model of ``s`` by the report's rules; check the dimensionless numbers.

    ``shear_rates`` [1/s] are checked for Re, Pe, Ma; ``box_length`` [m] (default 10 R) sets the
    largest flow speed gamma_dot L / 2 for the Mach number; ``resolution`` = R / a0 (the
    report's 2).
    """
    require(M > 1, "M", M, "must be > 1 particles per cell")
    require(mean_free_path > 0, "mean_free_path", mean_free_path, "must be > 0 (lambda/a0)")
    require(1.0 <= resolution <= 20.0, "resolution", resolution,
            "must be in [1, 20] (colloid radius in cells, R/a0)")
    R = s.radius
    a0 = R / resolution
    D = s.stokes_einstein(no_slip)
    dt = time_step(R, D, M, mean_free_path, alpha, rule, no_slip, a0=a0)
    m_f = s.solvent_density * a0**3 / M
    kT_model = m_f * (mean_free_path * a0 / dt) ** 2
    tau = a0 * math.sqrt(m_f / kT_model)  # = dt / mean_free_path
    tr = theory.transport(M, dt / tau, alpha=alpha, rule=rule)
    out = SRDDesign(s, M, mean_free_path, alpha, rule, no_slip, a0, m_f, dt, kT_model, tau, tr,
                    D, [float(g) for g in shear_rates])
    nu_model = tr.nu * a0**2 / tau  # [m^2/s]
    nu_real = s.solvent_viscosity / s.solvent_density
    c_model = tr.sound_speed * a0 / tau
    L = 10.0 * R if box_length is None else box_length
    gmax = max(shear_rates) if len(shear_rates) else 0.0
    num = {
        "Pe": {"real": gmax * R**2 / D, "model": gmax * R**2 / D},
        "Re": {"real": gmax * R**2 / nu_real, "model": gmax * R**2 / nu_model},
        "Sc": {"real": nu_real / s.solvent_diffusion if s.solvent_diffusion else None,
               "model": tr.Sc},
        "Ma": {"real": None, "model": gmax * L / 2.0 / c_model},
        "Kn": {"real": None, "model": mean_free_path * a0 / R},
    }
    out.numbers = num
    out.timescales = {"collision": dt, "sound": R / c_model, "kinematic": R**2 / nu_model,
                      "diffusion": R**2 / D, "shear": 1.0 / gmax if gmax else None,
                      "real_kinematic": R**2 / nu_real}
    out.interactions = _interactions(s, a0, kT_model)
    w = out.warnings
    if not 3 <= M <= 6:
        w.append(f"M = {M}: {RULES['M']}")
    if mean_free_path <= 0.5:
        w.append(f"lambda = {mean_free_path} a0: {RULES['lambda']}")
    if num["Re"]["model"] > 0.1:
        w.append(f"Re = {num['Re']['model']:.3g} (model): {RULES['Re']}")
    if num["Ma"]["model"] > 0.2:
        w.append(f"Ma = {num['Ma']['model']:.3g} (model): {RULES['Ma']}")
    if tr.Sc < 1.0:
        w.append(f"Sc = {tr.Sc:.3g} (model): {RULES['Sc']}")
    if num["Kn"]["model"] > 0.1:
        w.append(f"Kn = {num['Kn']['model']:.3g}: {RULES['Kn']}")
    if no_slip and resolution < 3.0:
        w.append(f"R = {resolution:g} a0: {RULES['resolution']}")
    if not no_slip:
        w.append(RULES["slip"])
    ts = out.timescales
    if not ts["collision"] < ts["sound"] < ts["kinematic"] < ts["diffusion"]:
        w.append(f"{RULES['hierarchy']} (collision {ts['collision']:.3g} s, sound "
                 f"{ts['sound']:.3g} s, kinematic {ts['kinematic']:.3g} s, diffusion "
                 f"{ts['diffusion']:.3g} s)")
    return out


def _interactions(s: Suspension, a0: float, kT_model: float) -> dict:
    """Colloid interaction parameters in SI and reduced units (energies keep epsilon/kT)."""
    out = {}
    if s.zeta is not None:
        A = s.yukawa_prefactor()
        out["yukawa_A"] = {"si": A, "si_units": "J/m", "reduced": A * a0 / s.kT,
                           "reduced_units": "kT_model/a0"}
        out["yukawa_kappa"] = {"si": 1.0 / s.debye_length, "si_units": "1/m",
                               "reduced": a0 / s.debye_length, "reduced_units": "1/a0"}
        out["contact_repulsion"] = {"si": s.electrostatic(0.0), "si_units": "J",
                                    "reduced": s.electrostatic(0.0) / s.kT,
                                    "reduced_units": "kT_model"}
        if s.hamaker is not None:
            h, gap = s.dlvo_barrier()
            out["dlvo_barrier"] = {"si": h, "si_units": "J", "reduced": h / s.kT,
                                   "reduced_units": "kT_model", "gap_m": gap}
    if s.hamaker is not None:
        out["hamaker"] = {"si": s.hamaker, "si_units": "J", "reduced": s.hamaker / s.kT,
                          "reduced_units": "kT_model"}
    out["energy_scale"] = {"si": kT_model / s.kT, "si_units": "kT_model/kT",
                           "reduced": 1.0, "reduced_units": ""}
    return out
