"""Neighbour lists of the particle engine: :class:`Cell` (a cell-list Verlet list). A
size-disparate scheme for colloids among small solvent particles plugs in beside it."""

from nanorheo.nlist.cell import Cell

__all__ = ["Cell"]
