"""Pair potentials of colloids and Lennard-Jones particles: energy and dU/dr, as numba scalars.

Each function returns ``(U, dUdr)`` at centre distance r; the force on particle i from j is
-dUdr (r_i - r_j)/r. The forms follow the LAMMPS documentation so results can be compared one to
one (tests cross-check them against LAMMPS ``pair_write`` when LAMMPS is installed):

- ``lj``: 4 eps [(sigma/r)^12 - (sigma/r)^6]; WCA is lj cut at 2^(1/6) sigma and shifted by +eps.
- ``colloid_colloid``: two spheres of radii a1, a2 made of LJ material, integrated (Everaers &
  Ejtehadi, PRE 67, 041710 (2003), doi:10.1103/PhysRevE.67.041710; LAMMPS ``pair_style
  colloid``): U = U_A + U_R with the Hamaker attraction
  U_A = -(A/6) [2a1a2/(r^2-(a1+a2)^2) + 2a1a2/(r^2-(a1-a2)^2) + ln((r^2-(a1+a2)^2)/(r^2-(a1-a2)^2))]
  and the integrated repulsion
  U_R = (A/37800) (sigma^6/r) sum_k c_k (r^2 + b_k r + e_k)/(r + q_k)^7.
- ``colloid_point``: two LJ particles in ``colloid``'s terms, A/36 [(sigma/r)^12 - (sigma/r)^6].
- ``colloid_solvent``: an LJ particle and a sphere of radius a:
  U = 2 a^3 sigma^3 A / (9 (a^2 - r^2)^3) [1 - (5a^6 + 45a^4 r^2 + 63a^2 r^4 + 15 r^6) sigma^6
  / (15 (a - r)^6 (a + r)^6)].
- ``yukawa_colloid``: (A/kappa) exp(-kappa (r - (r_i + r_j))) (LAMMPS ``yukawa/colloid``).
- ``table``: a cubic Hermite spline through tabulated U and dU/dr on a uniform grid (C1, its
  force the exact derivative of its energy), for effective potentials measured elsewhere.
- ``hamaker``: U_A alone (van der Waals of two spheres, Hamaker 1937); with ``yukawa_colloid``
  it is the DLVO potential.
"""

from __future__ import annotations

import math

from numba import njit


@njit(cache=True)
def lj(r, eps, sigma):
    """Lennard-Jones 12-6: (U, dU/dr)."""
    sr6 = (sigma / r) ** 6
    u = 4.0 * eps * (sr6 * sr6 - sr6)
    return u, -24.0 * eps * (2.0 * sr6 * sr6 - sr6) / r


def lj_tail(eps, sigma, rc):
    """The LJ integrals beyond the cutoff rc of the long-range corrections: (int r^2 U dr,
    int r^3 dU/dr dr) from rc to infinity = (4 eps sigma^3 [x^9/9 - x^3/3],
    4 eps sigma^3 [2 x^3 - 4 x^9/3]) with x = sigma/rc (Allen & Tildesley, section 2.8)."""
    x3 = (sigma / rc) ** 3
    x9 = x3 * x3 * x3
    c = 4.0 * eps * sigma**3
    return c * (x9 / 9.0 - x3 / 3.0), c * (2.0 * x3 - 4.0 * x9 / 3.0)


@njit(cache=True)
def wca(r, eps, sigma):
    """Weeks–Chandler–Andersen: LJ cut at 2^(1/6) sigma and shifted up by eps (0 beyond)."""
    if r >= 2.0 ** (1.0 / 6.0) * sigma:
        return 0.0, 0.0
    u, du = lj(r, eps, sigma)
    return u + eps, du


@njit(cache=True)
def wca_expand(r, eps, sigma, delta):
    """WCA of the shifted distance r - delta (LAMMPS ``lj/expand`` cut at its minimum and
    shifted up by eps): for spheres with delta = a_i + a_j - sigma the repulsion acts on the
    surface gap, U(a_i + a_j) = eps, U = 0 beyond a gap of (2^(1/6) - 1) sigma — a steep,
    hard-sphere-like core whatever the radius."""
    return wca(r - delta, eps, sigma)


@njit(cache=True)
def hamaker(r, A, a1, a2):
    """van der Waals attraction of two spheres of radii a1, a2 [length], Hamaker constant A."""
    s2 = (a1 + a2) ** 2
    d2 = (a1 - a2) ** 2
    p = 2.0 * a1 * a2
    r2 = r * r
    xs = r2 - s2
    xd = r2 - d2
    u = -A / 6.0 * (p / xs + p / xd + math.log(xs / xd))
    du = -A / 6.0 * (-2.0 * r * p / (xs * xs) - 2.0 * r * p / (xd * xd) + 2.0 * r / xs
                     - 2.0 * r / xd)
    return u, du


@njit(cache=True, inline="always")
def _rep_term(r, c, b, e, q):
    """c (r^2 + b r + e) / (r + q)^7 and its r-derivative."""
    x = r + q
    x7 = x**7
    num = r * r + b * r + e
    return c * num / x7, c * ((2.0 * r + b) / x7 - 7.0 * num / (x7 * x))


