"""One colloid in an SRD fluid: diffusion coefficient from the MSD against Stokes–Einstein.

    python benchmarks/colloid_diffusion.py --rule no-slip --steps 200000

Box L^3 (a0 = 1), colloid radius R = 2 a0 (a0 = R/2, the report's rule), M = 5, lambda = 0.1,
colloid mass density-matched. Prints D from the MSD (block error), its Yeh–Hummer
infinite-box value, and kT/(6 pi eta R) (no-slip) or kT/(4 pi eta R) (slip) with eta from SRD
kinetic theory, as JSON.
"""

import argparse
import json
import math
import time

import numpy as np

from nanorheo import Box, Simulation, Species, State
from nanorheo.analysis.msd import diffusion, yeh_hummer
from nanorheo.md.build import solvent_outside
from nanorheo.srd import SRDIntegrator, theory
from nanorheo.srd.colloids import Colloids
from nanorheo.srd.coupled import ColloidSRDIntegrator


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--rule", default="no-slip", choices=["no-slip", "slip"])
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--L", type=int, default=16)
    p.add_argument("--radius", type=float, default=2.0)
    p.add_argument("--lam", type=float, default=0.1)
    p.add_argument("--every", type=int, default=10)
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args()
    box = Box(a.L, a.L, a.L)
    c = np.array([[a.L / 2] * 3])
    x = solvent_outside(box, c, np.array([a.radius]), 5.0, seed=a.seed)
    rg = np.random.default_rng(a.seed)
    v = rg.normal(0, 1, (len(x), 3))
    v -= v.mean(0)
    st = State(box, x, v, species=[Species("srd")])
    mass = 5.0 * 4.0 / 3.0 * math.pi * a.radius**3
    col = Colloids(c, np.zeros((1, 3)), np.zeros((1, 3)), a.radius, mass)
    sim = Simulation(st, seed=a.seed)
    integ = ColloidSRDIntegrator(SRDIntegrator(dt=a.lam), col, None, md_steps=1, rule=a.rule)
    sim.operations.integrator = integ
    sim.run(1000, progress=False)  # equilibrate
    frames = []
    t0 = time.perf_counter()
    for _ in range(a.steps // a.every):
        sim.run(a.every, progress=False)
        frames.append(col.positions.copy())
    wall = time.perf_counter() - t0
    traj = np.array(frames)  # (frames, 1, 3), unwrapped
    dt_frame = a.every * a.lam
    d, err = diffusion(traj, dt_frame, t_min=10.0, t_max=50.0, blocks=10)
    eta = theory.transport(5.0, a.lam).eta
    c_stokes = 6.0 if a.rule == "no-slip" else 4.0
    d_se = 1.0 / (c_stokes * math.pi * eta * a.radius)
    d_inf = yeh_hummer(d, 1.0, eta, a.L)
    print(json.dumps({"rule": a.rule, "L": a.L, "radius": a.radius, "steps": a.steps,
                      "D_pbc": d, "D_pbc_err": err, "D_inf": d_inf, "D_stokes_einstein": d_se,
                      "ratio": d_inf / d_se, "ratio_err": err / d_se, "eta_theory": eta,
                      "bounces": integ.bounces, "pushed": integ.pushed, "wall_s": wall}))


if __name__ == "__main__":
    main()
