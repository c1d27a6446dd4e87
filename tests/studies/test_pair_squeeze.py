"""Two colloids squeezing the fluid between them (nanorheo.studies.pair_squeeze): the Stokes
resistance series against its asymptotes, the per-pass binning against a hand count, and the
driven pair's turning."""

import math

import numpy as np
import pytest

from nanorheo.core.errors import NanorheoError
from nanorheo.studies.pair_squeeze import bin_passes, squeeze_resistance, srd_pair


def test_squeeze_resistance_far_field_is_the_method_of_reflections():
    # two spheres moving apart-or-together at +-U: 1 + (3/2) R/r + (9/4) (R/r)^2 + O(r^-3)
    for gap in (100.0, 1000.0):
        r = 2.0 + gap
        second = (squeeze_resistance(gap) - 1.0 - 1.5 / r) * r * r
        assert second == pytest.approx(2.25, rel=0.02 if gap == 100 else 0.002)


def test_squeeze_resistance_near_contact_is_lubrication():
    # R/(2 delta) + (9/20) ln(R/delta) + O(1) (Jeffrey & Onishi 1984): the leading term, and
    # the log coefficient from the difference of two gaps (the constant cancels)
    lead = squeeze_resistance(1e-5) * 2e-5
    assert lead == pytest.approx(1.0, abs=2e-4)

    def singular(d):
        return 1.0 / (2.0 * d) + 0.45 * math.log(1.0 / d)

    diff = squeeze_resistance(1e-4) - squeeze_resistance(1e-3)
    assert diff == pytest.approx(singular(1e-4) - singular(1e-3), abs=2e-3)


def test_squeeze_resistance_scales_with_the_gap_over_the_radius_and_takes_arrays():
    gaps = np.array([0.05, 0.5, 3.0])
    lam = squeeze_resistance(gaps, radius=2.0)
    assert lam.shape == (3,)
    assert lam == pytest.approx([squeeze_resistance(g / 2.0) for g in gaps], rel=1e-12)
    assert np.all(np.diff(lam) < 0)  # the resistance falls as the spheres part


@pytest.mark.parametrize("gap, radius, field", [(0.0, 1.0, "gap"), (-0.1, 1.0, "gap"),
                                                (1.0, 0.0, "radius")])
def test_squeeze_resistance_rejects_touching_spheres_and_bad_radii(gap, radius, field):
    with pytest.raises(NanorheoError, match=field):
        squeeze_resistance(gap, radius)


def test_bin_passes_takes_each_pass_then_the_mean_of_the_passes():
    # bin [0, 1): pass 0 approaching (forces 1, 3 at speeds 1, 1 -> 2), pass 2 approaching
    # (force 5 at speed 0.5 -> 10), pass 1 separating (4 -> 4); bin [1, 2): pass 0 (10)
    gap = np.array([0.2, 0.4, 1.5, 0.5, 0.3])
    approaching = np.array([True, True, True, False, True])
    passes = np.array([0, 0, 0, 1, 2])
    force = np.array([1.0, 3.0, 10.0, 4.0, 5.0])
    speed = np.array([1.0, 1.0, 1.0, 1.0, 0.5])
    rows = bin_passes(gap, approaching, passes, force, speed, 1.0, (1e-9, 1.0, 2.0), 1.0)
    first, second = rows
    assert first["approach"] == pytest.approx(6.0)  # mean of the pass values 2 and 10
    assert first["approach_err"] == pytest.approx(np.std([2.0, 10.0], ddof=1) / math.sqrt(2))
    assert first["approach_speed"] == pytest.approx(2.5 / 3)
    assert first["approach_passes"] == 2 and first["separate_passes"] == 1
    assert first["separate"] == pytest.approx(4.0) and math.isnan(first["separate_err"])
    assert second["approach"] == pytest.approx(10.0) and second["separate_passes"] == 0
    assert first["theory"] == pytest.approx(np.mean(squeeze_resistance(gap[[0, 1, 3, 4]])))
    # a friction of 2 halves every value
    half = bin_passes(gap, approaching, passes, force, speed, 2.0, (1e-9, 1.0, 2.0), 1.0)
    assert half[0]["approach"] == pytest.approx(3.0)


def test_driven_pair_turns_at_its_gaps():
    # relative speed 0.1 a0/tau over 0.6 a0: a pass takes ~60 steps, so 600 steps make ~10
    res = srd_pair(steps=600, L=12, gap_range=(1.0, 1.6), every=5, settle=10, threads=1)
    assert 9 <= res["passes"] <= 11
    lo, hi = res["gap_range"]
    step = 2 * res["speed"] * 5 * res["lam"]  # the gap change per sample
    assert all(lo - step <= b["gap"] <= hi + step for b in res["bins"])
    assert res["pushed"] == 0 and res["bounces"] > 0


def test_driven_pair_rejects_gaps_that_meet_the_images():
    with pytest.raises(NanorheoError, match="gap_range"):
        srd_pair(steps=100, L=8, gap_range=(0.5, 3.0))
