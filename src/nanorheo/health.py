"""Run health: what a run must keep, checked while it runs, so no answer is silently wrong.

Every solver declares its :class:`Check` objects (``health_checks`` of an integrator, plus
the run builder's own); a :class:`HealthMonitor` samples them every ``period`` steps on the
quantities the run already has. Each check reduces its samples to one non-negative measure
with a warn and a stop bound (``docs/health.md`` lists them all):

- beyond warn: one ``WARNING`` line (event log, progress line), the check's status ``warn``;
- beyond stop: :class:`HealthStop` (a one-line error naming the check, the step and, where
  there is one, the particle) ends the run; its last checkpoint is kept.

``report()`` is the ``health`` section of results.json: every check with name, measured,
bounds and status, so a script can trust or reject a result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nanorheo.core.errors import SimulationError
from nanorheo.operation import Operation

OK, WARN, FAIL = "ok", "warn", "fail"
_RANK = {OK: 0, WARN: 1, FAIL: 2}

#: steps between health samples by default (``run.health_every``)
HEALTH_EVERY = 100
#: health samples before a check's statistical measures are compared with their bounds
MIN_SAMPLES = 4
#: standard errors a mean or a slope may lie from its target before it counts against it
SIGMAS = 4.0


class HealthStop(SimulationError):
    """A check passed its stop bound: the run cannot go on (one line: check, step, particle)."""

    def __init__(self, check: str, timestep: int, message: str):
        self.check, self.timestep = check, timestep
        super().__init__(f"health check {check!r} failed at step {timestep}: {message}")


@dataclass
class Reading:
    """One sample of a check: ``measure`` (compared with warn), ``now`` (compared with stop),
    ``detail`` (what and where, e.g. a particle id)."""

    measure: float
    now: float
    detail: str = ""


class Check:
    """A condition with a warn and a stop bound on a non-negative measure.

    Subclasses implement :meth:`sample`; a bound may grow with the statistical error of the
    measure (:meth:`bounds`). ``state_dict`` keeps what a restarted run needs to go on
    bit-identically.
    """

    name = "check"
    description = ""

    def __init__(self, warn: float, stop: float = math.inf):
        if not 0.0 <= warn <= stop:
            raise ValueError(f"check bounds must satisfy 0 <= warn <= stop ({warn}, {stop})")
        self.warn, self.stop = float(warn), float(stop)
        self.measured, self.worst, self.detail, self.samples = 0.0, 0.0, "", 0

    def sample(self, sim, timestep: int) -> Reading:  # pragma: no cover - interface
        raise NotImplementedError

    def warm_up(self, sim) -> None:
        """Compile what :meth:`sample` calls (once, untimed); sample nothing."""

    def bounds(self) -> tuple[float, float]:
        """(warn, stop) in force now."""
        return self.warn, self.stop

    def record(self, r: Reading) -> None:
        self.samples += 1
        self.measured, self.detail = float(r.measure), r.detail
        self.worst = max(self.worst, float(r.now)) if math.isfinite(r.now) else math.inf

    @property
    def status(self) -> str:
        warn, stop = self.bounds()
        if not math.isfinite(self.worst) or self.worst > stop:
            return FAIL
        if not math.isfinite(self.measured) or self.measured > warn:
            return WARN
        return OK

    def to_dict(self) -> dict:
        warn, stop = self.bounds()
        return {"name": self.name, "measured": self.measured, "warn": warn, "stop": stop,
                "status": self.status, "samples": self.samples, "detail": self.detail,
                "description": self.description}

    def state_dict(self) -> dict:
        return {"measured": self.measured, "worst": self.worst, "samples": self.samples}

    def load_state_dict(self, state: dict) -> None:
        self.measured = float(state["measured"])
        self.worst = float(state["worst"])
        self.samples = int(state["samples"])


class Finite(Check):
    """No NaN or inf in any of ``arrays(sim)`` (label -> (array, ids or None), the label naming
    its particles, e.g. "velocity of colloid"); ``counted(sim) -> (count, where)`` adds a count
    made elsewhere (the solvent's, by its summary kernel). measure: the number of non-finite
    entries; any is a stop: the state is gone."""

    name = "finite"
    description = "NaN or inf in positions, velocities or forces (count)"

    def __init__(self, arrays: Callable[[object], dict],
                 counted: Callable[[object], tuple[int, str]] | None = None):
        super().__init__(0.0, 0.0)
        self.arrays, self.counted = arrays, counted

    def sample(self, sim, timestep: int) -> Reading:
        bad, where = self.counted(sim) if self.counted is not None else (0, "")
        for label, (a, ids) in self.arrays(sim).items():
            ok = np.isfinite(a)
            n = int(ok.size - np.count_nonzero(ok))
            if n and not where:
                rows = np.flatnonzero(~ok.reshape(len(a), -1).all(axis=1))
                first = int(ids[rows].min()) if ids is not None else int(rows[0])
                where = f"{label} {first}" + (f" and {len(rows) - 1} more" if len(rows) > 1
                                              else "")
            bad += n
        return Reading(bad, bad, where or "none")


class _Moments:
    """Running sums of samples (t, q) for their mean, its standard error and a fitted slope
    (t centred on the first sample, so the sums stay well conditioned)."""

    KEYS = ("n", "t0", "tl", "st", "stt", "sq", "sqq", "stq")

    def __init__(self):
        self.n, self.t0, self.tl = 0, 0.0, 0.0
        self.st = self.stt = self.sq = self.sqq = self.stq = 0.0

    def add(self, t: float, q: float) -> None:
        if self.n == 0:
            self.t0 = float(t)
        t = float(t) - self.t0
        self.tl = t
        self.n += 1
        self.st += t
        self.stt += t * t
        self.sq += q
        self.sqq += q * q
        self.stq += t * q

    @property
    def mean(self) -> float:
        return self.sq / self.n

    def sem(self) -> float:
        """Standard error of the mean (independent samples)."""
        if self.n < 2:
            return 0.0
        var = max(self.sqq / self.n - self.mean**2, 0.0) * self.n / (self.n - 1)
        return math.sqrt(var / self.n)

    def slope(self) -> tuple[float, float, float]:
        """(slope, its standard error, span of t) of the least-squares line q(t)."""
        n = self.n
        if n < 3:
            return 0.0, 0.0, 0.0
        mt = self.st / n
        ctt = self.stt - n * mt * mt
        if ctt <= 0.0:
            return 0.0, 0.0, 0.0
        ctq = self.stq - n * mt * self.mean
        cqq = max(self.sqq - n * self.mean**2, 0.0)
        slope = ctq / ctt
        resid = max(cqq - slope * ctq, 0.0)
        return slope, math.sqrt(resid / (n - 2) / ctt), self.tl

    def state(self) -> np.ndarray:
        return np.array([getattr(self, k) for k in self.KEYS], dtype=np.float64)

    def load(self, values) -> None:
        for k, v in zip(self.KEYS, np.atleast_1d(values), strict=True):
            setattr(self, k, int(v) if k == "n" else float(v))


class MeanNear(Check):
    """The mean of a quantity over the production samples lies near its target.

    measure = |<q>/target - 1| over the samples after step ``start``; warn bound ``rel_warn``
    plus ``SIGMAS`` standard errors of that mean (samples taken as independent). The stop bound
    ``rel_stop`` applies to the mean of the last ``window`` samples (at least ``MIN_SAMPLES``),
    less ``SIGMAS`` of their standard error: a run that has left its state.
    ``quantity(sim) -> float``.
    """

    window = 10

    def __init__(self, name: str, description: str, quantity: Callable, target: float,
                 rel_warn: float, rel_stop: float, start: int = 0):
        super().__init__(rel_warn, rel_stop)
        self.name, self.description = name, description
        self.quantity, self.target, self.start = quantity, float(target), int(start)
        self.moments = _Moments()  # of the production samples
        self.recent: list[float] = []
        self._sem = 0.0

    def sample(self, sim, timestep: int) -> Reading:
        q = float(self.quantity(sim))
        scale = abs(self.target)
        self.recent = [*self.recent[1 - self.window:], q]
        recent = np.array(self.recent)
        now = 0.0  # too few samples to judge
        if len(recent) >= MIN_SAMPLES:
            now = max(abs(recent.mean() / self.target - 1.0) - SIGMAS * float(
                recent.std(ddof=1)) / math.sqrt(len(recent)) / scale, 0.0)
        if timestep > self.start:
            self.moments.add(timestep, q)
        m = self.moments
        if m.n < MIN_SAMPLES:
            return Reading(0.0, now, f"{q:.6g} now (target {self.target:.6g}; "
                           f"{m.n} production samples, too few to judge)")
        self._sem = m.sem() / scale
        return Reading(abs(m.mean / self.target - 1.0), now,
                       f"mean {m.mean:.6g} over {m.n} samples (target {self.target:.6g})")

    def bounds(self) -> tuple[float, float]:
        return self.warn + SIGMAS * self._sem, self.stop

    def state_dict(self) -> dict:
        return {**super().state_dict(), "moments": self.moments.state(),
                "recent": np.array(self.recent), "sem": self._sem}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self.moments.load(state["moments"])
        self.recent = [float(v) for v in np.atleast_1d(state["recent"])]
        self._sem = float(state["sem"])


class Drift(Check):
    """The drift of a :class:`MeanNear` quantity over the production: measure = |slope| x
    (span of the samples) / target, from a least-squares line; warn bound ``rel_warn`` plus
    ``SIGMAS`` standard errors of the slope times the span; stop when the drift less those
    errors passes ``rel_stop``; judged from ``min_samples`` production samples on (the slope of
    a few correlated samples has an error far larger than its formula says). Reads the samples
    of ``of``, so it must be sampled after it."""

    def __init__(self, of: MeanNear, rel_warn: float, rel_stop: float,
                 min_samples: int = MIN_SAMPLES):
        super().__init__(rel_warn, rel_stop)
        self.of, self.min_samples = of, int(min_samples)
        self.name = f"{of.name}-drift"
        self.description = f"drift over the production of: {of.description}"
        self._err = 0.0

    def sample(self, sim, timestep: int) -> Reading:
        m = self.of.moments
        if m.n < self.min_samples:
            return Reading(0.0, 0.0, "too few production samples")
        slope, err, span = m.slope()
        scale = abs(self.of.target)
        self._err = err * span / scale
        drift = slope * span / scale
        return Reading(abs(drift), max(abs(drift) - SIGMAS * self._err, 0.0),
                       f"{drift:+.3g} of the target over the production ({span:.0f} steps)")

    def bounds(self) -> tuple[float, float]:
        return self.warn + SIGMAS * self._err, self.stop

    def state_dict(self) -> dict:
        return {**super().state_dict(), "err": self._err}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        self._err = float(state["err"])


class Conserved(Check):
    """A conserved quantity keeps its first sampled value: measure = max |q - q0| / scale over
    the run (``quantity(sim)`` a number or a vector, ``scale(sim)`` its natural size)."""

    def __init__(self, name: str, description: str, quantity: Callable, scale: Callable,
                 warn: float, stop: float):
        super().__init__(warn, stop)
        self.name, self.description = name, description
        self.quantity, self.scale = quantity, scale
        self.initial: np.ndarray | None = None

    def sample(self, sim, timestep: int) -> Reading:
        q = np.atleast_1d(np.asarray(self.quantity(sim), dtype=np.float64))
        if self.initial is None:
            self.initial = q.copy()
        change = float(np.abs(q - self.initial).max()) / float(self.scale(sim))
        return Reading(max(self.measured, change), change,
                       f"{change:.3g} now of {float(self.scale(sim)):.6g}")

    def state_dict(self) -> dict:
        return {**super().state_dict(),
                "initial": self.initial if self.initial is not None else np.zeros(0)}

    def load_state_dict(self, state: dict) -> None:
        super().load_state_dict(state)
        init = np.atleast_1d(state["initial"])
        self.initial = init.astype(np.float64) if init.size else None


class Gauge(Check):
    """A quantity read off the run: ``quantity(sim) -> (value, detail)``, e.g. a count of lost
    particles, a ratio of run counters, an energy; measure = its latest value (compared with
    warn), its largest so far is compared with stop."""

    def __init__(self, name: str, description: str, quantity: Callable, warn: float,
                 stop: float = math.inf):
        super().__init__(warn, stop)
        self.name, self.description, self.quantity = name, description, quantity

    def sample(self, sim, timestep: int) -> Reading:
        value, detail = self.quantity(sim)
        value = float(value)
        return Reading(value, value, detail)


class HealthMonitor(Operation):
    """Samples ``checks`` every ``period`` steps; warns once per check as it passes its warn
    bound (``on_warning(line)``), raises :class:`HealthStop` when one passes its stop bound.
    Its own wall time is kept in ``wall_s`` (the cost of the checks)."""

    name = "health"

    def __init__(self, checks: list[Check], period: int = HEALTH_EVERY,
                 on_warning: Callable[[str], None] | None = None):
        super().__init__(period)
        names = [c.name for c in checks]
        if len(set(names)) != len(names):
            raise ValueError(f"health check names must be unique: {names}")
        self.checks, self.period = list(checks), int(period)
        self.on_warning = on_warning
        self.warned: set[str] = set()
        self.wall_s = 0.0
        self.last_step = -1

    def attach(self, sim) -> None:
        for c in self.checks:  # compile the checks' kernels outside the timed samples
            c.warm_up(sim)
        if sim.timestep == 0 and not any(c.samples for c in self.checks):
            self.act(sim, 0)  # the initial state: conserved quantities start here

    def act(self, sim, timestep: int) -> None:
        t0 = time.perf_counter()
        try:
            for c in self.checks:
                c.record(c.sample(sim, timestep))
            self.last_step = timestep
            for c in self.checks:
                status = c.status
                if status == FAIL:
                    _, stop = c.bounds()
                    raise HealthStop(c.name, timestep, f"{_fmt(c.worst)} > stop bound "
                                     f"{_fmt(stop)} ({c.description}; {c.detail})")
                if status == WARN and c.name not in self.warned:
                    self.warned.add(c.name)
                    if self.on_warning is not None:
                        self.on_warning(warning_line(c.to_dict(), timestep))
        finally:
            self.wall_s += time.perf_counter() - t0

    @property
    def status(self) -> str:
        return max((c.status for c in self.checks), key=_RANK.__getitem__, default=OK)

    def report(self, sim) -> dict:
        """The ``health`` section of results.json, after a last sample of the current step
        (a check past its stop bound is reported as ``fail``)."""
        if self.last_step != sim.timestep and self.last_step >= 0:
            try:
                self.act(sim, sim.timestep)
            except HealthStop:
                pass
        out = {"status": self.status, "checks": [c.to_dict() for c in self.checks],
               "period": self.period, "cost_s": self.wall_s}
        if sim.wall_time > 0:
            out["cost_share"] = self.wall_s / sim.wall_time
        return out

    def state_dict(self) -> dict:
        out = {"wall_s": self.wall_s, "last_step": self.last_step,
               "warned": np.array(sorted(self.warned))}
        for c in self.checks:
            out.update({f"{c.name}/{k}": v for k, v in c.state_dict().items()})
        return out

    def load_state_dict(self, state: dict) -> None:
        self.wall_s = float(state.get("wall_s", 0.0))
        self.last_step = int(state.get("last_step", -1))
        self.warned = {str(w) for w in np.atleast_1d(state.get("warned", np.zeros(0, str)))}
        for c in self.checks:
            part = {k[len(c.name) + 1:]: v for k, v in state.items()
                    if k.startswith(c.name + "/")}
            if part:
                c.load_state_dict(part)


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def warning_line(check: dict, timestep: int | None = None) -> str:
    """``WARNING: <name> <measured> > <bound> at step N (<description>; <detail>)``, or for a
    failed check ``FAILED: <name> ... > stop bound <stop> ...``."""
    at = f" at step {timestep}" if timestep is not None else ""
    if check["status"] == FAIL:
        head = f"FAILED: {check['name']} > stop bound {_fmt(check['stop'])}"
    else:
        head = f"WARNING: {check['name']} {_fmt(check['measured'])} > {_fmt(check['warn'])}"
    return f"{head}{at} ({check['description']}; {check['detail']})"
