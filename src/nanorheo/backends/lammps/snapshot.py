"""Forces, potential energy and pair virial of one configuration as LAMMPS computes them
(``run 0``), for one-to-one cross-checks of :mod:`nanorheo.force` on whole configurations."""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import numpy as np

from nanorheo.backends.lammps.process import _run_worker

_SCRIPT = """\
import numpy as np
from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR, LMP_TYPE_VECTOR
from nanorheo.backends.lammps import _open_lammps
lmp = _open_lammps(['-log', 'none', '-screen', 'none'])
for c in ["units lj", "atom_style atomic", "atom_modify map array", "read_data data.txt",
          *{setup!r}, "compute pe all pe", "compute vir all pressure NULL virial",
          "thermo_style custom step pe c_vir[1]", "run 0"]:
    lmp.command(c)
ids = np.array(lmp.numpy.extract_atom("id"))[:{n}]
f = np.array(lmp.numpy.extract_atom("f"))[:{n}]
order = np.argsort(ids)
pe = lmp.numpy.extract_compute("pe", LMP_STYLE_GLOBAL, LMP_TYPE_SCALAR)
vir = np.array(lmp.numpy.extract_compute("vir", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR))
np.savez("out.npz", forces=f[order], energy=float(pe), pressure=vir[:6])
lmp.close()
"""


def forces_energy_virial(setup: list[str], positions: np.ndarray, typeid: np.ndarray,
                         box_lengths, masses, timeout: float = 300.0) -> dict:
    """LAMMPS (``units lj``, ``atom_style atomic``, periodic box [0, L)) on the configuration
    ``positions`` (N, 3) with types ``typeid`` (N,) 0-based and per-type ``masses``; ``setup``:
    the ``pair_style`` / ``pair_coeff`` / ``pair_modify`` / ``neighbor`` commands. Returns
    ``forces`` (N, 3) in input order, ``energy`` (the total potential energy) and ``virial``
    (6,) = sum over pairs r_ij,a F_ij,b (xx, yy, zz, xy, xz, yz) [energy]. Runs in a
    subprocess."""
    x = np.asarray(positions, dtype=np.float64).tolist()  # floats: repr is exact
    n = len(x)
    L = [float(v) for v in box_lengths]
    lines = ["LAMMPS data file (nanorheo snapshot)", "", f"{n} atoms",
             f"{len(masses)} atom types", "",
             *(f"0.0 {L[k]!r} {a}lo {a}hi" for k, a in enumerate("xyz")), "", "Masses", "",
             *(f"{t + 1} {float(m)!r}" for t, m in enumerate(masses)), "", "Atoms # atomic", "",
             *(f"{i + 1} {int(typeid[i]) + 1} {x[i][0]!r} {x[i][1]!r} {x[i][2]!r}"
               for i in range(n))]
    with tempfile.TemporaryDirectory() as tmp:
        Path(tmp, "data.txt").write_text("\n".join(lines) + "\n")
        script = Path(tmp) / "snapshot.py"
        script.write_text(_SCRIPT.format(setup=list(setup), n=n))
        rc, out, err = _run_worker([sys.executable, str(script)], timeout, cwd=tmp)
        if rc != 0:
            raise RuntimeError(f"LAMMPS snapshot failed (rc={rc}): {err[-2000:]}")
        with np.load(Path(tmp) / "out.npz") as data:
            return {"forces": data["forces"], "energy": float(data["energy"]),
                    "virial": data["pressure"] * (L[0] * L[1] * L[2])}
