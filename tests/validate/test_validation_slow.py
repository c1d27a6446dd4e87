"""The full physics validation of the SRD solver (``nanorheo validate srd``), as slow tests.

Run with ``python -m pytest -m slow``; each check states its own tolerance (see
nanorheo.validate.srd) and the figures go into docs/srd.md.
"""

import pytest

from nanorheo.validate import srd as validate_srd

SLOW = ["viscosity-random-0.1", "viscosity-random-1.0", "viscosity-lammps-0.6",
        "viscosity-angular-1.0",
        "flux-linearity", "galilean-invariance", "couette", "lees-edwards"]
FAST = ["conservation", "conservation-lammps", "conservation-angular", "maxwell-boltzmann",
        "threads-bit-identical", "restart-bit-identical"]


@pytest.mark.parametrize("name", FAST)
def test_fast_check(name):
    check = validate_srd.checks()[name]()
    assert check.passed, check.line()


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_slow_check(name):
    check = validate_srd.checks()[name]()
    assert check.passed, check.line()


def test_every_check_is_in_a_test():
    assert set(validate_srd.checks()) == set(FAST) | set(SLOW)
