"""Measure the SRD viscosity from Python and compare with kinetic theory.

Run: python examples/srd_viscosity.py   (about 20 s)
"""

import nanorheo
from nanorheo.analysis.profiles import SlabProfile
from nanorheo.analysis.viscosity import MullerPlatheViscosity
from nanorheo.srd import SRDIntegrator, theory
from nanorheo.srd.build import random_fluid
from nanorheo.srd.shear import MullerPlathe

STEPS_EQ, STEPS = 2000, 20000

state = random_fluid(nanorheo.Box(10, 10, 20), density=5, seed=1)
sim = nanorheo.Simulation(state, seed=1)
sim.operations.integrator = SRDIntegrator(dt=0.1)
swapper = MullerPlathe(period=2, slabs=20)
profile = SlabProfile(slabs=20, period=10, start=STEPS_EQ, block_steps=STEPS // 10)
eta = MullerPlatheViscosity(swapper, profile)
sim.operations.updaters.append(swapper)
sim.operations.computes += [profile, eta]
sim.run(STEPS_EQ + STEPS)

measured = eta.viscosity()
expected = theory.transport(M=5, dt=0.1).eta
print(f"eta = {measured}  (theory {expected:.4f})")
