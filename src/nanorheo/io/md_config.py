"""The ``[md]`` input: an explicit-solvent MD run (the report's section III), validated with
pydantic like the SRD input (:mod:`nanorheo.io.config`); every error is one line naming the
field, its value and the allowed range.

Units are the LJ solvent's: sigma (length), epsilon (energy), m (mass), tau = sigma sqrt(m /
epsilon). A run is, in steps: ``prepare.relax_steps`` (Langevin, damping 0.5 tau, no particle
moving more than ``prepare.limit`` per step), ``prepare.npt_steps`` (isotropic NPT at kT and
``prepare.pressure``), ``run.equilibration_steps`` and ``run.production_steps`` with
``md.method``; only the production is measured.
"""

from __future__ import annotations

import math
from typing import Literal

from pydantic import Field, model_validator

from nanorheo.core.errors import ConfigError
from nanorheo.io.config import RunConfig, _Section
from nanorheo.md.build import MAX_PACKING

#: the report's pure-solvent viscosity eta_s [m/(sigma tau)] (Stokes–Einstein reference and the
#: implicit twin's friction when the input gives none)
REPORT_SOLVENT_VISCOSITY = 1.01
#: Nosé–Hoover period of the NPT preparation [tau] and its barostat period [tau]
NPT_TAU, NPT_TAU_P = 0.5, 5.0
#: Verlet skin of the neighbour lists [sigma]: 0.3 for LJ (LAMMPS' melt input); 0.6 with
#: nanoparticles, the fastest of 0.4–1.0 on the benchmark suspension (LAMMPS' input: 1.0;
#: docs/notes/2026-12-22-md-engine.md)
SKIN_LJ, SKIN_SUSPENSION = 0.3, 0.6


class SolventSection(_Section):
    """The Lennard-Jones solvent: explicit atoms, or none (the implicit-solvent twin: the same
    nanoparticles, the solvent's friction in a Langevin bath)."""

    model: Literal["explicit", "implicit"] = "explicit"
    density: float = Field(0.8, gt=0.05, le=1.2, description="number density of the fcc "
                           "lattice the solvent starts from [1/sigma^3] (NPT then sets it)")
    cells: int = Field(10, ge=3, le=200, description="fcc cells per box edge (pure solvent "
                       "only: with nanoparticles the box follows their volume fraction)")
    r_cut: float = Field(3.0, ge=1.2, le=10.0, description="LJ cutoff [sigma] (report: 3)")
    shift: bool = Field(True, description="energy shifted to 0 at r_cut")
    tail: bool = Field(False, description="long-range tail corrections to energy and pressure "
                       "(pure solvent only: pair_style colloid has none)")


