"""Every field of the input schema rejects bad values with a one-line, field-naming message."""

import pytest

from nanorheo.io import config as cfg
from nanorheo.io.config import Config, ConfigError

# (dotted field, bad value, text the message must contain)
BAD = [
    ("seed", -1, "must be in [0, "),
    ("system.cells", [10, 0, 20], "system.cells[y] = 0: must be in 1..4096"),
    ("system.a0", 0.0, "must be in (0, inf)"),
    ("system.density", 1.0, "must be in [2.0, 100.0]"),
    ("system.kT", -1.0, "must be in (0, 1000000.0]"),
    ("system.mass", 0.0, "must be in (0, 1000000.0]"),
    ("system.flow", [1.0, 2.0], "system.flow"),
    ("srd.rule", "bogus", "'random-axis' or 'lammps'"),
    ("srd.alpha", 270.0, "must be in (0, 180]"),
    ("srd.mean_free_path", 0.0, "must be in (0, 10.0]"),
    ("srd.shift", "sometimes", "valid boolean"),
    ("srd.thermostat", "nose", "'none', 'mbs', 'rescale' or 'profile'"),
    ("srd.collision_period", 0, "must be in [1, 1000]"),
    ("srd.sort_every", -1, "must be in [0, 1000000]"),
    ("srd.angular_momentum", "perhaps", "valid boolean"),
    ("shear.method", "lees", "'muller-plathe', 'couette', 'lees-edwards' or 'none'"),
    ("shear.shear_rate", 0.0, "must be in (0, 10.0]"),
    ("shear.wall_velocity", 0.0, "must be in (0, 100.0]"),
    ("shear.swap_period", 0, "must be in [1, 1000000]"),
    ("shear.swaps", 0, "must be in [1, 1000]"),
    ("shear.slabs", 21, "shear.slabs = 21: must be even"),
    ("shear.exclude", 4, "must leave >= 3 slabs per branch"),
    ("colloids.volume_fraction", 0.7, "must be in (0, 0.64) (random close packing is 0.64)"),
    ("colloids.radius", 0.0, "must be in (0, 1000.0]"),
    ("colloids.rule", "sticky", "'no-slip', 'bounce-back' or 'slip'"),
    ("colloids.md_steps", 0, "must be in [1, 1000]"),
    ("colloids.density_ratio", -1.0, "must be in (0, 10000.0]"),
    ("colloids.potential", "dlvo", "'wca-expand' or 'none'"),
    ("colloids.epsilon", 0.0, "must be in (0, 10000.0]"),
    ("colloids.range", 0.0, "must be in (0, 100.0]"),
    ("colloids.virtual", "maybe", "valid boolean"),
    ("colloids.virtual_density_ratio", 25.0, "must be in (0, 20.0]"),
    ("colloids.inside", "ignore", "'push-out', 'warn' or 'error'"),
    ("run.equilibration_steps", -5, "must be in [0, "),
    ("run.production_steps", 0, "must be in [1, "),
    ("run.blocks", 1, "must be in [2, 100000]"),
    ("run.sample_every", 0, "must be in [1, 1000000]"),
    ("run.log_every", 0, "must be in [1, "),
    ("run.trajectory_every", -1, "must be in [0, "),
    ("run.trajectory_max_particles", 0, "must be in [1, "),
    ("run.checkpoint_every", -1, "must be in [0, "),
    ("run.health_every", 0, "must be in [1, "),
]


def _nested(dotted: str, value) -> dict:
    parts = dotted.split(".")
    d: dict = {parts[-1]: value}
    for p in reversed(parts[:-1]):
        d = {p: d}
    return d


@pytest.mark.parametrize("field,value,expected", BAD, ids=[b[0] for b in BAD])
def test_each_field_rejects_bad_value(field, value, expected):
    with pytest.raises(ConfigError) as err:
        cfg.parse(_nested(field, value))
    msg = str(err.value)
    assert "\n" not in msg
    assert msg.startswith(field.split("[")[0]), msg
    assert expected in msg, msg


SECTIONS = {"system": cfg.SystemConfig, "srd": cfg.SRDConfig, "shear": cfg.ShearConfig,
            "colloids": cfg.ColloidConfig, "run": cfg.RunConfig}


def test_every_schema_field_has_a_rejection_test():
    fields = {name for name in Config.model_fields if name not in SECTIONS}
    for section, model in SECTIONS.items():
        fields |= {f"{section}.{name}" for name in model.model_fields}
    assert fields == {b[0] for b in BAD}


@pytest.mark.parametrize("data,field", [
    ({"bogus": 1}, "bogus"),
    ({"srd": {"alhpa": 90}}, "srd.alhpa"),
    ({"run": {"steps": 10}}, "run.steps"),
])
def test_unknown_keys_rejected(data, field):
    with pytest.raises(ConfigError, match=rf"^{field} = .*unknown key"):
        cfg.parse(data)


