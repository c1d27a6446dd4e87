"""``nanorheo validate srd | srd-colloid | fem | md``."""

from __future__ import annotations

import json
import sys


def command(args) -> int:
    from nanorheo.validate import srd as validate_srd
    from nanorheo.validate import srd_colloid as validate_srd_colloid

    only = args.only.split(",") if args.only else None
    # one line per finished check as it comes (on stderr with --json: stdout is the JSON), so a
    # long suite shows its progress and an interrupted one leaves what it finished
    stream = sys.stderr if args.json else sys.stdout

    def echo(line: str) -> None:
        print(line, file=stream, flush=True)
    if args.solver == "fem":
        from nanorheo.validate import fem as validate_fem

        checks = validate_fem.run_all(threads=args.threads, only=only, echo=echo)
    elif args.solver == "md":
        from nanorheo.validate import md as validate_md

        checks = validate_md.run_all(threads=args.threads, only=only, echo=echo)
    elif args.solver == "srd-colloid":
        checks = validate_srd_colloid.run_all(threads=args.threads, only=only, long=args.long,
                                              echo=echo)
    else:
        checks = validate_srd.run_all(threads=args.threads, only=only, echo=echo)
    if args.json:
        print(json.dumps([c.to_dict() for c in checks], indent=2))
    failed = [c for c in checks if not c.passed]
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed", file=sys.stderr)
    return 1 if failed else 0