class NanoparticleSection(_Section):
    """Nanoparticles of LJ material (pair_style colloid, Everaers–Ejtehadi) at volume fraction
    phi_v = 4 N pi a^3 / (3 V); mass (4/3) pi a^3 m (rho_1 sigma^3 = 1)."""

    count: int = Field(32, ge=1, le=100_000)
    radius: float = Field(5.0, ge=1.0, le=50.0, description="a [sigma] (report: 5)")
    volume_fraction: float = Field(0.25, gt=0, le=MAX_PACKING,
                                   description="phi_v of the built box (before NPT)")
    A_nn: float = Field(1.0, ge=0, le=1e4, description="Hamaker constant nanoparticle–"
                        "nanoparticle [epsilon] (report: 1, 12.9, 4 pi^2)")
    A_ns: float = Field(72.0, ge=0, le=1e5, description="Hamaker constant nanoparticle–"
                        "solvent [epsilon] (report: 72, 258, 450)")
    r_cut_nn: float | None = Field(None, gt=0, le=500.0, description="nanoparticle pair "
                                   "cutoff [sigma]; default 5 a (the report's 'at 5a')")
    r_cut_ns: float | None = Field(None, gt=0, le=500.0, description="nanoparticle–solvent "
                                   "cutoff [sigma]; default a + 4 (the report)")
    implicit_damp: float | None = Field(None, gt=0, le=1e6, description="implicit solvent: "
                                        "Langevin damping time m / (6 pi eta_s a) [tau]; "
                                        "default from eta_s = 1.01")

    @property
    def pair_cut(self) -> float:
        return 5.0 * self.radius if self.r_cut_nn is None else self.r_cut_nn

    @property
    def solvent_cut(self) -> float:
        return self.radius + 4.0 if self.r_cut_ns is None else self.r_cut_ns

    @property
    def mass(self) -> float:
        return 4.0 / 3.0 * math.pi * self.radius**3

    @property
    def stokes_damp(self) -> float:
        """The implicit twin's damping time [tau]: m / (6 pi eta_s a)."""
        if self.implicit_damp is not None:
            return self.implicit_damp
        return self.mass / (6.0 * math.pi * REPORT_SOLVENT_VISCOSITY * self.radius)

    @model_validator(mode="after")
    def _cuts(self):
        if self.pair_cut <= 2.0 * self.radius:
            raise ConfigError("md.nanoparticles.r_cut_nn", self.pair_cut,
                              f"must be > 2 a = {2.0 * self.radius:g} (the contact distance)")
        if self.solvent_cut <= self.radius + 1.0:
            raise ConfigError("md.nanoparticles.r_cut_ns", self.solvent_cut,
                              f"must be > a + 1 = {self.radius + 1.0:g} (past the potential's "
                              "repulsive wall)")
        return self


class MethodSection(_Section):
    """How the production (and equilibration) is integrated."""

    kind: Literal["langevin", "baoab", "nose-hoover", "nve"] = Field(
        "langevin", description="the report: velocity Verlet weakly coupled to a heat bath")
    damp: float = Field(100.0, gt=0, le=1e6, description="langevin/baoab damping time [tau] "
                        "(report: 100, i.e. Gamma = 0.01/tau)")
    tau: float = Field(0.5, gt=0, le=1e4, description="nose-hoover period [tau]")


class PrepareSection(_Section):
    """From the built configuration to the run's state (the report: merge, then NPT at T = 1,
    P = 0.1)."""

    relax_steps: int = Field(1000, ge=0, le=10**7, description="capped Langevin steps")
    limit: float = Field(0.05, gt=0, le=1.0, description="largest move per relax step [sigma]")
    npt_steps: int | None = Field(None, ge=0, le=10**9, description="NPT steps; default "
                                  "20000 for an explicit suspension, 0 otherwise")
    pressure: float = Field(0.1, ge=-10.0, le=100.0, description="NPT pressure "
                            "[epsilon/sigma^3] (report: 0.1)")

    def npt(self, suspension: bool) -> int:
        if self.npt_steps is not None:
            return self.npt_steps
        return 20_000 if suspension else 0


class MeasureSection(_Section):
    """What the production measures besides the thermodynamics (log.csv and block means)."""

    msd_every: int = Field(100, ge=1, le=10**7, description="steps between nanoparticle "
                           "position samples (MSD, D)")
    msd_fit: tuple[float, float] = Field((0.1, 0.4), description="MSD fit window as fractions "
                                         "of a block's duration")
    rdf_every: int = Field(1000, ge=1, le=10**7, description="steps between g(r) frames")
    rdf_bins: int = Field(200, ge=10, le=10**5)
    green_kubo: bool = Field(False, description="Green–Kubo shear viscosity from the pressure "
                             "tensor (pure solvent)")
    green_kubo_every: int = Field(5, ge=1, le=10**4, description="steps between stress samples")
    green_kubo_t_max: float = Field(5.0, gt=0, le=1e4, description="upper limit of the "
                                    "Green–Kubo integral [tau]")

    @model_validator(mode="after")
    def _window(self):
        lo, hi = self.msd_fit
        if not 0.0 <= lo < hi <= 1.0:
            raise ConfigError("md.measure.msd_fit", list(self.msd_fit),
                              "must be fractions 0 <= lo < hi <= 1 of a block")
        return self


