"""``nanorheo validate srd-colloid`` as tests: fast checks always, the rest with ``-m slow``.

Checks whose criterion is not met yet are strict xfails carrying the measured figure, so a fix
shows up as an unexpected pass (see docs/colloids.md).
"""

import pytest

from nanorheo.validate import srd_colloid as V

FAST = ["conservation", "energy-slip", "input-rules"]
SLOW = ["diffusion-no-slip", "drag-no-slip", "drag-no-slip-R4", "diffusion-slip-srda",
        "drag-slip-srda", "drag-slip-srda-R4", "viscosity-mp-vs-le"]
#: checks known not to meet their criterion yet (strict xfails: a fix shows as a pass)
NOT_MET: dict[str, str] = {}


def _assert_checks(result):
    for c in result if isinstance(result, list) else [result]:
        if c.name in NOT_MET:
            pytest.xfail(f"{c.name}: {NOT_MET[c.name]}; measured {c.measured}") \
                if not c.passed else pytest.fail(f"{c.name} now passes: update NOT_MET")
        assert c.passed, c.line()


@pytest.mark.parametrize("name", FAST)
def test_fast_check(name):
    _assert_checks(V.checks()[name]())


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_slow_check(name):
    _assert_checks(V.checks()[name]())


def test_every_check_is_in_a_test():
    assert set(V.checks()) == set(FAST) | set(SLOW) | set(V.LONG)
