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
    box, x, typeid = _mixture()
    nl = nlist.Multi(buffer=buffer)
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
        assert list(nl.neigh[nl.start[i]:nl.start[i + 1]]) == list(np.flatnonzero(within[i]))


def test_multi_and_cell_lists_give_the_same_colloid_forces():
    box, x, typeid = _mixture(seed=2)
    typeid[typeid == 2] = 0
    forces = []
    for nl in (nlist.Multi(buffer=0.3), nlist.Cell(buffer=0.3)):
        col = force.Colloid(nl)
        col.params[("lj", "lj")] = dict(A=144.0, sigma=1.0)
        col.r_cut[("lj", "lj")] = 2.5
        col.params[("lj", "np")] = dict(A=72.0, sigma=1.0)
        col.r_cut[("lj", "np")] = 6.5
        col.params[("np", "np")] = dict(A=1.0, sigma=1.0)
        col.r_cut[("np", "np")] = 9.0
        st = State(box, x, np.zeros_like(x), species=SPECIES[:2], typeid=typeid)
        f, e, w = np.zeros_like(x), np.zeros(len(x)), np.zeros(len(x))
        col.compute(st.positions, st.typeid, st.radius, st.species, box, f, e, w)
        forces.append((f, e))
    assert np.array_equal(forces[0][0], forces[1][0])  # same pairs, same order: same bits
    assert np.array_equal(forces[0][1], forces[1][1])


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
