"""The particle engine: :class:`Integrator` with methods on particle filters
(:mod:`nanorheo.md.methods`), forces (:mod:`nanorheo.force`) and neighbour lists
(:mod:`nanorheo.nlist`); builders of packings (:mod:`nanorheo.md.build`)."""

from nanorheo.md import methods
from nanorheo.md.integrator import Integrator

__all__ = ["Integrator", "methods"]
