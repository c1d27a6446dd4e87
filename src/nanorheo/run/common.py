"""What every ``nanorheo run`` shares, whatever the solver: the input's fingerprint, the
refusal of an output directory that holds another run, and :func:`execute`, which resumes
from ``out/checkpoint.npz``, adds the log, trajectory and checkpoint writers, runs, and on any
ending (complete, partial, Ctrl-C, a health stop, a crash) leaves a checkpoint and results.json
that say what happened.

A job (``run/srd_shear.py``, ``run/md.py``) provides ``sim``, ``health``, ``total_steps``,
``description``, ``advance(steps, progress)``, ``log_writer(path)``, ``results(status)``,
``write_outputs(out, results)`` and optionally ``point_diameter`` (the GSD diameter of its
point particles).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

import nanorheo
from nanorheo.core.errors import ConfigError, SimulationError
from nanorheo.io import checkpoint
from nanorheo.io.files import append_line, remove_stale_temporaries
from nanorheo.io.paths import output_dir

#: what a run directory's results.json says of the run (``status``)
STATUSES = ("complete", "warning", "partial", "stopped", "interrupted", "failed")
#: [run] keys that do not change the trajectory (left out of the fingerprint)
OUTPUT_KEYS = ("log_every", "trajectory_every", "trajectory_max_particles", "checkpoint_every",
               "health_every")


def fingerprint(config) -> str:
    """Hash of everything in ``config`` that determines the trajectory (not output
    intervals)."""
    d = config.model_dump(mode="json")
    for k in OUTPUT_KEYS:
        d["run"].pop(k)
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def check_resumable(out: Path, fp: str, fresh: bool) -> None:
    """Refuse an output directory that holds a run of a different input (unless ``fresh``)."""
    if fresh:
        return
    found = None
    ckpt, res = out / "checkpoint.npz", out / "results.json"
    try:
        if ckpt.exists():
            with np.load(ckpt, allow_pickle=False) as data:
                found = str(data["fingerprint"])
        elif res.exists():
            found = json.loads(res.read_text()).get("fingerprint", fp)
    except (OSError, ValueError, KeyError) as err:
        raise ConfigError("--out", str(out), f"holds an unreadable run ({type(err).__name__}: "
                          f"{err}); use --fresh to start again") from None
    if found is not None and found != fp:
        raise ConfigError("--out", str(out), f"holds a run of a different input (fingerprint "
                          f"{found} != {fp}); use another --out, or --fresh to replace it")


def last_checkpoint(out: Path | None) -> str:
    """'the last checkpoint (step N) is kept in DIR/checkpoint.npz', or '' if none."""
    ckpt = None if out is None else out / "checkpoint.npz"
    if ckpt is None or not ckpt.exists():
        return ""
    with np.load(ckpt, allow_pickle=False) as data:
        return f"the last checkpoint (step {int(data['timestep'])}) is kept in {ckpt}"


def prepare_output(out, fp: str, fresh: bool) -> Path | None:
    """The checked output directory (None: write nothing), stale temporaries removed."""
    if out is None:
        return None
    out = output_dir(out, "--out")
    check_resumable(out, fp, fresh)
    remove_stale_temporaries(out)
    return out


def execute(job, run_config, out: Path | None, fp: str, seed: int, progress: bool | None = None,
            fresh: bool = False, checkpoint_every: int | None = None,
            max_steps: int | None = None) -> dict:
    """Run ``job`` to its end (or ``max_steps`` more steps: status ``partial``) into ``out``
    (from :func:`prepare_output`): resume from its checkpoint unless ``fresh``; log.csv every
    ``run_config.log_every``, trajectory.gsd, checkpoints. Health warnings go to stderr and
    ``out/run.log``; a health stop or a simulation error ends the run with a
    :class:`SimulationError` naming the kept checkpoint."""
    from nanorheo.io.gsd import SOLVENT_DIAMETER, GSDWriter

    sim, r = job.sim, run_config
    events = None if out is None else out / "run.log"

    def warn(line: str) -> None:
        sim.notify(line)
        if events is not None:
            append_line(events, line)

    job.health.on_warning = warn
    if out is not None:
        ckpt = out / "checkpoint.npz"
        if ckpt.exists() and not fresh:
            checkpoint.load(ckpt, sim, fp)
        append_line(events, f"step {sim.timestep}: {'resumed' if sim.timestep else 'started'} "
                    f"(nanorheo {nanorheo.__version__}, input {fp}, seed {seed})")
        sim.operations.writers.append(job.log_writer(out / "log.csv"))
        if r.trajectory_every:
            sim.operations.writers.append(GSDWriter(
                out / "trajectory.gsd", r.trajectory_every, r.trajectory_max_particles,
                getattr(job, "point_diameter", SOLVENT_DIAMETER)))
        every = r.checkpoint_every if checkpoint_every is None else checkpoint_every
        if every:
            sim.operations.writers.append(checkpoint.CheckpointWriter(ckpt, every, fp))
    remaining = max(job.total_steps - sim.timestep, 0)
    steps = remaining if max_steps is None else min(remaining, int(max_steps))
    status = "complete" if steps == remaining else "partial"
    try:
        job.advance(steps, progress)
    except KeyboardInterrupt:
        status = "interrupted"
        raise
    except SimulationError as err:
        status = "stopped"
        kept = last_checkpoint(out)
        raise SimulationError(f"{err}{'; ' + kept if kept else ''}") from err
    except Exception:
        status = "failed"
        raise
    finally:
        if out is not None and status not in ("failed", "stopped"):
            checkpoint.save(out / "checkpoint.npz", sim, fp)  # before the results' last
        res = job.results(status)                               # health sample
        if out is not None:
            job.write_outputs(out, res)
            append_line(events, f"step {sim.timestep}: {res['status']} (health "
                        f"{res['health']['status']})")
            for w in sim.operations.writers:
                if hasattr(w, "close"):
                    w.close()
    return res
