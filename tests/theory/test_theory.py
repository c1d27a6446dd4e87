"""SRD transport theory: closed forms, and the rotation averages it rests on, measured from the
collision kernel's own rotation matrices."""

import math

import numpy as np
import pytest
from numba import njit

from nanorheo.core import rng
from nanorheo.srd import _kernels, theory


def kikuchi(M, dt, alpha_deg, kT=1.0, m=1.0, a0=1.0):
    """The random-axis formulas as printed in Gompper et al. (2009), d = 3."""
    a = math.radians(alpha_deg)
    em = math.exp(-M)
    nu_kin = kT * dt / (2 * m) * (5 * M / ((M - 1 + em) * (2 - math.cos(a) - math.cos(2 * a))) - 1)
    nu_col = a0**2 / (18 * dt) * (1 - math.cos(a)) * (M - 1 + em) / M
    D = kT * dt / (2 * m) * (3 * M / ((1 - math.cos(a)) * (M - 1 + em)) - 1)
    return nu_kin, nu_col, D


@pytest.mark.parametrize("M,dt,alpha", [(5, 0.1, 90), (3, 1.0, 130), (10, 0.5, 45), (5, 2.0, 90)])
def test_random_axis_matches_published_formulas(M, dt, alpha):
    t = theory.transport(M, dt, alpha=alpha)
    nu_kin, nu_col, D = kikuchi(M, dt, alpha)
    assert t.nu_kin == pytest.approx(nu_kin, rel=1e-13)
    assert t.nu_col == pytest.approx(nu_col, rel=1e-13)
    assert t.D == pytest.approx(D, rel=1e-13)
    assert t.eta == pytest.approx(M * (nu_kin + nu_col), rel=1e-13)
    assert t.Sc == pytest.approx((nu_kin + nu_col) / D)
    assert t.mean_free_path == pytest.approx(dt)


def test_units_scale():
    # eta scales as m/(a0 tau): doubling the mass at fixed lambda keeps nu_col, scales rho
    a = theory.transport(5, 0.1)
    b = theory.transport(5, 0.1 * math.sqrt(2.0), mass=2.0)  # same lambda
    assert b.mean_free_path == pytest.approx(a.mean_free_path)
    assert b.density == pytest.approx(2 * a.density)


@njit
def _averages(seed, rule, cos_a, sin_a, n):
    key = rng.make_key(seed, 7, rng.STREAM_ROTATION)
    f = 0.0
    rxx = 0.0
    for c in range(n):
        r = _kernels.rotation_matrix(key, c, rule, cos_a, sin_a)
        # r = (R00, R01, R02, R10, R11, R12, R20, R21, R22); x = 0, z = 2
        f += r[0] * r[8] + r[2] * r[6]
        rxx += r[0]
    return f / n, rxx / n


@pytest.mark.parametrize("rule,alpha", [("random-axis", 90.0), ("random-axis", 130.0),
                                        ("random-axis", 45.0), ("lammps", 90.0)])
def test_rotation_averages_of_the_kernel(rule, alpha):
    """f = <R_xx R_zz + R_xz R_zx> and <R_xx> of the kernel's rotations equal the theory's."""
    n = 400_000
    a = math.radians(alpha)
    f, rxx = _averages(11, theory.RULES.index(rule), math.cos(a), math.sin(a), n)
    f_th, rxx_th = theory.rotation_averages(rule, alpha)
    # Monte Carlo error: each sample is bounded by 2 in magnitude -> sd <= 1; 5 sigma
    tol = 5.0 / math.sqrt(n)
    assert abs(f - f_th) < tol
    assert abs(rxx - rxx_th) < tol


def test_lammps_rule_has_smaller_kinetic_viscosity_same_collisional():
    r = theory.transport(5, 0.6, rule="random-axis")
    lmp = theory.transport(5, 0.6, rule="lammps")
    assert lmp.nu_col == pytest.approx(r.nu_col)
    assert lmp.D == pytest.approx(r.D)
    assert lmp.nu_kin < r.nu_kin


