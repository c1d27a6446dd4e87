"""``nanorheo validate md`` as slow tests (``python -m pytest -m slow``); each check states its
tolerance (nanorheo.validate.md) and the figures go into docs/md.md."""

import pytest

from nanorheo.validate import md as validate_md

SLOW = ["nve-drift-lj", "nvt-nose-hoover", "nvt-langevin", "npt-density-lj",
        "green-kubo-triple-point", "green-kubo-report-solvent", "eos-lj",
        "nve-drift-suspension"]


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW)
def test_slow_check(name):
    check = validate_md.checks()[name]()
    assert check.passed, check.line()


def test_every_check_is_in_a_test():
    assert set(validate_md.checks()) == set(SLOW)


def test_green_kubo_of_a_short_run_is_of_the_liquid_s_order():
    """Short blocks (256 atoms, 3 blocks of 1 000 steps) give eta of the triple-point
    liquid's order (its error is large: 0.5 < eta < 10 only checks the pipeline: the pressure
    tensor, the correlator and the V/kT integral)."""
    from nanorheo import md
    from nanorheo.md.thermo import StressCorrelation

    sim, integ = validate_md._simulation(md.methods.NoseHoover(kT=0.722, tau=0.5), 4, 0.8442,
                                         0.722)
    gk = StressCorrelation(integ, 5, 1000)
    sim.operations.computes.append(gk)
    sim.run(3000, progress=False)
    assert len(gk.blocks) == 3
    eta, err = gk.viscosity(sim.state.box.volume, 0.722, 1.0)
    assert 0.5 < eta < 10.0 and err > 0


def test_the_equation_of_state_reference_is_teqp_s_thol_model():
    """The reference the eos-lj check reads: Thol et al. 2016 and Johnson et al. 1993 (teqp)
    agree at its state points to within its tolerances (0.02 in U/N and P)."""
    import numpy as np
    import teqp

    z = np.array([1.0])
    models = [teqp.make_model({"kind": k, "model": {}})
              for k in ("LJ126_TholJPCRD2016", "LJ126_Johnson1993")]
    for kT, rho in validate_md.EOS_POINTS:
        (u1, p1), (u2, p2) = ((kT * m.get_Ar10(kT, rho, z),
                               rho * kT * (1 + m.get_Ar01(kT, rho, z))) for m in models)
        assert p1 >= 1.0  # the criterion's liquid points, P >= 1
        assert abs(u1 - u2) < 0.02 and abs(p1 - p2) < 0.02