class MDSection(_Section):
    dt: float = Field(0.005, gt=0, le=0.05, description="time step [tau] (report: 0.005)")
    kT: float = Field(1.0, gt=0, le=100.0, description="temperature [epsilon] (report: 1)")
    solvent: SolventSection = SolventSection()
    nanoparticles: NanoparticleSection | None = Field(None, description="none: pure solvent")
    method: MethodSection = MethodSection()
    prepare: PrepareSection = PrepareSection()
    measure: MeasureSection = MeasureSection()


class MDConfig(_Section):
    """One explicit-solvent MD run."""

    seed: int = Field(1, ge=0, lt=2**63)
    md: MDSection = MDSection()
    run: RunConfig = RunConfig(equilibration_steps=10_000, production_steps=100_000,
                               blocks=10, sample_every=100, log_every=1000,
                               trajectory_every=10_000, trajectory_max_particles=100_000,
                               checkpoint_every=10_000)

    @model_validator(mode="after")
    def _rules(self):
        m, np_ = self.md, self.md.nanoparticles
        implicit = m.solvent.model == "implicit"
        if np_ is None:
            if implicit:
                raise ConfigError("md.solvent.model", "implicit",
                                  "needs [md.nanoparticles] (an implicit solvent alone is empty)")
            edge = m.solvent.cells * (4.0 / m.solvent.density) ** (1.0 / 3.0)
        else:
            from nanorheo.md.build import suspension_box

            if m.solvent.tail:
                raise ConfigError("md.solvent.tail", True, "must be false with nanoparticles "
                                  "(LAMMPS pair_style colloid has no tail correction)")
            edge = suspension_box(np_.radius, np_.count, np_.volume_fraction).Lx
            reach = max(np_.pair_cut, np_.solvent_cut)
            if reach + SKIN_SUSPENSION >= 0.5 * edge:
                name = "r_cut_nn" if np_.pair_cut >= np_.solvent_cut else "r_cut_ns"
                raise ConfigError(f"md.nanoparticles.{name}", reach,
                                  f"must be < half the box edge less the skin "
                                  f"{0.5 * edge - SKIN_SUSPENSION:.4g} (box {edge:.4g}; minimum "
                                  "image: add nanoparticles or lower the cutoff)")
            if implicit and m.prepare.npt_steps:
                raise ConfigError("md.prepare.npt_steps", m.prepare.npt_steps,
                                  "must be 0 with md.solvent.model = 'implicit' (no solvent "
                                  "holds the pressure)")
        skin = SKIN_SUSPENSION if np_ is not None else SKIN_LJ
        if m.solvent.r_cut + skin >= 0.5 * edge:
            raise ConfigError("md.solvent.r_cut", m.solvent.r_cut,
                              f"must be < half the box edge less the skin "
                              f"{0.5 * edge - skin:.4g} (box {edge:.4g})")
        if implicit and m.method.kind not in ("langevin", "baoab"):
            raise ConfigError("md.method.kind", m.method.kind, "must be 'langevin' or 'baoab' "
                              "with md.solvent.model = 'implicit' (the solvent's friction and "
                              "noise)")
        r = self.run
        block = r.production_steps // r.blocks
        for name in ("msd_every", "rdf_every"):
            every = getattr(m.measure, name)
            if block % every:
                raise ConfigError(f"md.measure.{name}", every,
                                  f"must divide the block length {block} steps")
        return self

    @property
    def suspension(self) -> bool:
        return self.md.nanoparticles is not None

    @property
    def implicit(self) -> bool:
        return self.md.solvent.model == "implicit"

    @property
    def dt(self) -> float:
        return self.md.dt

    @property
    def npt_steps(self) -> int:
        """NPT steps of this run (prepare.npt_steps, or its default for this system)."""
        return self.md.prepare.npt(self.suspension and not self.implicit)