def test_bad_input():
    with pytest.raises(ValueError, match="M = 1: must be > 1"):
        theory.transport(1, 0.1)
    with pytest.raises(ValueError, match="alpha = 45: must be 90 for the lammps rule"):
        theory.transport(5, 0.1, alpha=45, rule="lammps")
    with pytest.raises(ValueError, match="rule = 'x'"):
        theory.transport(5, 0.1, rule="x")


def test_rotation_is_orthogonal():
    @njit
    def mats(rule, ca, sa):
        key = rng.make_key(3, 1, rng.STREAM_ROTATION)
        out = np.empty((200, 9))
        for c in range(200):
            r = _kernels.rotation_matrix(key, c, rule, ca, sa)
            for k in range(9):
                out[c, k] = r[k]
        return out

    for rule in (0, 1):
        R = mats(rule, math.cos(1.2), math.sin(1.2)).reshape(-1, 3, 3)
        eye = np.einsum("nij,nkj->nik", R, R)
        assert np.abs(eye - np.eye(3)).max() < 1e-14
        assert np.abs(np.linalg.det(R) - 1).max() < 1e-14


@pytest.mark.parametrize("rule,alpha", [("random-axis", 90.0), ("random-axis", 130.0),
                                        ("lammps", 90.0)])
def test_monte_carlo_averages_reproduce_the_plain_rule(rule, alpha):
    """collision_averages without SRD+a gives the closed forms (1 - f)P, (1 - <R_xx>)P and
    -(1 - <R_xx>)P/12 within 4 Monte Carlo standard errors (plus 1e-7: the Poisson tail
    beyond n_max)."""
    M = 5.0
    a = theory.collision_averages(M, rule, alpha, angular=False, samples=4000, seed=3)
    f, rxx = theory.rotation_averages(rule, alpha)
    P = (M - 1 + math.exp(-M)) / M
    assert a["kinetic_decay"] == pytest.approx((1 - f) * P, abs=4 * a["kinetic_decay_err"] + 1e-7)
    assert a["velocity_decay"] == pytest.approx((1 - rxx) * P,
                                                abs=4 * a["velocity_decay_err"] + 1e-7)
    assert a["collisional"] == pytest.approx(-(1 - rxx) * P / 12,
                                             abs=4 * a["collisional_err"] + 1e-7)


def test_angular_momentum_lowers_the_collisional_viscosity():
    """SRD+a at M = 5, 90 degrees: the collisional viscosity is ~0.40 of the plain rule's (the
    mean-field estimate with an isotropic inertia tensor is 1/2; fluctuations of I lower it)."""
    plain = theory.transport(5.0, 0.1)
    plus = theory.transport(5.0, 0.1, angular_momentum=True)
    assert plus.angular_momentum and not plain.angular_momentum
    assert 0.3 < plus.nu_col / plain.nu_col < 0.5
    assert plus.D > plain.D


def test_suspension_laws_agree_in_their_limits():
    """Krieger–Dougherty and Quemada start as Einstein's 1 + 2.5 phi; Quemada is
    Krieger–Dougherty with [eta] phi_c = 2; Einstein–Batchelor adds 6.2 phi^2."""
    from nanorheo.theory.suspension import einstein_batchelor, krieger_dougherty, quemada

    phi = np.array([1e-4, 1e-3])
    for law in (krieger_dougherty(phi, 0.64), quemada(phi, 0.8)):
        slope = (law - 1.0) / phi
        assert slope == pytest.approx([2.5, 2.5], rel=5e-3)
    assert quemada(0.3, 0.6) == pytest.approx(krieger_dougherty(0.3, 0.6, 2.0 / 0.6), rel=1e-14)
    assert quemada(0.3, 0.6) == pytest.approx(4.0)
    assert einstein_batchelor(0.1) == pytest.approx(1.312)
