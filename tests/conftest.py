"""Shared test set-up: the tests' own helpers (``naive.py``, the slow twins of the kernels)
are importable from every test module, whatever pytest's import mode."""

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
