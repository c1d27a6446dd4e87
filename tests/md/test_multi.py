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
    """12 spheres of radius 2.5 and solvent at 0.5 / sigma^3 around them, no two solvent
    atoms closer than 0.9 (so the pair energies are of a liquid's size)."""
    box = Box(24.0, 22.0, 26.0)
    centres = random_packing(box, 2.5, n=12, seed=seed)
    solvent = solvent_outside(box, centres, np.full(12, 2.5), 0.5, seed=seed)
    d = solvent[:, None] - solvent[None]
    d -= box.lengths * np.round(d / box.lengths)
    close = np.triu((d * d).sum(-1) < 0.81, 1)
    solvent = solvent[~close.any(axis=0)]
    x = np.concatenate([centres, solvent])
    typeid = np.concatenate([np.ones(12), np.zeros(len(solvent))]).astype(np.int32)
    typeid[12::7] = 2
    return box, x, typeid


@pytest.mark.parametrize("buffer, newton", [(0.0, False), (0.4, False), (0.0, True),
                                            (0.4, True)])
def test_multi_list_finds_each_type_pair_within_its_cutoff(buffer, newton):
    """Rows hold exactly the pairs within their type pair's cutoff + buffer, grouped by the
    neighbours' type as ``segment`` says, whatever the row capacity guessed first; with
    ``newton`` the pairs of point particles are held once (in one of the two rows), those of
    a sphere and a point particle in the sphere's row alone, the rest in both."""
    box, x, typeid = _mixture()
    nl = nlist.Multi(buffer=buffer, newton=newton)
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
    held = np.zeros_like(within, dtype=np.int64)
    for i in range(len(x)):
        row = nl.row(i)
        assert len(set(row)) == len(row)
        held[i, row] += 1
        for b in range(3):
            group = row[nl.segment[i, b]:nl.segment[i, b + 1]]
            assert (typeid[group] == b).all()
    point = np.array([sp.radius == 0.0 for sp in SPECIES])[typeid]
    once = newton & (point[:, None] | point[None, :])  # point pairs; sphere-point pairs
    assert nl.half.any() == newton
    assert np.array_equal(held[~once], within[~once].astype(np.int64))  # in both rows
    both = held + held.T
    assert np.array_equal(both[once], within[once].astype(np.int64))    # in exactly one
    sphere_point = newton & ~point[:, None] & point[None, :]
    assert np.array_equal(held[sphere_point], within[sphere_point].astype(np.int64))


@pytest.mark.parametrize("tensor, newton", [(False, False), (True, False), (False, True),
                                            (True, True)])
def test_grouped_kernel_equals_the_generic_one(tensor, newton):
    """The forces, energies, virial (and tensor) of pair_style colloid (point-point groups
    branch-free, the rest with their forms) and of LJ over the grouped Multi list equal the
    generic kernel over a Cell list to rounding, per particle (with ``newton`` the energy and
    virial shares of the pairs kept once go to one particle: their sums), and the closest
    approach is the same."""
    box, x, typeid = _mixture(seed=2)
    typeid[typeid == 2] = 0
    results = []
    for make in (lambda: nlist.Multi(buffer=0.3, newton=newton),
                 lambda: nlist.Cell(buffer=0.3)):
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
    if newton:  # the shares differ, the sums do not
        e1, e2, w1, w2 = e1.sum(), e2.sum(), w1.sum(), w2.sum()
        if tensor:
            t1, t2 = t1.sum(axis=0), t2.sum(axis=0)
    np.testing.assert_allclose(e1, e2, rtol=1e-12, atol=1e-12 * np.abs(e2).max())
    np.testing.assert_allclose(w1, w2, rtol=0, atol=1e-11 * np.abs(w2).max())
    if tensor:
        np.testing.assert_allclose(t1, t2, rtol=0, atol=1e-11 * np.abs(t2).max())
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
    assert all(np.array_equal(again.row(i), nl.row(i)) for i in range(len(y)))
    fresh = nlist.Multi(buffer=0.4)
    fresh.require(2.5)
    fresh.update(y, box, typeid, SPECIES)
    assert not all(np.array_equal(fresh.row(i), nl.row(i)) for i in range(len(y)))  # elsewhere


