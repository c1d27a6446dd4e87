"""``python -m nanorheo.backends.lammps``: the LAMMPS worker process (see :mod:`.worker`)."""

import sys

from nanorheo.backends.lammps.worker import main

if __name__ == "__main__":
    sys.exit(main())
