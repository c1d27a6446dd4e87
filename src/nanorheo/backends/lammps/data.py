"""Reading a LAMMPS data file (``atom_style atomic``, orthogonal box) into arrays, so that
nanorheo runs the very configuration LAMMPS runs."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from nanorheo.core.errors import ConfigError


def read_data(path: str | Path) -> dict:
    """``lo`` (3,), ``lengths`` (3,), ``masses`` {type: mass}, and in id order ``ids``,
    ``types`` (LAMMPS type numbers), ``positions`` (N, 3) (shifted so the box starts at 0),
    ``images`` (N, 3), ``velocities`` (N, 3) (zeros without a Velocities section)."""
    lines = Path(path).read_text().splitlines()
    lo, hi = np.zeros(3), np.zeros(3)
    n_atoms = None
    masses: dict[int, float] = {}
    atoms = velocities = None
    k = 1
    while k < len(lines):
        words = lines[k].split("#")[0].split()
        k += 1
        if not words:
            continue
        if words[-1] == "atoms" and len(words) == 2:
            n_atoms = int(words[0])
        for d, axis in enumerate("xyz"):
            if words[-2:] == [f"{axis}lo", f"{axis}hi"]:
                lo[d], hi[d] = float(words[0]), float(words[1])
        if words[0] in ("Masses", "Atoms", "Velocities"):
            section, rows = words[0], []
            k += 1  # the blank line after the header
            while k < len(lines) and lines[k].split():
                rows.append(lines[k].split("#")[0].split())
                k += 1
            if section == "Masses":
                masses = {int(r[0]): float(r[1]) for r in rows}
            elif section == "Atoms":
                atoms = np.array(rows, dtype=np.float64)
            else:
                velocities = np.array(rows, dtype=np.float64)
    if atoms is None or n_atoms is None or len(atoms) != n_atoms or atoms.shape[1] not in (5, 8):
        raise ConfigError("LAMMPS data file", str(path),
                          "needs an 'N atoms' header and an atomic Atoms section of N rows")
    order = np.argsort(atoms[:, 0], kind="stable")
    atoms = atoms[order]
    out = {"lo": lo, "lengths": hi - lo, "masses": masses,
           "ids": atoms[:, 0].astype(np.int64), "types": atoms[:, 1].astype(np.int64),
           "positions": atoms[:, 2:5] - lo,
           "images": (atoms[:, 5:8] if atoms.shape[1] == 8 else np.zeros((n_atoms, 3))
                      ).astype(np.int32),
           "velocities": np.zeros((n_atoms, 3))}
    if velocities is not None:
        v = velocities[np.argsort(velocities[:, 0], kind="stable")]
        out["velocities"] = np.ascontiguousarray(v[:, 1:4])
    return out
