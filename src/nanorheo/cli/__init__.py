"""Command line: ``nanorheo run | theory | design | bench | validate | study`` (one module per
command group; this module dispatches and turns errors into one line and an exit code)."""

from __future__ import annotations

import sys

from nanorheo.core.errors import NanorheoError, SimulationError
from nanorheo.io.paths import describe

#: exit codes: bad input, path or machine fault (one-line error); a run stopped by its
#: health checks or another physical inconsistency (its last checkpoint kept)
EXIT_INPUT, EXIT_STOPPED = 2, 3


def _commands() -> dict:
    from nanorheo.cli import bench, design, run, study, theory, validate

    return {"run": run.command, "theory": theory.command, "bench": bench.command,
            "design": design.command, "validate": validate.command, "study": study.command}


def main(argv: list[str] | None = None) -> int:
    from nanorheo.cli.parser import _parser

    args = _parser().parse_args(argv)
    args.argv = list(sys.argv[1:] if argv is None else argv)
    if args.version:
        from nanorheo import __version__

        print(__version__)
        return 0
    commands = _commands()
    if args.command is None:
        _parser().print_help()
        return 2
    try:
        return commands[args.command](args)
    except SimulationError as err:  # the run left its physical state: its results are not
        print(f"nanorheo: stopped: {err}", file=sys.stderr)  # to be trusted
        return EXIT_STOPPED
    except NanorheoError as err:
        print(f"nanorheo: error: {err}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as err:  # a fault of the machine during the run: disk full, lost mount
        where = f"{err.filename}: " if err.filename else ""
        print(f"nanorheo: error: {where}{describe(err)} (files are written atomically: the "
              "last checkpoint and results are intact)", file=sys.stderr)
        return EXIT_INPUT
