"""Stokes drag and its finite-size corrections in a simple cubic periodic box.

The lattice sum xi = 2.837297 of a simple cubic array sets the leading correction of both the
drag on a sphere of the array (Hasimoto, J. Fluid Mech. 5, 317 (1959), who gives 2.8373) and
the diffusion coefficient of a particle in a periodic box (Yeh & Hummer, J. Phys. Chem. B 108,
15873 (2004); Dünweg & Kremer, J. Chem. Phys. 99, 6983 (1993)).

Drag in the convention of Zick & Homsy (J. Fluid Mech. 115, 13 (1982)), F the whole force per
sphere that balances the mean pressure drop and U the superficial velocity: for no-slip,
K = 1 / (1 - xi x + 4.19 x^3 - 27.4 x^6), x = R/L; for slip, 1 / (1 - (2/3) xi x), the
point-force mobility correction 1/zeta = 1/(4 pi eta R) - xi/(6 pi eta L), which has no x^3 term
(a slip sphere has no Faxén Laplacian and no degenerate quadrupole).
"""

from __future__ import annotations

import math

from nanorheo.core.errors import require

#: xi, the lattice sum of a simple cubic array
LATTICE_SUM = 2.837297
#: Hasimoto's series for no-slip spheres: K = 1 / (1 - a1 x + a3 x^3 - a6 x^6)
HASIMOTO = (LATTICE_SUM, 4.19, 27.4)


def stokes_coefficient(slip: bool) -> float:
    """c of the Stokes drag c pi eta R U on a sphere: 6 (no-slip), 4 (slip)."""
    return 4.0 if slip else 6.0


def periodic_array_factor(x: float, slip: bool = False) -> float:
    """K(x = R/L) of a simple cubic array of no-slip or slip spheres in Stokes flow, in the
    Zick–Homsy convention (whole force per sphere, superficial velocity)."""
    if not slip:
        a1, a3, a6 = HASIMOTO
        return 1.0 / (1.0 - a1 * x + a3 * x**3 - a6 * x**6)
    return 1.0 / (1.0 - 2.0 / 3.0 * LATTICE_SUM * x)


def periodic_drag(eta: float, radius: float, L: float, speed: float,
                  slip: bool = False) -> float:
    """Hydrodynamic drag [force] the fluid exerts on a sphere of a simple cubic array of period
    L held against a uniform body force on the fluid, at ``speed`` relative to the fluid's
    mean (interstitial) velocity: Stokes' drag times K (1 - c)^2, c = 4 pi x^3 / 3 (the
    force on the fluid inside the sphere's volume is not counted, and the interstitial speed
    is U / (1 - c))."""
    x = radius / L
    c = 4.0 * math.pi / 3.0 * x**3
    return (stokes_coefficient(slip) * math.pi * eta * radius * speed
            * periodic_array_factor(x, slip) * (1.0 - c) ** 2)


def yeh_hummer(D_pbc: float, kT: float, eta: float, L: float) -> float:
    """Infinite-system diffusion coefficient D_pbc + xi kT / (6 pi eta L) of a particle in a
    cubic periodic box of edge L [length^2/time]."""
    require(eta > 0 and L > 0, "eta/L", (eta, L), "must be > 0")
    return D_pbc + LATTICE_SUM * kT / (6.0 * math.pi * eta * L)
