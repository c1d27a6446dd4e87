"""Every path argument of every command is checked before any work starts: one line naming the
argument, exit code 2 (the bad-path table of docs/health.md)."""

import errno
import os
import tempfile
from pathlib import Path

import pytest
from inputs import small_fluid_toml

from nanorheo import cli

GOOD = small_fluid_toml(equilibration_steps=0, production_steps=20, blocks=2, sample_every=10,
                        trajectory_every=0)

#: (command words before the argument, how the argument is given, its name in the message)
CONFIG_ARGS = [
    (["run"], "positional", "config"),
    (["design", "srd"], "positional", "config"),
    (["study", "viscosity-phi"], "positional", "config"),
    (["study", "diffusion-phi"], "positional", "config"),
    (["study", "viscosity-rate"], "positional", "config"),
]
OUT_ARGS = [
    ["run"],
    ["study", "viscosity-phi"],
    ["study", "diffusion-phi"],
    ["study", "viscosity-rate"],
    ["study", "drag-array"],
    ["study", "sphere-drag"],
    ["study", "pair-shear"],
]


@pytest.fixture
def where(tmp_path):
    good = tmp_path / "good.toml"
    good.write_text(GOOD)
    afile = tmp_path / "afile"
    afile.write_text("x")
    (tmp_path / "adir").mkdir()
    binary = tmp_path / "binary.toml"
    binary.write_bytes(b"seed = 1\n\xff\xfe\n")
    malformed = tmp_path / "malformed.toml"
    malformed.write_text("[system\n")
    return tmp_path


def _main(argv, capsys) -> tuple[int, str]:
    code = cli.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return code, err[-1] if err else ""


CONFIG_CASES = [
    ("missing", "nope.toml", "file not found"),
    ("directory", "adir", "is a directory, not a file"),
    ("under a file", "afile/x.toml", "is a file, not a directory"),
    ("not UTF-8", "binary.toml", "is not UTF-8 text"),
    ("malformed", "malformed.toml", "malformed TOML"),
]


@pytest.mark.parametrize("words,how,name", CONFIG_ARGS, ids=lambda x: " ".join(x)
                         if isinstance(x, list) else x)
@pytest.mark.parametrize("case,arg,message", CONFIG_CASES, ids=[c[0] for c in CONFIG_CASES])
def test_bad_config_argument(where, capsys, words, how, name, case, arg, message):
    if case == "malformed" and words[0] == "design":
        message = "malformed TOML"
    code, line = _main([*words, str(where / arg)], capsys)
    assert code == 2
    assert line.startswith(f"nanorheo: error: {name} = '{where / arg}': ") and message in line


OUT_CASES = [
    ("a file", "afile", "is a file, not a directory"),
    ("under a file", "afile/run", "'{where}/afile' is a file, not a directory"),
]


@pytest.mark.parametrize("words", OUT_ARGS, ids=lambda w: " ".join(w))
@pytest.mark.parametrize("case,arg,message", OUT_CASES, ids=[c[0] for c in OUT_CASES])
def test_bad_out_argument(where, capsys, words, case, arg, message):
    code, line = _main([*words, "--out", str(where / arg)], capsys)
    assert code == 2
    assert line.startswith(f"nanorheo: error: --out = '{where / arg}': ")
    assert message.format(where=where) in line


def test_refit_argument(where, capsys):
    for arg, message in (("nope", "directory not found"), ("afile", "is a file, not a directory")):
        code, line = _main(["study", "diffusion-phi", "--refit", str(where / arg)], capsys)
        assert code == 2 and line == f"nanorheo: error: --refit = '{where / arg}': {message}"


def test_out_with_missing_parents_is_created(where, capsys):
    out = where / "new" / "deeper" / "run"
    assert cli.main(["run", str(where / "good.toml"), "--out", str(out), "--quiet"]) == 0
    assert (out / "results.json").exists()


def test_out_of_a_different_input_is_refused_then_replaced_with_fresh(where, capsys):
    out = where / "run"
    assert cli.main(["run", str(where / "good.toml"), "--out", str(out), "--quiet"]) == 0
    other = where / "other.toml"
    other.write_text("seed = 9\n" + GOOD)
    code, line = _main(["run", str(other), "--out", str(out), "--quiet"], capsys)
    assert code == 2 and "holds a run of a different input" in line and "--fresh" in line
    assert cli.main(["run", str(other), "--out", str(out), "--quiet", "--fresh"]) == 0


def test_study_point_of_a_different_input_is_refused_before_any_run(where, capsys):
    """viscosity-phi checks every point's directory before the first point runs."""
    import tomli_w

    base = where / "base.toml"
    base.write_text(tomli_w.dumps({"system": {"cells": [12, 12, 12]},
                                   "colloids": {"volume_fraction": 0.1},
                                   "shear": {"slabs": 12, "swap_period": 6},
                                   "run": {"equilibration_steps": 0, "production_steps": 1000,
                                           "blocks": 2, "trajectory_every": 0}}))
    out = where / "study"
    (out / "phi_0.200").mkdir(parents=True)
    (out / "phi_0.200" / "results.json").write_text('{"fingerprint": "0123456789abcdef"}')
    code, line = _main(["study", "viscosity-phi", str(base), "--phi", "0.1,0.2", "--steps",
                        "1000", "--out", str(out)], capsys)
    assert code == 2 and f"--out = '{out / 'phi_0.200'}': holds a run of a different input" \
        in line
    assert not (out / "phi_0.100").exists()  # nothing ran


def test_out_on_a_full_disk_is_refused_before_the_run(where, capsys, monkeypatch):
    from nanorheo.io import paths

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(paths.tempfile, "mkstemp", full)
    code, line = _main(["run", str(where / "good.toml"), "--out", str(where / "x")], capsys)
    assert code == 2
    assert line == f"nanorheo: error: --out = '{where / 'x'}': cannot be written (no space " \
                   "left on device)"


def test_read_only_file_system(capsys):
    code, line = _main(["run", "--out", "/sys/nanorheo-run"], capsys)
    assert code == 2 and line.startswith("nanorheo: error: --out = '/sys/nanorheo-run': "
                                         "cannot be written (")


def test_no_permission(where, capsys, monkeypatch):
    """A config without read permission, an --out without write permission. As root (who
    passes every permission check) the OS refusals are simulated at the same calls."""
    from nanorheo.io import paths

    secret, locked = where / "secret.toml", where / "locked"
    secret.write_text(GOOD)
    locked.mkdir()
    if os.geteuid() == 0:
        real_access = paths.os.access
        monkeypatch.setattr(paths.os, "access",
                            lambda p, mode: False if Path(p) == secret else real_access(p, mode))

        real_mkstemp = tempfile.mkstemp

        def denied(*args, dir=None, **kwargs):
            if Path(dir).is_relative_to(locked):
                raise PermissionError(errno.EACCES, os.strerror(errno.EACCES))
            return real_mkstemp(*args, dir=dir, **kwargs)

        monkeypatch.setattr(paths.tempfile, "mkstemp", denied)
    else:
        secret.chmod(0o000)
        locked.chmod(0o555)
    code, line = _main(["run", str(secret)], capsys)
    assert code == 2
    assert line == f"nanorheo: error: config = '{secret}': cannot be read (no read permission)"
    code, line = _main(["run", str(where / "good.toml"), "--out", str(locked)], capsys)
    assert code == 2
    assert line == f"nanorheo: error: --out = '{locked}': cannot be written (permission denied)"
