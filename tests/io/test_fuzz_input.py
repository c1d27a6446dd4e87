"""Generated input files, valid and invalid across every section: `nanorheo run` either runs
(capped at a few steps) or prints a one-line error; it never ends in a traceback."""

import tomllib
from pathlib import Path

import pytest
import tomli_w
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from nanorheo import cli
from nanorheo.io import config as cfg

JUNK = st.one_of(st.integers(-10**12, 10**12), st.floats(allow_nan=True, allow_infinity=True),
                 st.booleans(), st.text(max_size=6), st.lists(st.integers(-3, 40), max_size=4),
                 st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))


def _field(valid):
    """A field's value: mostly plausible, sometimes junk of any type."""
    return st.one_of(valid, valid, valid, valid, valid, valid, JUNK)


def _floats(lo, hi):
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


SECTIONS = {
    "system": {"cells": st.lists(st.integers(1, 14), min_size=3, max_size=3),
               "a0": _floats(0.5, 2.0), "density": _floats(2.0, 8.0), "kT": _floats(0.2, 3.0),
               "mass": _floats(0.2, 3.0), "flow": st.lists(_floats(-0.2, 0.2), min_size=3,
                                                           max_size=3)},
    "srd": {"rule": st.sampled_from(["random-axis", "lammps"]),
            "alpha": _floats(1.0, 200.0), "mean_free_path": _floats(0.02, 3.0),
            "shift": st.booleans(), "thermostat": st.sampled_from(
                ["none", "mbs", "rescale", "profile"]),
            "collision_period": st.integers(1, 3), "sort_every": st.integers(0, 40),
            "angular_momentum": st.booleans()},
    "shear": {"method": st.sampled_from(["muller-plathe", "couette", "lees-edwards", "none"]),
              "shear_rate": _floats(0.0005, 0.2), "wall_velocity": _floats(0.05, 2.0),
              "swap_period": st.integers(1, 20), "swaps": st.integers(1, 4),
              "slabs": st.integers(2, 14).map(lambda k: 2 * k), "exclude": st.integers(0, 3)},
    "colloids": {"volume_fraction": _floats(0.005, 0.6), "radius": _floats(0.8, 3.0),
                 "rule": st.sampled_from(["no-slip", "bounce-back", "slip"]),
                 "md_steps": st.integers(1, 6), "density_ratio": _floats(0.3, 5.0),
                 "potential": st.sampled_from(["wca-expand", "none"]),
                 "epsilon": _floats(0.3, 20.0), "range": _floats(0.1, 1.5),
                 "virtual": st.booleans(), "virtual_density_ratio": _floats(0.3, 6.0),
                 "inside": st.sampled_from(["push-out", "warn", "error"])},
    "run": {"equilibration_steps": st.integers(0, 40), "production_steps": st.integers(1, 120),
            "blocks": st.integers(1, 6), "sample_every": st.integers(1, 12),
            "log_every": st.integers(1, 30), "trajectory_every": st.integers(0, 20),
            "trajectory_max_particles": st.integers(1, 60),
            "checkpoint_every": st.integers(0, 30), "health_every": st.integers(1, 20)},
}


@st.composite
def inputs(draw):
    """A config dict: each section present or not (colloids often absent), each field present
    or not. Half the inputs are plausible throughout (a run length consistent with its blocks:
    most of them run), half carry junk: any field of any type, now and then an unknown key or a
    section of the wrong type."""
    junky = draw(st.booleans())
    field = _field if junky else (lambda v: v)
    data = {}
    if draw(st.booleans()):
        data["seed"] = draw(field(st.integers(0, 2**40)))
    for name, fields in SECTIONS.items():
        if not draw(st.integers(0, 3)):  # 1 in 4 left out (colloids: the pure fluid)
            continue
        if junky and not draw(st.integers(0, 20)):
            data[name] = draw(JUNK)
            continue
        section = {k: draw(field(v)) for k, v in fields.items() if draw(st.booleans())}
        if name == "run" and not junky:
            blocks, every = draw(st.integers(2, 5)), draw(st.integers(1, 10))
            section.update(blocks=blocks, sample_every=every,
                           production_steps=blocks * every * draw(st.integers(1, 4)))
        if junky and not draw(st.integers(0, 15)):
            section[draw(st.text(min_size=1, max_size=5))] = 1
        data[name] = section
    return data


def _toml(data: dict) -> str | None:
    try:
        text = tomli_w.dumps(data)
        tomllib.loads(text)
        return text
    except (TypeError, ValueError):  # NaN keys, None, ... that TOML cannot hold
        return None


def check_one(data: dict, root: Path, capsys) -> int:
    text = _toml(data)
    if text is None:
        return -1
    path = root / "input.toml"
    path.write_text(text)
    code = cli.main(["run", str(path), "--out", str(root / "out"), "--quiet", "--fresh",
                     "--max-steps", "8", "--threads", "1"])
    captured = capsys.readouterr()
    assert code in (0, 2, 3), (code, data)
    if code:
        lines = captured.err.strip().splitlines()
        assert lines and lines[-1].startswith("nanorheo: ") and len(lines[-1]) < 2000, data
    else:
        assert "status partial" in captured.out or "status complete" in captured.out
    return code


def _settings(n):
    return settings(max_examples=n, deadline=None, derandomize=True, database=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture,
                                           HealthCheck.too_slow, HealthCheck.data_too_large])


@_settings(120)
@given(data=inputs())
def test_generated_inputs_run_or_fail_in_one_line(data, tmp_path_factory, capsys):
    check_one(data, tmp_path_factory.mktemp("fuzz"), capsys)


@pytest.mark.slow
@_settings(1000)
@given(data=inputs())
def test_generated_inputs_run_or_fail_in_one_line_1000(data, tmp_path_factory, capsys):
    check_one(data, tmp_path_factory.mktemp("fuzz"), capsys)


def test_a_huge_box_is_refused_before_allocation():
    with pytest.raises(cfg.ConfigError, match=r"system.cells = \[4096, 4096, 4096\]: holds "):
        cfg.parse({"system": {"cells": [4096, 4096, 4096]}})
