"""TOML input, validated with pydantic; every error is one line naming field, value and range.

A configuration describes one SRD run: the solvent, how it is sheared, and optionally the
colloids suspended in it (``[colloids]``). All lengths are in units of the cell size a0, masses
in units of the SRD particle mass m, energies in kT (reduced units of the SRD solver).
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from nanorheo.core.errors import ConfigError
from nanorheo.health import HEALTH_EVERY
from nanorheo.io.paths import describe, input_file
from nanorheo.md.build import MAX_PACKING
from nanorheo.srd.coupled import (
    MAX_MD_STEPS,
    MAX_VIRTUAL_DENSITY_RATIO,
    MD_STEPS,
    VIRTUAL_DENSITY_RATIO,
)


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class SystemConfig(_Section):
    """The SRD fluid: box size in cells, particles per cell, temperature, imposed flow."""

    cells: tuple[int, int, int] = Field((10, 10, 20), description="box edge lengths in cells")
    a0: float = Field(1.0, gt=0, description="collision cell size (the length unit)")
    density: float = Field(5.0, ge=2.0, le=100.0, description="mean SRD particles per cell M")
    kT: float = Field(1.0, gt=0, le=1e6, description="temperature (the energy unit)")
    mass: float = Field(1.0, gt=0, le=1e6, description="SRD particle mass (the mass unit)")
    flow: tuple[float, float, float] = Field((0.0, 0.0, 0.0),
                                             description="uniform flow added to all velocities")

    @model_validator(mode="after")
    def _cells_positive(self):
        for axis, n in zip("xyz", self.cells, strict=True):
            if not 1 <= n <= 4096:
                raise ConfigError(f"system.cells[{axis}]", n, "must be in 1..4096")
        return self


class SRDConfig(_Section):
    """Collision rule and time step (through the mean free path)."""

    rule: Literal["random-axis", "lammps"] = "random-axis"
    alpha: float = Field(90.0, gt=0, le=180, description="rotation angle [degrees]")
    mean_free_path: float = Field(0.1, gt=0, le=10.0,
                                  description="lambda/a0 = dt sqrt(kT/m)/a0; sets dt")
    shift: bool = True
    thermostat: Literal["none", "mbs", "rescale", "profile"] = Field(
        "none", description="left out: 'profile' with Lees–Edwards shear, 'mbs' with "
        "angular_momentum, else 'none' (Config.default_thermostat)")
    collision_period: int = Field(1, ge=1, le=1000, description="streaming steps per collision")
    sort_every: int = Field(20, ge=0, le=10**6, description="collisions between sorts (0: never)")
    angular_momentum: bool = Field(False, description="angular-momentum-conserving collision "
                                   "(SRD+a): periodic boxes, thermostat none, mbs or rescale")

    @model_validator(mode="after")
    def _rules(self):
        if self.rule == "lammps" and self.alpha != 90.0:
            raise ConfigError("srd.alpha", self.alpha, "must be 90 for rule = 'lammps'")
        if not self.shift and self.mean_free_path < 0.5:
            raise ConfigError("srd.shift", self.shift,
                              "must be true when srd.mean_free_path < 0.5 (Galilean invariance)")
        if self.angular_momentum and self.thermostat not in ("mbs", "rescale"):
            raise ConfigError("srd.thermostat", self.thermostat,
                              "must be 'mbs' or 'rescale' with srd.angular_momentum = true (the "
                              "angular-momentum-conserving collision does not keep the energy: "
                              "without a thermostat the fluid heats)" if self.thermostat ==
                              "none" else "must be 'mbs' or 'rescale' with "
                              "srd.angular_momentum = true")
        return self


class ShearConfig(_Section):
    """How the fluid is sheared (flow along x, gradient along z): Müller-Plathe momentum swaps
    in a periodic box, Couette flow between no-slip walls at z = 0 and z = Lz, or Lees–Edwards
    sheared periodic boundaries at an imposed shear rate."""

    method: Literal["muller-plathe", "couette", "lees-edwards", "none"] = "muller-plathe"
    shear_rate: float = Field(0.02, gt=0, le=10.0, description="lees-edwards: imposed shear "
                                                               "rate [1/tau]")
    wall_velocity: float = Field(1.0, gt=0, le=100.0,
                                 description="couette: top minus bottom wall velocity along x "
                                             "(walls at -U/2 and +U/2)")
    swap_period: int = Field(2, ge=1, le=10**6, description="steps between swap events")
    swaps: int = Field(1, ge=1, le=1000, description="pairs swapped per event")
    slabs: int = Field(20, ge=4, le=4096, description="slabs along z (even)")
    exclude: int = Field(1, ge=0, le=100, description="slabs next to each swap slab left out "
                                                      "of the gradient fit")

    @model_validator(mode="after")
    def _even(self):
        if self.slabs % 2:
            raise ConfigError("shear.slabs", self.slabs, "must be even")
        if self.slabs // 2 - 2 * self.exclude < 3:
            raise ConfigError("shear.exclude", self.exclude,
                              f"must leave >= 3 slabs per branch (<= {(self.slabs // 2 - 3) // 2}"
                              f" for {self.slabs} slabs)")
        return self


#: the most SRD particles a run may hold (~150 bytes each: 15 GB, within a 24 GB machine)
MAX_PARTICLES = 10**8



class ColloidConfig(_Section):
    """Colloids suspended in the SRD fluid (the report's section II.2): hard-sphere-like
    spheres (WCA of the surface gap), coupled by bounce-back and by virtual particles in the
    cut cells (``virtual_density_ratio`` x M per a0^3 of covered volume)."""

    volume_fraction: float = Field(0.2, description="phi, from a random packing")
    radius: float = Field(2.0, gt=0, le=1000.0, description="colloid radius [length]; "
                                                             ">= system.a0 (report: 2 a0)")
    rule: Literal["no-slip", "bounce-back", "slip"] = "no-slip"
    md_steps: int = Field(MD_STEPS, ge=1, le=MAX_MD_STEPS,
                          description="colloid MD sub-steps per SRD step")
    density_ratio: float = Field(1.0, gt=0, le=1e4, description="colloid / solvent mass "
                                                                "density (1: neutrally buoyant)")
    potential: Literal["wca-expand", "none"] = "wca-expand"
    epsilon: float = Field(2.5, gt=0, le=1e4, description="WCA strength [kT]; U(contact)")
    range: float = Field(0.5, gt=0, le=100.0, description="WCA sigma of the surface gap "
                                                          "[length]; zero beyond 0.12 sigma")
    virtual: bool = Field(True, description="virtual particles in collision cells cut by "
                                            "colloids")
    virtual_density_ratio: float = Field(VIRTUAL_DENSITY_RATIO, gt=0,
                                         le=MAX_VIRTUAL_DENSITY_RATIO,
                                         description="virtual-particle density / M (1: M per "
                                                     "full cell, Lamura et al.; 3: Stokes drag "
                                                     "at R = 2 a0, docs/colloids.md)")
    inside: Literal["push-out", "warn", "error"] = "push-out"

    @model_validator(mode="after")
    def _packing(self):
        phi = self.volume_fraction
        if not 0.0 < phi < 0.64:
            raise ConfigError("colloids.volume_fraction", phi,
                              "must be in (0, 0.64) (random close packing is 0.64)")
        if phi > MAX_PACKING:
            raise ConfigError("colloids.volume_fraction", phi,
                              f"must be <= {MAX_PACKING} (random packings beyond do not "
                              "converge; random close packing is 0.64)")
        return self


class RunConfig(_Section):
    """Run length, sampling, output and checkpoint intervals (all in steps)."""

    equilibration_steps: int = Field(5000, ge=0, le=10**10)
    production_steps: int = Field(600000, ge=1, le=10**10)
    blocks: int = Field(20, ge=2, le=10**5, description="blocks for the statistical error")
    sample_every: int = Field(10, ge=1, le=10**6, description="steps between profile samples")
    log_every: int = Field(1000, ge=1, le=10**9)
    trajectory_every: int = Field(25000, ge=0, le=10**9, description="0: no trajectory")
    trajectory_max_particles: int = Field(2000, ge=1, le=10**9,
                                          description="particles written per frame (first ids)")
    checkpoint_every: int = Field(50000, ge=0, le=10**9, description="0: only at the end")
    health_every: int = Field(HEALTH_EVERY, ge=1, le=10**9,
                              description="steps between health samples (docs/health.md)")

    @model_validator(mode="after")
    def _blocks(self):
        if self.production_steps % self.blocks:
            raise ConfigError("run.production_steps", self.production_steps,
                              f"must be a multiple of run.blocks = {self.blocks}")
        block = self.production_steps // self.blocks
        if block % self.sample_every:
            raise ConfigError("run.sample_every", self.sample_every,
                              f"must divide the block length {block} steps")
        return self


class Config(_Section):
    """One SRD simulation."""

    seed: int = Field(1, ge=0, lt=2**63)
    system: SystemConfig = SystemConfig()
    srd: SRDConfig = SRDConfig()
    shear: ShearConfig = ShearConfig()
    colloids: ColloidConfig | None = Field(None, description="none: pure SRD solvent")
    run: RunConfig = RunConfig()

    @model_validator(mode="before")
    @classmethod
    def _thermostat_default(cls, data):
        """Fill ``srd.thermostat`` when left out: see :func:`default_thermostat`."""
        if isinstance(data, dict) and isinstance(data.get("srd", {}), dict) and \
                "thermostat" not in data.get("srd", {}):
            shear, srd = data.get("shear", {}), data.get("srd", {})
            method = shear.get("method") if isinstance(shear, dict) else None
            data = {**data, "srd": {**srd, "thermostat": default_thermostat(
                method, srd.get("angular_momentum") is True)}}
        return data

    @model_validator(mode="after")
    def _geometry(self):
        nz = self.system.cells[2]
        particles = math.prod(self.system.cells) * self.system.density
        if particles > MAX_PARTICLES:
            raise ConfigError("system.cells", list(self.system.cells),
                              f"holds {particles:.3g} SRD particles at density "
                              f"{self.system.density:g}: must be <= {MAX_PARTICLES:.0e} "
                              "(memory)")
        if self.shear.method != "none" and self.shear.slabs > 4 * nz:
            raise ConfigError("shear.slabs", self.shear.slabs,
                              f"must be <= 4 per cell along z (<= {4 * nz})")
        col = self.colloids
        if col is not None:
            a0 = self.system.a0
            if col.radius < a0:
                raise ConfigError("colloids.radius", col.radius,
                                  f"must be >= system.a0 = {a0:g} (a colloid smaller than a "
                                  "collision cell has no resolved hydrodynamics; report: 2 a0)")
            from nanorheo.core.box import Box
            from nanorheo.md.build import count_for_phi, volume_fraction

            box = Box(*(n * a0 for n in self.system.cells))
            n = count_for_phi(box, col.radius, col.volume_fraction)
            if n < 1:
                one = volume_fraction(box, [col.radius])
                raise ConfigError("colloids.volume_fraction", col.volume_fraction,
                                  f"places no colloid of radius {col.radius:g} in this box "
                                  f"(one colloid is phi = {one:.3g})")
            actual = volume_fraction(box, np.full(n, col.radius))
            if actual > MAX_PACKING:
                raise ConfigError("colloids.volume_fraction", col.volume_fraction,
                                  f"gives {n} colloids, phi = {actual:.4f} in this box: must be "
                                  f"<= {MAX_PACKING}")
            edge = min(self.system.cells) * a0
            if edge <= 4.0 * col.radius:
                raise ConfigError("system.cells", list(self.system.cells),
                                  f"every box edge must exceed 2 colloid diameters "
                                  f"(> {4.0 * col.radius:g}) with colloids.radius = "
                                  f"{col.radius:g}")
            if self.shear.method == "couette":
                raise ConfigError("shear.method", self.shear.method,
                                  "must be 'muller-plathe', 'lees-edwards' or 'none' with "
                                  "colloids (no walls with colloids)")
            if self.srd.collision_period != 1:
                raise ConfigError("srd.collision_period", self.srd.collision_period,
                                  "must be 1 with colloids")
            if col.rule == "slip" and not self.srd.angular_momentum:
                raise ConfigError("colloids.rule", "slip",
                                  "needs srd.angular_momentum = true (and colloids.virtual = "
                                  "false): the standard collision does not keep angular "
                                  "momentum, and slip colloids then diffuse 1.25x too fast and "
                                  "feel 0.81x of Stokes' drag (docs/colloids.md)")
        if self.srd.angular_momentum and self.shear.method in ("couette", "lees-edwards"):
            raise ConfigError("shear.method", self.shear.method,
                              "must be 'muller-plathe' or 'none' with srd.angular_momentum = true "
                              "(periodic boxes only)")
        if self.srd.thermostat == "profile" and self.shear.method != "lees-edwards":
            raise ConfigError("srd.thermostat", "profile",
                              "needs shear.method = 'lees-edwards' (the imposed flow profile)")
        if self.shear.method == "lees-edwards" and self.srd.thermostat == "none":
            raise ConfigError("srd.thermostat", "none",
                              "must not be 'none' with shear.method = 'lees-edwards': the shear "
                              "heats the fluid without bound and the heat reads as viscosity; "
                              "leave it out (the profile thermostat) or use 'profile'")
        if self.shear.method == "lees-edwards" and self.srd.collision_period != 1:
            raise ConfigError("srd.collision_period", self.srd.collision_period,
                              "must be 1 with shear.method = 'lees-edwards'")
        return self

    @property
    def dt(self) -> float:
        """Streaming time step dt = lambda a0 / sqrt(kT/m) [time]."""
        s = self.system
        return self.srd.mean_free_path * s.a0 / math.sqrt(s.kT / s.mass) / \
            self.srd.collision_period


def default_thermostat(method: str | None, angular_momentum: bool) -> str:
    """The thermostat of a run whose input leaves ``srd.thermostat`` out: ``"profile"`` for
    Lees–Edwards shear (the shear's heat leaves relative to the imposed flow, without touching
    the collisions; without one the fluid heats without bound), ``"mbs"`` for SRD+a (its
    collision does not keep the energy), else ``"none"`` (the SRD collision and the
    Müller-Plathe swaps keep the energy exactly)."""
    if method == "lees-edwards":
        return "profile"
    return "mbs" if angular_momentum else "none"


def _allowed_range(loc: tuple, root: type[BaseModel]) -> str | None:
    """'must be in (0, 180]' from the Field bounds of the field at ``loc`` of ``root``, if it
    has any."""
    model, info = root, None
    for part in loc:
        if not (isinstance(model, type) and issubclass(model, BaseModel)):
            break
        info = model.model_fields.get(part)
        if info is None:
            return None
        model = info.annotation
        # an optional section (``X | None``): its model class
        model = next((a for a in getattr(model, "__args__", ()) if isinstance(a, type)
                      and issubclass(a, BaseModel)), model)
    if info is None:
        return None
    lo = hi = None
    for m in info.metadata:
        for attr, bracket in (("gt", "("), ("ge", "[")):
            if getattr(m, attr, None) is not None:
                lo = f"{bracket}{getattr(m, attr)}"
        for attr, bracket in (("lt", ")"), ("le", "]")):
            if getattr(m, attr, None) is not None:
                hi = f"{getattr(m, attr)}{bracket}"
    if lo is None and hi is None:
        return None
    return f"must be in {lo or '(-inf'}, {hi or 'inf)'}"


def one_line(err: ValidationError, root: type[BaseModel]) -> ConfigError:
    """The first validation error of a ``root`` model as a ConfigError ``field = value:
    rule``."""
    e = err.errors()[0]
    inner = e.get("ctx", {}).get("error")
    if isinstance(inner, ConfigError):
        return inner
    loc = ".".join(str(p) for p in e["loc"]) or "config"
    if e["type"] == "extra_forbidden":
        rule = "unknown key (not in the input schema)"
    elif e["type"] in ("greater_than", "greater_than_equal", "less_than", "less_than_equal"):
        rule = _allowed_range(e["loc"], root) or e["msg"]
    else:
        rule = e["msg"]
    if len(err.errors()) > 1:
        rule += f" (and {len(err.errors()) - 1} more errors)"
    value = e.get("input")
    return ConfigError(loc, "{...}" if isinstance(value, dict) else value, rule)


def parse(data: dict):
    """Validate a dict against the schema; raise a one-line :class:`ConfigError`. An input
    with an ``[md]`` section is an explicit-solvent MD run (:mod:`nanorheo.io.md_config`),
    any other an SRD run (:class:`Config`)."""
    if isinstance(data, dict) and "md" in data:
        from nanorheo.io.md_config import MDConfig

        root = MDConfig
    else:
        root = Config
    try:
        return root.model_validate(data)
    except ValidationError as err:
        raise one_line(err, root) from None


def load(path: str | Path):
    """Read and validate a TOML file (:func:`parse`); malformed TOML is reported with its line
    number."""
    path = input_file(path, "config")
    try:
        data = tomllib.loads(path.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as err:
        raise ConfigError("config", str(path), f"is not UTF-8 text ({err.reason} at byte "
                          f"{err.start})") from None
    except tomllib.TOMLDecodeError as err:
        raise ConfigError("config", str(path), f"malformed TOML: {err}") from None
    except OSError as err:
        raise ConfigError("config", str(path), f"cannot be read ({describe(err)})") from None
    return parse(data)


def default() -> Config:
    """The built-in default: the relative viscosity of a colloid suspension at phi = 0.2
    (``examples/suspension_viscosity.toml``)."""
    return parse(DEFAULT)


#: the built-in default run (see :func:`default`)
DEFAULT = {
    "system": {"cells": [16, 16, 32]},
    "colloids": {"volume_fraction": 0.2},
    "shear": {"swap_period": 5, "slabs": 32},
    "run": {"equilibration_steps": 2000, "production_steps": 60000, "blocks": 10,
            "trajectory_every": 4000, "checkpoint_every": 10000, "log_every": 1000},
}