def test_newton_pairs_are_bit_identical_for_any_thread_count():
    """The pairs kept once (slabs: even then odd in parallel, each particle's sum in list
    order) give the same bits for 1 and 2 threads over 50 steps, and the full list's forces to
    rounding."""
    import numba

    from nanorheo import Simulation, md
    from nanorheo.md.build import lj_liquid

    def run(threads, newton):
        st = lj_liquid(0.8442, (8, 8, 8), 1.5, seed=3)
        lj = force.LJ(nlist.Multi(buffer=0.3, newton=newton), default_r_cut=2.5)
        lj.params[("lj", "lj")] = dict(epsilon=1.0, sigma=1.0)
        integ = md.Integrator(0.005, methods=[md.methods.NVE()], forces=[lj],
                              virial_tensor=True)
        sim = Simulation(st, seed=1, threads=threads)
        sim.operations.integrator = integ
        sim.run(50, progress=False)
        return st, integ, lj.nlist

    before = numba.get_num_threads()
    try:
        (a, ia, nl), (b, ib, _) = run(1, True), run(2, True)
        c, ic, full = run(2, False)
    finally:
        numba.set_num_threads(before)
    assert nl.half.all() and len(nl.slab_start) - 1 >= 4
    assert np.array_equal(a.positions, b.positions) and np.array_equal(ia.forces, ib.forces)
    assert nl.pairs * 2 == full.pairs
    np.testing.assert_allclose(ia.virial, ic.virial, rtol=1e-10)
    np.testing.assert_allclose(a.positions, c.positions, rtol=0, atol=1e-9)


@pytest.mark.parametrize("layers", range(4, 40))
def test_newton_slabs_are_whole_layers_shared_evenly_by_two_threads(layers):
    """The slabs of the Newton kernel are a multiple of 4 runs of whole, consecutive z layers
    (each at least one layer, so a slab's pairs reach only the next), and the two halves of
    each colour's slabs (2 threads' shares) differ by at most one layer."""
    from nanorheo.nlist.multi import slab_layers
    slab = slab_layers(layers)
    assert len(slab) == layers and slab[0] == 0 and (np.diff(slab) >= 0).all()
    size = np.bincount(slab)
    assert len(size) % 4 == 0 and (size >= 1).all() and (np.diff(slab) <= 1).all()
    for colour in (0, 1):
        mine = size[colour::2]
        assert abs(mine[:len(mine) // 2].sum() - mine[len(mine) // 2:].sum()) <= 1


def test_a_form_other_than_lennard_jones_keeps_both_rows():
    """A pair form the Newton kernel does not evaluate (WCA) turns Newton's law off in its
    Multi list: the point particles' pairs stay in both rows and the forces equal the
    generic kernel's over a Cell list."""
    box, x, typeid = _mixture(seed=3)
    typeid[typeid == 2] = 0
    results = []
    for nl in (nlist.Multi(buffer=0.3), nlist.Cell(buffer=0.3)):
        wca = force.WCA(nl)
        for pair, contact in ((("lj", "lj"), 1.0), (("lj", "np"), 3.5), (("np", "np"), 6.0)):
            wca.params[pair] = dict(epsilon=1.0, sigma_add=1.0)
            wca.r_cut[pair] = 2.0 ** (1.0 / 6.0) * contact
        st = State(box, x, np.zeros_like(x), species=SPECIES[:2], typeid=typeid)
        f, e, w = np.zeros_like(x), np.zeros(len(x)), np.zeros(len(x))
        wca.compute(st.positions, st.typeid, st.radius, st.species, box, f, e, w)
        results.append(f)
        if isinstance(nl, nlist.Multi):
            assert not nl.newton and not nl.half.any()
    assert np.abs(results[1]).max() > 1.0
    np.testing.assert_allclose(results[0], results[1], rtol=0,
                               atol=1e-12 * np.abs(results[1]).max())
