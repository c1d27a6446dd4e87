"""``python -m nanorheo.cli``."""

import sys

from nanorheo.cli import main

sys.exit(main())
