"""``nanorheo design srd``: map a real suspension onto SRD parameters."""

from __future__ import annotations

import json

from nanorheo.core.errors import NanorheoError
from nanorheo.io.paths import input_file


def command(args) -> int:
    import tomllib

    from nanorheo.design import report
    from nanorheo.design.physical import QUANTITIES, parse_suspension
    from nanorheo.design.srd import design

    table: dict = {}
    if args.config:
        path = input_file(args.config, "config")
        try:
            table = tomllib.loads(path.read_bytes().decode("utf-8")).get("suspension", {})
        except UnicodeDecodeError as err:
            raise NanorheoError(f"config = {args.config!r}: is not UTF-8 text "
                                f"({err.reason})") from None
        except tomllib.TOMLDecodeError as err:
            raise NanorheoError(f"config = {args.config!r}: malformed TOML: {err}") from None
        if not isinstance(table, dict):
            raise NanorheoError(f"config = {args.config!r}: [suspension] must be a table")
        table = dict(table)
    for key in (*QUANTITIES, "solvent", "phi", "shear_rates"):
        value = getattr(args, key, None)
        if value is not None:
            table[key] = value
    if "radius" in table and "diameter" in table and args.radius:
        table.pop("diameter")
    shear_rates = table.pop("shear_rates", ())
    sus = parse_suspension(table)
    d = design(sus, M=args.M, mean_free_path=args.mean_free_path,
               rule="lammps" if args.rule == "lammps" else "random-axis",
               no_slip=not args.slip, shear_rates=shear_rates, resolution=args.resolution)
    if args.json:
        print(json.dumps(d.to_dict(), indent=2))
    else:
        print(report.srd_text(d))
    return 0
