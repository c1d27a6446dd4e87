"""Forces of the particle engine: pair forms (:mod:`nanorheo.force.formulas`), pair-force
objects with per-type-pair parameters and cutoffs (:mod:`nanorheo.force.pair`)."""

from nanorheo.force.pair import DLVO, LJ, WCA, Colloid, Pair, Table, WCAExpand, YukawaColloid

__all__ = ["DLVO", "LJ", "WCA", "Colloid", "Pair", "Table", "WCAExpand", "YukawaColloid"]
