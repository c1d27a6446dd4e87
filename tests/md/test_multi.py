"""The size-disparate neighbour list (nlist.Multi) against all pairs, and its input errors."""

import numpy as np
import pytest

from nanorheo import Box, Species, State, force, nlist
from nanorheo.core.errors import ConfigError
from nanorheo.md.build import random_packing, solvent_outside

SPECIES = [Species("lj"), Species("np", mass=65.0, radius=2.5), Species("small", radius=0.5)]
CUTS = {("lj", "lj"): 2.5, ("lj", "np"): 6.5, ("np", "np"): 9.0, ("small", "small"): 1.5,
        ("lj", "small"): 2.0}  # np-small: no interaction


def _mixture(seed=0):
    box = Box(24.0, 22.0, 26.0)
    centres = random_packing(box, 2.5, n=12, seed=seed)
    solvent = solvent_outside(box, centres, np.full(12, 2.5), 0.5, seed=seed)
    x = np.concatenate([centres, solvent])
    typeid = np.concatenate([np.ones(12), np.zeros(len(solvent))]).astype(np.int32)
    typeid[12::7] = 2
    return box, x, typeid


@pytest.mark.parametrize("buffer", [0.0, 0.4])
def test_multi_list_finds_each_type_pair_within_its_cutoff(buffer):
    """Rows hold exactly the pairs within their type pair's cutoff + buffer, grouped by the
    neighbours' type as ``segment`` says, whatever the row capacity guessed first."""
    box, x, typeid = _mixture()
    nl = nlist.Multi(buffer=buffer)
    nl._type_capacity = np.array([3, 3, 3])  # too small: the build must grow the rows
    for pair, rc in CUTS.items():
        nl.require(rc, pair)
    nl.update(x, box, typeid, SPECIES)
    names = [s.name for s in SPECIES]
    cut = np.zeros((3, 3))
    for (a, b), rc in CUTS.items():
        cut[names.index(a), names.index(b)] = cut[names.index(b), names.index(a)] = rc + buffer
    d = x[:, None] - x[None]
    d -= box.lengths * np.round(d / box.lengths)
    r = np.sqrt((d**2).sum(-1))
    np.fill_diagonal(r, np.inf)
    within = r < cut[typeid[:, None], typeid[None, :]]
    for i in range(len(x)):
        row = nl.neigh[nl.start[i]:nl.start[i + 1]]
        assert list(np.sort(row)) == list(np.flatnonzero(within[i]))
        for b in range(3):
            group = row[nl.segment[i, b]:nl.segment[i, b + 1]]
            assert (typeid[group] == b).all()


@pytest.mark.parametrize("tensor", [False, True])
def test_grouped_kernel_equals_the_generic_one(tensor):
    """The forces, energies, virial (and tensor) of pair_style colloid (point-point groups
    branch-free, the rest with their forms) and of LJ over the grouped Multi list equal the
    generic kernel over a Cell list to rounding, and the closest approach is the same."""
    box, x, typeid = _mixture(seed=2)
    typeid[typeid == 2] = 0
    results = []
    for make in (lambda: nlist.Multi(buffer=0.3), lambda: nlist.Cell(buffer=0.3)):
        col = force.Colloid(make())
        col.params[("lj", "lj")] = dict(A=144.0, sigma=1.0)
        col.r_cut[("lj", "lj")] = 2.5
        col.params[("lj", "np")] = dict(A=72.0, sigma=1.0)
        col.r_cut[("lj", "np")] = 6.5
        col.params[("np", "np")] = dict(A=1.0, sigma=1.0)
        col.r_cut[("np", "np")] = 9.0
        lj = force.LJ(make(), default_r_cut=2.5)
        lj.params[("lj", "lj")] = dict(epsilon=1.0, sigma=1.0)
        st = State(box, x, np.zeros_like(x), species=SPECIES[:2], typeid=typeid)
        f, e, w = np.zeros_like(x), np.zeros(len(x)), np.zeros(len(x))
        t = np.zeros((len(x), 6)) if tensor else None
        closest = col.compute(st.positions, st.typeid, st.radius, st.species, box, f, e, w,
                              tensor=t)
        lj.compute(st.positions, st.typeid, st.radius, st.species, box, f, e, w,
                   accumulate=True, tensor=t)
        results.append((f, e, w, t, closest))
    (f1, e1, w1, t1, c1), (f2, e2, w2, t2, c2) = results
    scale = np.abs(f2).max()
    np.testing.assert_allclose(f1, f2, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(e1, e2, rtol=1e-12, atol=1e-12 * np.abs(e2).max())
    np.testing.assert_allclose(w1, w2, rtol=0, atol=1e-12 * np.abs(w2).max())
    if tensor:
        np.testing.assert_allclose(t1, t2, rtol=0, atol=1e-12 * np.abs(t2).max())
    assert c1 == c2


def test_multi_list_rebuilds_only_past_half_the_buffer():
    box, x, typeid = _mixture()
    nl = nlist.Multi(buffer=0.4)
    nl.require(2.5)
    assert nl.update(x, box, typeid, SPECIES)
    y = x.copy()
    y[5, 0] += 0.19
    assert not nl.update(y, box, typeid, SPECIES)
    y[5, 0] += 0.02
    assert nl.update(y, box, typeid, SPECIES) and nl.builds == 2


def test_multi_list_input_errors():
    box, x, typeid = _mixture()
    nl = nlist.Multi(buffer=0.3)
    with pytest.raises(ConfigError, match="nlist.r_cut = 0: must be set by a force"):
        nl.update(x, box, typeid, SPECIES)
    nl.require(11.0, ("np", "np"))
    with pytest.raises(ConfigError, match=r"nlist cutoff \+ buffer = 11.3: must be <= half"):
        nl.update(x, box, typeid, SPECIES)
    with pytest.raises(ConfigError, match="nlist.buffer = -1.0: must be >= 0"):
        nlist.Multi(buffer=-1.0)


def test_a_restored_multi_list_is_the_list_of_the_last_build():
    """After load_state_dict the first update rebuilds from the saved positions of the last
    build, so the rows (and the order of the force sums) are those of the continued run."""
    box, x, typeid = _mixture()
    nl = nlist.Multi(buffer=0.4)
    nl.require(2.5)
    nl.update(x, box, typeid, SPECIES)
    y = x + 0.05
    box.wrap(y)
    assert not nl.update(y, box, typeid, SPECIES)
    again = nlist.Multi(buffer=0.4)
    again.require(2.5)
    again.load_state_dict(nl.state_dict())
    assert not again.update(y, box, typeid, SPECIES)
    assert np.array_equal(again.neigh, nl.neigh) and np.array_equal(again.start, nl.start)
    fresh = nlist.Multi(buffer=0.4)
    fresh.require(2.5)
    fresh.update(y, box, typeid, SPECIES)
    assert not np.array_equal(fresh.neigh, nl.neigh)  # built elsewhere: another order
