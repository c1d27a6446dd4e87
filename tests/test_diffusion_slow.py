"""Colloid diffusion in SRD against Stokes–Einstein (issue 3); slow (~2.5 min)."""

import pytest

from nanorheo.studies.diffusion import one_colloid


@pytest.mark.slow
def test_no_slip_colloid_diffuses_as_stokes_einstein():
    """Box-size corrected D within 10 % of kT/(6 pi eta R) (eta from SRD theory), seed 1."""
    r = one_colloid("no-slip", steps=200_000, seed=1)
    assert abs(r["ratio"] - 1.0) < 0.10, r
    assert r["pushed"] < 1e-3 * r["bounces"]
