"""``nanorheo validate md`` as slow tests (``python -m pytest -m slow``); each check states its
tolerance (nanorheo.validate.md) and the figures go into docs/md.md."""

import pytest

from nanorheo.validate import md as validate_md

SLOW = ["nve-drift-lj", "nvt-nose-hoover", "nvt-langevin", "npt-density-lj"]


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_slow_check(name):
    check = validate_md.checks()[name]()
    assert check.passed, check.line()


def test_every_check_is_in_a_test():
    assert set(validate_md.checks()) == set(SLOW)