@pytest.mark.parametrize("data,message", [
    ({"colloids": {"volume_fraction": 0.6}},
     "colloids.volume_fraction = 0.6: must be <= 0.55 (random packings beyond do not converge"),
    ({"colloids": {"radius": 0.5}},
     "colloids.radius = 0.5: must be >= system.a0 = 1 (a colloid smaller than a collision cell"),
    ({"colloids": {"radius": 5.0}},
     "system.cells = [10, 10, 20]: every box edge must exceed 2 colloid diameters (> 20)"),
    ({"colloids": {}, "shear": {"method": "couette"}},
     "shear.method = 'couette': must be 'muller-plathe', 'lees-edwards' or 'none' with "
     "colloids"),
    ({"srd": {"thermostat": "profile"}},
     "srd.thermostat = 'profile': needs shear.method = 'lees-edwards'"),
    ({"shear": {"method": "lees-edwards"}, "srd": {"collision_period": 2}},
     "srd.collision_period = 2: must be 1 with shear.method = 'lees-edwards'"),
    ({"colloids": {}, "srd": {"collision_period": 2}},
     "srd.collision_period = 2: must be 1 with colloids"),
    ({"colloids": {"rule": "slip"}},
     "colloids.rule = 'slip': needs srd.angular_momentum = true (and colloids.virtual = false): "
     "the standard collision does not keep angular momentum"),
    ({"srd": {"angular_momentum": True, "thermostat": "profile"}},
     "srd.thermostat = 'profile': must be 'mbs' or 'rescale' with srd.angular_momentum = true"),
    ({"srd": {"angular_momentum": True, "thermostat": "none"}},
     "srd.thermostat = 'none': must be 'mbs' or 'rescale' with srd.angular_momentum = true "
     "(the angular-momentum-conserving collision does not keep the energy"),
    ({"shear": {"method": "lees-edwards"}, "srd": {"thermostat": "none"}},
     "srd.thermostat = 'none': must not be 'none' with shear.method = 'lees-edwards': the shear "
     "heats the fluid without bound"),
    ({"srd": {"angular_momentum": True}, "shear": {"method": "couette"}},
     "shear.method = 'couette': must be 'muller-plathe' or 'none' with srd.angular_momentum"),
])
def test_colloid_rules(data, message):
    with pytest.raises(ConfigError) as err:
        cfg.parse(data)
    assert str(err.value).startswith(message), str(err.value)


def test_cross_field_rules():
    with pytest.raises(ConfigError, match=r"srd.shift = False: must be true when"):
        cfg.parse({"srd": {"shift": False, "mean_free_path": 0.2}})
    assert cfg.parse({"srd": {"shift": False, "mean_free_path": 0.6}}).srd.shift is False
    with pytest.raises(ConfigError, match=r"srd.alpha = 120.0: must be 90 for rule = 'lammps'"):
        cfg.parse({"srd": {"rule": "lammps", "alpha": 120.0}})
    with pytest.raises(ConfigError, match=r"run.production_steps = 1001: must be a multiple"):
        cfg.parse({"run": {"production_steps": 1001}})
    with pytest.raises(ConfigError, match=r"run.sample_every = 7: must divide the block"):
        cfg.parse({"run": {"production_steps": 2000, "blocks": 10, "sample_every": 7}})
    with pytest.raises(ConfigError, match=r"shear.slabs = 100: must be <= 4 per cell"):
        cfg.parse({"system": {"cells": [4, 4, 20]}, "shear": {"slabs": 100, "exclude": 0}})


def test_malformed_toml_reports_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text("seed = 1\n[srd]\nalpha = = 90\n")
    with pytest.raises(ConfigError, match=r"malformed TOML: .*line 3"):
        cfg.load(p)


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        cfg.load(tmp_path / "nope.toml")


def test_thermostat_left_out_follows_the_shear():
    """Left out, the thermostat is the one the run needs to hold its temperature: the profile
    thermostat under Lees–Edwards shear, mbs for SRD+a, none otherwise (energy-conserving)."""
    assert cfg.parse({"shear": {"method": "lees-edwards"}}).srd.thermostat == "profile"
    assert cfg.parse({"srd": {"angular_momentum": True}}).srd.thermostat == "mbs"
    assert cfg.parse({}).srd.thermostat == "none"
    assert cfg.parse({"shear": {"method": "couette"}}).srd.thermostat == "none"
    explicit = {"shear": {"method": "lees-edwards"}, "srd": {"thermostat": "mbs"}}
    assert cfg.parse(explicit).srd.thermostat == "mbs"


def test_dt_from_mean_free_path():
    c = cfg.parse({"system": {"kT": 4.0, "mass": 1.0, "a0": 2.0},
                   "srd": {"mean_free_path": 0.5, "collision_period": 5}})
    # lambda = dt_srd sqrt(kT/m) = 0.5 a0 = 1.0 -> dt_srd = 0.5; streaming dt = dt_srd / 5
    assert c.dt == pytest.approx(0.1)


def test_the_config_and_the_integrator_share_the_virtual_density_default():
    from nanorheo.srd.coupled import VIRTUAL_DENSITY_RATIO

    assert cfg.ColloidConfig().virtual_density_ratio == VIRTUAL_DENSITY_RATIO
