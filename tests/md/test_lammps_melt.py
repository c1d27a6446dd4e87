"""The LAMMPS side of `bench md`: the melt's list rules and the counts read from its log."""

import pytest

from nanorheo.backends import lammps as lmp
from nanorheo.backends.lammps import md as ref

pytestmark = pytest.mark.skipif(not lmp.lammps_available(),
                                reason="LAMMPS not installed (pip install lammps mpich)")


def test_the_melt_input_rule_misses_pairs_and_the_exact_rule_does_not(tmp_path):
    """The shared in.lj's rule (every 20 steps, no check) checked by LAMMPS builds too seldom:
    each of its builds is dangerous; the exact rule (every step, checked) has none. The log's
    builds and dangerous builds are read."""
    counts = {}
    for every in (20, 1):
        out = tmp_path / f"every{every}"
        out.mkdir()
        log = ref.run_commands(ref.lj_commands(4, 100, warmup=20, repeats=1, every=every,
                                               check=True), ref.Setting(1, 1, None), out)
        counts[every] = ref.timed_rates(log)
    assert counts[20]["builds"] == 5 and counts[20]["dangerous_builds"] >= 1
    assert counts[1]["dangerous_builds"] == 0 and counts[1]["builds"] > counts[20]["builds"]
