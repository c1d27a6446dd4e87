"""Neighbour lists of the particle engine: :class:`Cell` (a cell-list Verlet list, one cutoff,
Lees–Edwards aware) and :class:`Multi` (per-type-pair cutoffs, each type binned at its own size,
for nanoparticles among small solvent atoms)."""

from nanorheo.nlist.cell import Cell
from nanorheo.nlist.multi import Multi

__all__ = ["Cell", "Multi"]
