"""LAMMPS as a reference and scale-out backend: the SRD fluid and SRD-colloid benchmark problems
run by a LAMMPS worker process.

LAMMPS (through its Python wrapper) always runs in a separate process, optionally under
``mpiexec``, on problems that :mod:`nanorheo` solves natively, so that throughput and physics can
be compared side by side.  :mod:`.process`: shared libraries, MPI launcher and worker plumbing;
:mod:`.srd`: the pure SRD fluid; :mod:`.colloid`: 343 colloids in an SRD solvent;
:mod:`.tables`: ``pair_write`` tables; :mod:`.snapshot`: forces, energy and virial of one
configuration; :mod:`.worker`: the worker's command line.  Importing this
package does not import :mod:`lammps`.
"""

from nanorheo.backends.lammps.colloid import run_srd_colloid, srd_colloid_commands
from nanorheo.backends.lammps.process import _open_lammps as _open_lammps  # pair_table's script
from nanorheo.backends.lammps.process import (
    find_mpiexec,
    lammps_available,
    lammps_env,
    library_dirs,
)
from nanorheo.backends.lammps.snapshot import forces_energy_virial
from nanorheo.backends.lammps.srd import SORT_BINSIZE, SORT_EVERY, run_srd_pure, srd_pure_commands
from nanorheo.backends.lammps.tables import pair_table

__all__ = [
    "SORT_BINSIZE",
    "SORT_EVERY",
    "find_mpiexec",
    "forces_energy_virial",
    "lammps_available",
    "lammps_env",
    "library_dirs",
    "pair_table",
    "run_srd_colloid",
    "run_srd_pure",
    "srd_colloid_commands",
    "srd_pure_commands",
]
