"""Pair potentials tabulated by LAMMPS ``pair_write`` (energy E(r) and force F(r) = -dE/dr,
LAMMPS units of the given setup), for cross-checks of :mod:`nanorheo.force.formulas`.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from nanorheo.backends.lammps.process import _run_worker


def pair_table(setup: list[str], itype: int, jtype: int, r_lo: float, r_hi: float,
               n: int = 200, timeout: float = 120.0) -> dict:
    """Energy E(r) and force F(r) = -dE/dr of a pair style, tabulated by LAMMPS ``pair_write``.

    ``setup``: LAMMPS commands that define the box, types and the ``pair_style`` /
    ``pair_coeff`` of interest. Runs in a subprocess; returns arrays ``r``, ``energy``,
    ``force`` (``n`` points, r_lo..r_hi).
    """
    import numpy as np

    with tempfile.TemporaryDirectory() as tmp:
        script = Path(tmp) / "pair_table.py"
        script.write_text(
            "from nanorheo.backends.lammps import _open_lammps\n"
            "lmp = _open_lammps(['-log', 'none', '-screen', 'none'])\n"
            f"for c in {list(setup)!r}:\n    lmp.command(c)\n"
            f"lmp.command('pair_write {itype} {jtype} {n} r {r_lo!r} {r_hi!r} table.txt T')\n"
            "lmp.close()\n")
        rc, out, err = _run_worker([sys.executable, str(script)], timeout, cwd=tmp)
        if rc != 0:
            raise RuntimeError(f"LAMMPS pair_write failed (rc={rc}): {err[-2000:]}")
        rows = []
        for line in (Path(tmp) / "table.txt").read_text().splitlines():
            parts = line.split()
            if len(parts) == 4 and parts[0].isdigit():
                rows.append([float(p) for p in parts[1:]])
    data = np.array(rows)
    return {"r": data[:, 0], "energy": data[:, 1], "force": data[:, 2]}
