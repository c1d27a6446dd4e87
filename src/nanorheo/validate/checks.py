"""The record of one validation check and the runner of a table of them (``nanorheo
validate ...``)."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field

from nanorheo.core.errors import ConfigError


@dataclass
class Check:
    """One validation result."""

    name: str
    passed: bool
    measured: str
    expected: str
    detail: dict = field(default_factory=dict)
    wall_s: float = 0.0

    def __post_init__(self):
        self.passed = bool(self.passed)  # numpy comparisons give numpy bools

    def to_dict(self) -> dict:
        """Plain JSON-ready dict (numpy scalars and arrays converted)."""
        from nanorheo.io.files import jsonable

        return jsonable(asdict(self))

    def line(self) -> str:
        return (f"{'PASS' if self.passed else 'FAIL'}  {self.name:24s} measured {self.measured}"
                f"  expected {self.expected}  ({self.wall_s:.0f} s)")


def merge(base: dict, extra: dict) -> dict:
    """``base`` (a config dict of sections) with ``extra``'s sections updated into copies."""
    out = {k: dict(v) if isinstance(v, dict) else v for k, v in base.items()}
    for k, v in extra.items():
        if isinstance(v, dict):
            out.setdefault(k, {}).update(v)
        else:
            out[k] = v
    return out


def run_checks(table: dict, names: list[str],
               echo: Callable[[str], None] | None = print) -> list[Check]:
    """Run the named checks of ``table`` (each returning a Check or a list of them), timing
    each and echoing one line per Check; unknown names are a one-line error."""
    unknown = [n for n in names if n not in table]
    if unknown:
        raise ConfigError("--only", ",".join(unknown), f"must be among {', '.join(table)}")
    done = []
    for name in names:
        t0 = time.perf_counter()
        result = table[name]()
        wall = time.perf_counter() - t0
        for c in result if isinstance(result, list) else [result]:
            c.wall_s = wall
            done.append(c)
            if echo is not None:
                echo(c.line())
    return done
