"""CSV tables: the run log (a writer operation) and small result tables."""

from __future__ import annotations

import csv
import io
from pathlib import Path

import numpy as np

from nanorheo.io.files import atomic_write_bytes
from nanorheo.operation import Operation


class CSVLog(Operation):
    """Append one CSV row of ``columns`` (:meth:`row`) every ``period`` steps to ``path``. On
    resume, rows after the checkpoint step are dropped so the log reads as one uninterrupted
    run."""

    name = "log"
    columns: tuple[str, ...] = ()

    def __init__(self, path: str | Path, period: int):
        super().__init__(period)
        self.path = Path(path)
        self._file = None

    def attach(self, sim) -> None:
        self._open(sim.timestep)

    def _open(self, after_step: int) -> None:
        """Rewrite the log (atomically) with its rows up to ``after_step`` (a row cut short by
        a crash is dropped), then append."""
        rows = []
        if after_step > 0 and self.path.exists():
            with self.path.open(newline="") as f:
                rows = [r for r in csv.reader(f)][1:]
            rows = [r for r in rows if len(r) == len(self.columns) and r[0].isdigit()
                    and int(r[0]) <= after_step]
        buf = io.StringIO(newline="")
        writer = csv.writer(buf)
        writer.writerow(self.columns)
        writer.writerows(rows)
        atomic_write_bytes(self.path, buf.getvalue().encode())
        self._file = self.path.open("a", newline="")
        self._writer = csv.writer(self._file)

    def row(self, sim, timestep: int) -> list:  # pragma: no cover - interface
        raise NotImplementedError

    def act(self, sim, timestep: int) -> None:
        self._writer.writerow(self.row(sim, timestep))
        self._file.flush()

    def finish(self, sim) -> None:
        if self._file is not None:
            self._file.flush()


class LogWriter(CSVLog):
    """The SRD run's log. Columns: step, time, kT (kinetic temperature of the solvent), px,
    py, pz (total momentum, colloids included), kinetic_energy (solvent and colloids),
    momentum_swapped (Müller-Plathe total, if any), colloid_kT (translational, 0 without
    colloids), pushed_out (SRD particles pushed out of colloids so far; the step of each push
    is in the row where it grows), wall_s."""

    columns = ("step", "time", "kT", "px", "py", "pz", "kinetic_energy", "momentum_swapped",
               "colloid_kT", "pushed_out", "wall_s")

    def __init__(self, path: str | Path, period: int, swapper=None):
        super().__init__(path, period)
        self.swapper = swapper

    def row(self, sim, timestep: int) -> list:
        st = sim.state
        p = st.momentum()
        kinetic = st.kinetic_energy()
        swapped = self.swapper.transferred if self.swapper is not None else 0.0
        integ = sim.operations.integrator
        col = getattr(integ, "colloids", None)
        col_kT, pushed = 0.0, 0
        if col is not None:
            p = p + col.momentum()
            kinetic += 0.5 * float((col.masses[:, None] * col.velocities**2).sum()
                                   + (col.inertia[:, None] * col.angular_velocities**2).sum())
            col_kT, pushed = col.translational_temperature(), integ.pushed
        return [timestep, f"{sim.time:.10g}", f"{st.temperature():.10g}",
                *(f"{x:.10g}" for x in p), f"{kinetic:.12g}", f"{swapped:.10g}",
                f"{col_kT:.6g}", pushed, f"{sim.wall_time:.4f}"]


class ThermoLog(CSVLog):
    """The MD run's log (:func:`nanorheo.md.thermo.thermo`). Columns: step, time,
    temperature, kinetic_energy, potential_energy, conserved, pressure, p_xx ... p_yz, volume,
    neighbour_builds, wall_s."""

    columns = ("step", "time", "temperature", "kinetic_energy", "potential_energy",
               "conserved", "pressure", "p_xx", "p_yy", "p_zz", "p_xy", "p_xz", "p_yz",
               "volume", "neighbour_builds", "wall_s")

    def row(self, sim, timestep: int) -> list:
        from nanorheo.md.thermo import thermo

        integ = sim.operations.integrator
        t = thermo(sim.state, integ)
        nl = integ.nlist
        return [timestep, f"{sim.time:.10g}",
                *(f"{t[c]:.12g}" for c in self.columns[2:13]),
                f"{sim.state.box.volume:.12g}", getattr(nl, "builds", 0),
                f"{sim.wall_time:.4f}"]


def write_table(path: str | Path, columns: dict[str, np.ndarray]) -> None:
    """Write equal-length columns as a CSV table with a header row (atomically)."""
    names = list(columns)
    data = np.column_stack([np.asarray(columns[n], dtype=np.float64) for n in names])
    buf = io.StringIO()
    np.savetxt(buf, data, delimiter=",", header=",".join(names), comments="", fmt="%.10g")
    atomic_write_bytes(path, buf.getvalue().encode())
