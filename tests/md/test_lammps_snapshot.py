"""Whole configurations against LAMMPS (``run 0``): forces, potential energy and the pair
virial tensor of an LJ liquid and of nanoparticles of two radii in an LJ solvent
(``pair_style colloid``, every branch), to 1e-10 relative; and force = -dU/dr by finite
differences, Newton's third law, for the colloid branches on their own."""

import numpy as np
import pytest

from nanorheo import Box, Species, force
from nanorheo.backends import lammps as lmp
from nanorheo.force import formulas
from nanorheo.nlist import Cell

lammps_only = pytest.mark.skipif(not lmp.lammps_available(),
                                 reason="LAMMPS not installed (pip install lammps mpich)")


def _ours(pair, x, typeid, species, box):
    n = len(x)
    f, e, w, t = np.zeros((n, 3)), np.zeros(n), np.zeros(n), np.zeros((n, 6))
    radius = np.array([s.radius for s in species])[typeid]
    pair.compute(x, typeid, radius, species, box, f, e, w, tensor=t)
    return f, float(e.sum()), t.sum(axis=0)


def _lattice_solvent(box, centers, radii, spacing, seed):
    """Solvent on a jittered simple cubic lattice, no point within radius + 1 of a centre."""
    rg = np.random.default_rng(seed)
    g = [np.arange(0.5, length, spacing) for length in box.lengths]
    pts = np.array(np.meshgrid(*g, indexing="ij")).reshape(3, -1).T
    pts = (pts + rg.uniform(-0.05, 0.05, pts.shape)) % box.lengths
    keep = np.ones(len(pts), bool)
    for c, a in zip(centers, radii, strict=True):
        d = pts - c
        d -= box.lengths * np.round(d / box.lengths)
        keep &= np.sqrt((d**2).sum(1)) > a + 1.0
    return pts[keep]


def _suspension():
    """Four nanoparticles (a = 2.5 and 1.5 sigma) in an LJ solvent, a 22 sigma box."""
    box = Box(22.0, 22.0, 22.0)
    centers = np.array([[5.0, 5.0, 5.0], [12.6, 5.2, 5.1], [5.3, 13.0, 15.0],
                        [16.0, 16.5, 12.0]])
    radii = np.array([2.5, 2.5, 1.5, 1.5])
    solvent = _lattice_solvent(box, centers, radii, 1.15, seed=4)
    x = np.concatenate([solvent, centers])
    typeid = np.concatenate([np.zeros(len(solvent), np.int32), [1, 1, 2, 2]]).astype(np.int32)
    species = [Species("S", 1.0), Species("A", 65.0, 2.5), Species("B", 14.0, 1.5)]
    # LAMMPS pair_coeff i j A sigma d1 d2 rc, with pair_modify shift yes
    table = {("S", "S"): (144.0, 1.0, 3.0), ("S", "A"): (72.0, 1.0, 6.5),
             ("S", "B"): (60.0, 1.0, 5.5), ("A", "A"): (12.9, 1.0, 8.0),
             ("A", "B"): (10.0, 1.0, 7.0), ("B", "B"): (4.0, 1.0, 6.0)}
    col = force.Colloid(Cell(buffer=0.4))
    for pair, (A, sigma, rc) in table.items():
        col.params[pair] = dict(A=A, sigma=sigma)
        col.r_cut[pair] = rc
    names = [s.name for s in species]
    diam = {s.name: 2 * s.radius for s in species}
    setup = ["pair_style colloid 8.0", "pair_modify shift yes", "neighbor 0.4 bin"]
    for (a, b), (A, sigma, rc) in table.items():
        i, j = sorted((names.index(a) + 1, names.index(b) + 1))
        da, db = (diam[a], diam[b]) if names.index(a) < names.index(b) else (diam[b], diam[a])
        setup.append(f"pair_coeff {i} {j} {A} {sigma} {da} {db} {rc}")
    return box, x, typeid, species, col, setup


@lammps_only
def test_colloid_suspension_matches_lammps():
    box, x, typeid, species, col, setup = _suspension()
    f, e, w = _ours(col, x, typeid, species, box)
    ref = lmp.forces_energy_virial(setup, x, typeid, box.lengths, [s.mass for s in species])
    scale = np.abs(ref["forces"]).max()
    assert scale > 1.0  # the nanoparticles and the solvent do push each other
    np.testing.assert_allclose(f, ref["forces"], rtol=0, atol=1e-10 * scale)
    assert e == pytest.approx(ref["energy"], rel=1e-10)
    np.testing.assert_allclose(w, ref["virial"], rtol=0, atol=1e-10 * np.abs(ref["virial"]).max())


@lammps_only
def test_lj_liquid_matches_lammps():
    """An LJ liquid near the triple point (fcc at rho = 0.8442, jittered), lj/cut 2.5 shifted."""
    cells = 6
    a = (4 / 0.8442) ** (1 / 3)
    base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    g = np.array(np.meshgrid(*[np.arange(cells)] * 3, indexing="ij")).reshape(3, -1).T
    x = ((g[:, None, :] + base[None]) * a).reshape(-1, 3)
    x += np.random.default_rng(2).uniform(-0.08, 0.08, x.shape)
    box = Box(cells * a, cells * a, cells * a)
    x %= box.lengths
    typeid = np.zeros(len(x), np.int32)
    species = [Species("S")]
    lj = force.LJ(Cell(buffer=0.3), default_r_cut=2.5)
    lj.params[("S", "S")] = dict(epsilon=1.0, sigma=1.0)
    f, e, w = _ours(lj, x, typeid, species, box)
    ref = lmp.forces_energy_virial(["pair_style lj/cut 2.5", "pair_coeff 1 1 1.0 1.0",
                                    "pair_modify shift yes"], x, typeid, box.lengths, [1.0])
    scale = np.abs(ref["forces"]).max()
    np.testing.assert_allclose(f, ref["forces"], rtol=0, atol=1e-10 * scale)
    assert e == pytest.approx(ref["energy"], rel=1e-10)
    np.testing.assert_allclose(w, ref["virial"], rtol=0, atol=1e-10 * np.abs(ref["virial"]).max())


def test_colloid_branches_follow_the_radii_and_are_gradients():
    """The branch of force.Colloid is chosen by the types' radii; each branch's force is
    -dU/dr by central differences; the pair forces sum to zero (Newton 3)."""
    A, sigma = 72.0, 1.0
    p = np.array([A, sigma])
    from nanorheo.force import _kernels as K

    for (ai, aj), ref, r in [((2.5, 1.5), formulas.colloid_colloid(5.3, A, sigma, 2.5, 1.5), 5.3),
                             ((2.5, 0.0), formulas.colloid_solvent(3.9, A, sigma, 2.5), 3.9),
                             ((0.0, 2.5), formulas.colloid_solvent(3.9, A, sigma, 2.5), 3.9),
                             ((0.0, 0.0), formulas.colloid_point(1.2, A, sigma), 1.2)]:
        u, du = K.pair_energy(K.KIND_COLLOID, r, ai, aj, p)
        assert (u, du) == ref
        h = 1e-6 * r
        fd = (K.pair_energy(K.KIND_COLLOID, r + h, ai, aj, p)[0]
              - K.pair_energy(K.KIND_COLLOID, r - h, ai, aj, p)[0]) / (2 * h)
        assert du == pytest.approx(fd, rel=1e-6)
    box, x, typeid, species, col, _ = _suspension()
    f, _, _ = _ours(col, x, typeid, species, box)
    assert np.abs(f.sum(axis=0)).max() < 1e-10 * np.abs(f).max()
