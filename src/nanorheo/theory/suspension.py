"""Viscosity of hard-sphere suspensions against volume fraction phi (dimensionless eta/eta_s).

- Einstein–Batchelor: 1 + 2.5 phi + 6.2 phi^2 (Batchelor, J. Fluid Mech. 83, 97 (1977)), the
  dilute limit;
- Krieger–Dougherty: (1 - phi/phi_c)^(-[eta] phi_c), [eta] = 2.5 for no-slip spheres
  (Krieger & Dougherty, Trans. Soc. Rheol. 3, 137 (1959));
- Quemada: (1 - phi/phi_c)^(-2) (Quemada, Rheol. Acta 16, 82 (1977)).
"""

from __future__ import annotations

import numpy as np

#: the intrinsic viscosity [eta] of no-slip spheres (Einstein 1906)
INTRINSIC_VISCOSITY = 2.5


def einstein_batchelor(phi):
    """1 + 2.5 phi + 6.2 phi^2."""
    return 1.0 + 2.5 * phi + 6.2 * phi**2


def krieger_dougherty(phi, phi_c: float, intrinsic: float = INTRINSIC_VISCOSITY):
    """(1 - phi/phi_c)^(-[eta] phi_c)."""
    return (1.0 - np.asarray(phi) / phi_c) ** (-intrinsic * phi_c)


def quemada(phi, phi_c: float):
    """(1 - phi/phi_c)^(-2)."""
    return (1.0 - np.asarray(phi) / phi_c) ** -2.0
