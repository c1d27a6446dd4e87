"""Moved to :mod:`nanorheo.run.srd_shear` (one run from an input); this name stays, with a
DeprecationWarning, for scripts written before the move."""

import warnings

from nanorheo.run.srd_shear import *  # noqa: F403
from nanorheo.run.srd_shear import build, fingerprint, results, run, state_hash  # noqa: F401

warnings.warn("nanorheo.studies.srd_shear moved to nanorheo.run.srd_shear", DeprecationWarning,
              stacklevel=2)