@njit(cache=True)
def colloid_colloid(r, A, sigma, a1, a2):
    """Integrated LJ sphere–sphere potential (LAMMPS ``colloid``, both radii > 0)."""
    s = a1 + a2
    d = a1 - a2
    e_plus = 6.0 * (a1 * a1 + 7.0 * a1 * a2 + a2 * a2)
    e_minus = 6.0 * (a1 * a1 - 7.0 * a1 * a2 + a2 * a2)
    g = 0.0
    dg = 0.0
    for c, b, e, q in ((1.0, -7.0 * s, e_plus, -s), (1.0, 7.0 * s, e_plus, s),
                       (-1.0, 7.0 * d, e_minus, d), (-1.0, -7.0 * d, e_minus, -d)):
        t, dt = _rep_term(r, c, b, e, q)
        g += t
        dg += dt
    k = A * sigma**6 / 37800.0
    ur = k * g / r
    dur = k * (dg / r - g / (r * r))
    ua, dua = hamaker(r, A, a1, a2)
    return ua + ur, dua + dur


@njit(cache=True, inline="always")
def colloid_solvent_r2(r2, A, sigma, a):
    """:func:`colloid_solvent` from r^2, without a square root: (U, -dU/dr / r) (the pair
    force is the second times the pair vector). In powers of 1/(a^2 - r^2), branch-free."""
    a2 = a * a
    c = 2.0 * a2 * a * sigma**3 * A / 9.0
    cs = c * sigma**6 / 15.0
    iw = 1.0 / (a2 - r2)
    iw3 = iw * iw * iw
    iw9 = iw3 * iw3 * iw3
    n = 5.0 * a2 * a2 * a2 + 45.0 * a2 * a2 * r2 + 63.0 * a2 * r2 * r2 + 15.0 * r2 * r2 * r2
    dn = 90.0 * a2 * a2 + 252.0 * a2 * r2 + 90.0 * r2 * r2  # d n / dr / r
    return c * iw3 - cs * n * iw9, cs * (dn * iw9 + 18.0 * n * iw9 * iw) - 6.0 * c * iw3 * iw


@njit(cache=True)
def colloid_solvent(r, A, sigma, a):
    """An LJ particle at distance r from the centre of a sphere of radius a (LAMMPS ``colloid``)."""
    u, g = colloid_solvent_r2(r * r, A, sigma, a)
    return u, -g * r


@njit(cache=True)
def colloid_point(r, A, sigma):
    """Two point particles of LAMMPS ``colloid`` (both diameters 0): A/36 [(sigma/r)^12 -
    (sigma/r)^6], i.e. LJ with epsilon = A/144."""
    sr6 = (sigma / r) ** 6
    k = A / 36.0
    return k * (sr6 * sr6 - sr6), -k * (12.0 * sr6 * sr6 - 6.0 * sr6) / r


@njit(cache=True)
def yukawa_colloid(r, A, kappa, ri, rj):
    """Screened Coulomb repulsion of two colloids (LAMMPS ``yukawa/colloid``)."""
    ex = math.exp(-kappa * (r - (ri + rj)))
    return A / kappa * ex, -A * ex


@njit(cache=True)
def dlvo(r, A_yukawa, kappa, A_hamaker, a1, a2):
    """DLVO: screened-Coulomb repulsion plus Hamaker attraction of two spheres."""
    u1, d1 = yukawa_colloid(r, A_yukawa, kappa, a1, a2)
    u2, d2 = hamaker(r, A_hamaker, a1, a2)
    return u1 + u2, d1 + d2


@njit(cache=True)
def table(r, p):
    """The tabulated pair: ``p`` = (r_0, dr, n, U_0 .. U_(n-1), U'_0 .. U'_(n-1)) on the grid
    r_k = r_0 + k dr; a cubic Hermite spline between knots (U and dU/dr of the same cubic),
    the tangent line of the first knot below r_0 and of the last knot beyond the grid."""
    r0, dr, n = p[0], p[1], int(p[2])
    x = (r - r0) / dr
    if x <= 0.0 or x >= n - 1:
        k = 0 if x <= 0.0 else n - 1
        slope = p[3 + n + k]
        return p[3 + k] + slope * (r - (r0 + k * dr)), slope
    k = int(x)
    t = x - k
    u0, u1 = p[3 + k], p[4 + k]
    m0, m1 = p[3 + n + k] * dr, p[4 + n + k] * dr
    t2 = t * t
    t3 = t2 * t
    u = (2.0 * t3 - 3.0 * t2 + 1.0) * u0 + (t3 - 2.0 * t2 + t) * m0 \
        + (3.0 * t2 - 2.0 * t3) * u1 + (t3 - t2) * m1
    du = ((6.0 * t2 - 6.0 * t) * u0 + (3.0 * t2 - 4.0 * t + 1.0) * m0
          + (6.0 * t - 6.0 * t2) * u1 + (3.0 * t2 - 2.0 * t) * m1) / dr
    return u, du
