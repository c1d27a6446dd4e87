"""Colloid pair potentials: derivatives, limits, and one-to-one agreement with LAMMPS."""

import math

import numpy as np
import pytest

from nanorheo.backends import lammps as lmp
from nanorheo.force import formulas as pair

CASES = [  # (function, args, r values)
    (pair.lj, (1.3, 0.9), np.linspace(0.85, 2.5, 12)),
    (pair.wca, (1.0, 1.0), np.linspace(0.9, 1.1, 7)),
    (pair.wca_expand, (2.5, 0.5, 3.5), np.linspace(3.96, 4.06, 7)),
    (pair.colloid_colloid, (39.478, 1.0, 5.0, 5.0), np.linspace(10.4, 20.0, 15)),
    (pair.colloid_colloid, (75.0, 1.0, 5.0, 2.5), np.linspace(7.9, 16.0, 15)),
    (pair.colloid_solvent, (75.398, 1.0, 5.0), np.linspace(5.8, 12.0, 15)),
    (pair.yukawa_colloid, (100.0, 2.0, 1.0, 1.5), np.linspace(2.6, 5.0, 9)),
    (pair.hamaker, (3.0, 1.0, 1.0), np.linspace(2.05, 5.0, 9)),
    (pair.dlvo, (500.0, 20.0, 2.4, 2.0, 2.0), np.linspace(4.01, 5.0, 9)),
]


@pytest.mark.parametrize("f,args,rs", CASES, ids=[c[0].__name__ for c in CASES])
def test_derivative_is_minus_force(f, args, rs):
    for r in rs:
        u, du = f(r, *args)
        h = 1e-6 * r
        num = (f(r + h, *args)[0] - f(r - h, *args)[0]) / (2 * h)
        assert du == pytest.approx(num, rel=1e-6, abs=1e-9 * max(1.0, abs(u)))


def test_wca_is_zero_beyond_minimum_and_continuous():
    rc = 2 ** (1 / 6)
    assert pair.wca(rc * 1.0001, 1.0, 1.0) == (0.0, 0.0)
    assert pair.wca(rc * 0.9999, 1.0, 1.0)[0] == pytest.approx(0.0, abs=1e-6)


def test_colloid_colloid_reduces_to_lj_for_point_particles():
    """Everaers–Ejtehadi: with one LJ site per sphere (rho = 1/vol, A = 4 pi^2 eps rho^2
    sigma^6) the integrated potential tends to LJ as a -> 0, with O(a^2) corrections."""

    def deviation(a, r):
        rho = 1 / (4 / 3 * math.pi * a**3)
        return pair.colloid_colloid(r, 4 * math.pi**2 * rho**2, 1.0, a, a)[0] - \
            pair.lj(r, 1.0, 1.0)[0]

    for r in (1.0, 1.2, 1.8):
        ratio = deviation(0.05, r) / deviation(0.025, r)
        assert ratio == pytest.approx(4.0, rel=0.1)  # second order in a
        assert abs(deviation(0.025, r)) < 0.06


def test_hamaker_derjaguin_limit():
    # U -> -A a / (12 h) for h << a; the next term, (A/6) ln(a/h), is 2 (h/a) ln(a/h) = 1.8e-3
    a, h = 1.0, 1e-4
    assert pair.hamaker(2 * a + h, 2.0, a, a)[0] == pytest.approx(-2.0 * a / (12 * h), rel=3e-3)


lammps_only = pytest.mark.skipif(not lmp.lammps_available(),
                                 reason="LAMMPS not installed (pip install lammps mpich)")
BOX = ["units lj", "atom_style atomic", "region b block 0 100 0 100 0 100",
       "create_box 2 b", "mass * 1.0"]


