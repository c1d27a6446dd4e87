"""Stochastic Rotation Dynamics (SRD / MPCD) solvent.

References: Malevanets & Kapral, J. Chem. Phys. 110, 8605 (1999), doi:10.1063/1.478857;
Gompper, Ihle, Kroll & Winkler, Adv. Polym. Sci. 221, 1 (2009), doi:10.1007/978-3-540-87706-6_1.
"""

from nanorheo.srd.integrator import COLLISION_RULES, THERMOSTATS, SRDIntegrator

__all__ = ["SRDIntegrator", "COLLISION_RULES", "THERMOSTATS"]
