"""Every shipped example loads and runs (shortened)."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from nanorheo import cli
from nanorheo.core.errors import ConfigError
from nanorheo.io import config as cfg
from nanorheo.run import srd_shear

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _is_suspension(path) -> bool:
    return "suspension" in tomllib.loads(path.read_text())


@pytest.mark.parametrize("path", [p for p in sorted(EXAMPLES.glob("*.toml"))
                                  if not _is_suspension(p)], ids=lambda p: p.name)
def test_toml_example_runs(path):
    config = cfg.load(path)
    short = cfg.parse({**config.model_dump(mode="json"),
                       "run": {"equilibration_steps": 50, "production_steps": 200,
                               "blocks": 2}})
    res = srd_shear.run(short, None, progress=False)
    assert res["steps"] == 250 and res["measured"]["viscosity"]["value"] > 0


def test_python_example_runs(capsys):
    """The Python example, with its run length cut down."""
    src = (EXAMPLES / "srd_viscosity.py").read_text()
    assert "STEPS_EQ, STEPS = 2000, 20000" in src
    code = src.replace("STEPS_EQ, STEPS = 2000, 20000", "STEPS_EQ, STEPS = 100, 1000")
    exec(compile(code, str(EXAMPLES / "srd_viscosity.py"), "exec"), {"__name__": "__main__"})
    assert "(theory 2.4959)" in capsys.readouterr().out


def test_default_example_is_the_builtin_default():
    assert cfg.load(EXAMPLES / "suspension_viscosity.toml") == cfg.default()


@pytest.mark.parametrize("path", [p for p in sorted(EXAMPLES.glob("*.toml"))
                                  if _is_suspension(p)], ids=lambda p: p.name)
def test_suspension_example_designs(path, capsys):
    assert cli.main(["design", "srd", str(path)]) == 0
    assert "dt = " in capsys.readouterr().out


def test_resolved_example_is_the_default_at_radius_3():
    """``suspension_resolved.toml`` is the default suspension scaled to R = 3 a0: box and slabs
    by 1.5, so it holds the default's colloids at every phi."""
    from nanorheo.studies.suspension import at_radius

    resolved = cfg.load(EXAMPLES / "suspension_resolved.toml")
    assert resolved == cfg.parse(at_radius(cfg.DEFAULT, 3.0))
    default = cfg.default()
    assert tuple(resolved.system.cells) == (24, 24, 48) and resolved.shear.slabs == 48
    volume = np.prod(resolved.system.cells) / np.prod(default.system.cells)
    assert volume == pytest.approx((3.0 / default.colloids.radius) ** 3)
    with pytest.raises(ConfigError, match="colloids"):
        at_radius({"system": {"cells": [8, 8, 8]}}, 3.0)