@lammps_only
@pytest.mark.parametrize("name,setup,types,rng,ours", [
    ("colloid-cc", ["pair_style colloid 30.0", "pair_coeff 1 1 39.478 1.0 10.0 10.0 30.0",
                    "pair_coeff 1 2 75.0 1.0 10.0 5.0 30.0", "pair_coeff 2 2 1.0 1.0 0 0 2.5"],
     (1, 1), (10.4, 20.0), lambda r: pair.colloid_colloid(r, 39.478, 1.0, 5.0, 5.0)),
    ("colloid-unequal", ["pair_style colloid 30.0", "pair_coeff 1 1 39.478 1.0 10.0 10.0 30.0",
                         "pair_coeff 1 2 75.0 1.0 10.0 5.0 30.0",
                         "pair_coeff 2 2 39.478 1.0 5.0 5.0 30.0"],
     (1, 2), (7.9, 16.0), lambda r: pair.colloid_colloid(r, 75.0, 1.0, 5.0, 2.5)),
    # pair_write prints lj/expand without its shift offset (eps here): compare with U - eps
    ("wca-expand", ["pair_style lj/expand 0.5612310241546865", "pair_coeff * * 2.5 0.5 3.5"],
     (1, 1), (3.96, 4.06), lambda r: np.subtract(pair.wca_expand(r, 2.5, 0.5, 3.5), (2.5, 0))),
    ("colloid-cs", ["pair_style colloid 30.0", "pair_coeff 1 1 39.478 1.0 10.0 10.0 30.0",
                    "pair_coeff 1 2 75.398 1.0 10.0 0.0 30.0", "pair_coeff 2 2 1.0 1.0 0 0 2.5"],
     (1, 2), (5.8, 12.0), lambda r: pair.colloid_solvent(r, 75.398, 1.0, 5.0)),
])
def test_matches_lammps_pair_write(name, setup, types, rng, ours):
    t = lmp.pair_table(BOX + setup, *types, *rng, n=60)
    u = np.array([ours(r)[0] for r in t["r"]])
    f = np.array([-ours(r)[1] for r in t["r"]])
    np.testing.assert_allclose(u, t["energy"], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(f, t["force"], rtol=1e-7, atol=1e-9)


def test_tabulated_pair_follows_its_table_and_conserves_energy():
    """A table of LJ (U and F at 1 000 knots from 0.8 to 3.0) reproduces LJ to 1e-6 of the
    force scale between knots, its force is -dU/dr of its own energy (central differences to
    1e-7), and beyond the grid's ends it continues along the end tangents; forces over a
    configuration equal the LJ form's to the same tolerance."""
    import numpy as np

    from nanorheo import force, nlist
    from nanorheo.force import formulas
    from nanorheo.md.build import lj_liquid

    r = np.linspace(0.8, 3.0, 1000)
    u, du = np.array([formulas.lj(x, 1.0, 1.0) for x in r]).T
    table = force.Table(nlist.Cell(buffer=0.3))
    table.params[("lj", "lj")] = dict(r=r, U=u, F=-du)
    for x in np.linspace(0.85, 2.99, 157):
        ut, dut = table.energy(x, 0.0, 0.0, ("lj", "lj"))
        ul, dul = formulas.lj(x, 1.0, 1.0)
        assert abs(ut - ul) < 1e-6 * 400 and abs(dut - dul) < 1e-6 * 2e3
        h = 1e-5
        fd = (table.energy(x + h, 0, 0, ("lj", "lj"))[0]
              - table.energy(x - h, 0, 0, ("lj", "lj"))[0]) / (2 * h)
        assert abs(fd - dut) < 1e-7 * max(1.0, abs(dut))
    u_end, du_end = table.energy(3.5, 0, 0, ("lj", "lj"))
    assert du_end == pytest.approx(du[-1]) and u_end == pytest.approx(u[-1] + 0.5 * du[-1])
    st = lj_liquid(0.8442, (3, 3, 3), 1.0)
    st.positions += np.random.default_rng(1).uniform(-0.1, 0.1, st.positions.shape)
    st.box.wrap(st.positions, st.images)
    lj = force.LJ(nlist.Cell(buffer=0.3), default_r_cut=2.5)
    lj.params[("lj", "lj")] = dict(epsilon=1.0, sigma=1.0)
    table.r_cut[("lj", "lj")] = 2.5
    out = []
    for f in (lj, table):
        F, e, w = np.zeros((st.N, 3)), np.zeros(st.N), np.zeros(st.N)
        f.compute(st.positions, st.typeid, st.radius, st.species, st.box, F, e, w)
        out.append((F, e.sum()))
    assert np.abs(out[0][0] - out[1][0]).max() < 1e-6 * np.abs(out[0][0]).max()
    assert out[1][1] == pytest.approx(out[0][1], rel=1e-7)


@pytest.mark.parametrize("params,message", [
    (dict(r=[1.0, 2.0, 3.0], U=[0, 0, 0], F=[0, 0, 0]), "needs r, U, F of one length >= 4"),
    (dict(r=[1.0, 2.0, 2.5, 3.0], U=[0] * 4, F=[0] * 4), "must be a uniform increasing grid"),
    (dict(r=[1.0, 2.0, 3.0, 4.0], U=[0, float("nan"), 0, 0], F=[0] * 4), "must be finite"),
    (dict(r=[1.0, 2.0], U=[0, 0]), "needs exactly the arrays"),
])
def test_tabulated_pair_input_errors(params, message):
    from nanorheo import force, nlist
    from nanorheo.core.errors import ConfigError
    from nanorheo.core.state import Species

    table = force.Table(nlist.Cell())
    table.params[("a", "a")] = params
    with pytest.raises(ConfigError, match=message):
        table.tables([Species("a")])
