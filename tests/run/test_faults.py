"""Faults a long campaign meets: ``kill -9`` at any moment (during a checkpoint write too) and a
full disk. The rerun continues bit-identically from the last checkpoint; nothing is left
half-written."""

import csv
import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import gsd.hoomd
import numpy as np
import pytest
from inputs import small_fluid_toml

from nanorheo import cli

CONFIG = small_fluid_toml(seed=4, equilibration_steps=200, production_steps=4800, blocks=4,
                          log_every=100, trajectory_every=250, trajectory_max_particles=50,
                          checkpoint_every=500, health_every=50)


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    """The input and an uninterrupted run of it (in a child process, as the killed ones)."""
    root = tmp_path_factory.mktemp("faults")
    path = root / "run.toml"
    path.write_text(CONFIG)
    straight = root / "straight"
    assert _nanorheo(path, straight).wait(timeout=300) == 0
    return path, straight


def _nanorheo(config, out, script=None):
    """`nanorheo run` in a child process (``script``: Python run before it, e.g. a patch)."""
    args = ["run", str(config), "--out", str(out), "--quiet", "--threads", "1"]
    code = (script or "") + f"\nimport sys\nfrom nanorheo.cli import main\nsys.exit(main({args!r}))"
    env = {**os.environ, "NUMBA_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def _same_run(out, straight):
    """Final state, results, log (but its wall-time column) and trajectory all equal."""
    a = json.loads((out / "results.json").read_text())
    b = json.loads((straight / "results.json").read_text())
    assert a["status"] == b["status"] == "complete"
    assert a["final_state"]["hash"] == b["final_state"]["hash"]
    assert a["measured"] == b["measured"]
    assert [c["measured"] for c in a["health"]["checks"]] == \
        [c["measured"] for c in b["health"]["checks"]]

    def log(d):
        return [r[:-1] for r in csv.reader((d / "log.csv").open())]

    assert log(out) == log(straight)
    with gsd.hoomd.open(out / "trajectory.gsd") as x, \
            gsd.hoomd.open(straight / "trajectory.gsd") as y:
        assert [f.configuration.step for f in x] == [f.configuration.step for f in y]
        assert np.array_equal(x[-1].particles.position, y[-1].particles.position)
    assert not list(out.glob(".*.tmp")), "a half-written temporary file was left behind"


def _logged_step(out) -> int:
    try:
        rows = (out / "log.csv").read_text().splitlines()
        return int(rows[-1].split(",")[0]) if len(rows) > 1 else 0
    except (OSError, ValueError, IndexError):
        return 0


@pytest.mark.parametrize("seed", [1, 2])
def test_kill_9_at_random_moments_then_resume_is_bit_identical(case, tmp_path, seed):
    """Killed twice mid-run at random steps (seeded), then run to the end: the same run."""
    config, straight = case
    out = tmp_path / "killed"
    rng = np.random.default_rng(seed)
    for target in sorted(rng.integers(100, 4900, size=2)):
        proc = _nanorheo(config, out)
        while _logged_step(out) < target and proc.poll() is None:
            time.sleep(0.002)
        proc.send_signal(signal.SIGKILL)
        assert proc.wait(timeout=60) == -signal.SIGKILL, "the run ended before the kill"
    assert _nanorheo(config, out).wait(timeout=300) == 0
    _same_run(out, straight)


#: in the child: die by SIGKILL halfway through writing the 3rd checkpoint
_DIE_IN_CHECKPOINT = textwrap.dedent("""
    import os, signal, tempfile
    from pathlib import Path
    from nanorheo.io import checkpoint
    real, calls = checkpoint.atomic_write_bytes, []
    def dying(path, data):
        calls.append(path)
        if len(calls) == 3:
            fd, tmp = tempfile.mkstemp(dir=Path(path).parent, prefix="." + Path(path).name
                                       + ".", suffix=".tmp")
            os.write(fd, data[: len(data) // 2])
            os.kill(os.getpid(), signal.SIGKILL)
        real(path, data)
    checkpoint.atomic_write_bytes = dying
""")


def test_kill_9_during_a_checkpoint_write_keeps_the_previous_one(case, tmp_path):
    config, straight = case
    out = tmp_path / "killed"
    proc = _nanorheo(config, out, _DIE_IN_CHECKPOINT)
    assert proc.wait(timeout=300) == -signal.SIGKILL
    assert list(out.glob(".checkpoint.npz.*.tmp")), "the test did not die inside the write"
    with np.load(out / "checkpoint.npz") as ck:  # the previous checkpoint, whole
        assert int(ck["timestep"]) == 1000
    assert _nanorheo(config, out).wait(timeout=300) == 0
    _same_run(out, straight)


def test_disk_full_during_the_run_is_one_line_and_loses_nothing(case, tmp_path, monkeypatch,
                                                                capsys):
    """ENOSPC at the 4th checkpoint write: exit 2, one line; the 3rd checkpoint is whole and
    the rerun (disk freed) ends as the uninterrupted run."""
    from nanorheo.io import checkpoint

    config, straight = case
    out = tmp_path / "full"
    real, calls = checkpoint.atomic_write_bytes, []

    def full(path, data):
        calls.append(path)
        if len(calls) == 4:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
        real(path, data)

    monkeypatch.setattr(checkpoint, "atomic_write_bytes", full)
    assert cli.main(["run", str(config), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith(f"nanorheo: error: {out / 'checkpoint.npz'}: no space left on device")
    with np.load(out / "checkpoint.npz") as ck:
        assert int(ck["timestep"]) == 1500
    monkeypatch.setattr(checkpoint, "atomic_write_bytes", real)
    assert cli.main(["run", str(config), "--out", str(out), "--quiet"]) == 0
    _same_run(out, straight)


def test_atomic_write_leaves_the_old_file_when_the_disk_is_full(tmp_path, monkeypatch):
    from nanorheo.io import files

    target = tmp_path / "results.json"
    files.atomic_write_json(target, {"a": 1})

    def no_space(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "fsync", no_space)
    with pytest.raises(OSError):
        files.atomic_write_json(target, {"a": 2})
    assert json.loads(target.read_text()) == {"a": 1}
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results.json"]
