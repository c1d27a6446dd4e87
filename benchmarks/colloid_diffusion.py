"""One colloid in an SRD fluid: diffusion coefficient from the MSD against Stokes–Einstein.

    python benchmarks/colloid_diffusion.py --rule no-slip --steps 200000 [--no-virtual]

Prints the result of :func:`nanorheo.studies.diffusion.one_colloid` as JSON.
"""

import argparse
import json

from nanorheo.studies.diffusion import one_colloid

if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--rule", default="no-slip", choices=["no-slip", "slip"])
    p.add_argument("--steps", type=int, default=200_000)
    p.add_argument("--L", type=int, default=16)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--no-virtual", action="store_true")
    a = p.parse_args()
    print(json.dumps(one_colloid(a.rule, a.steps, a.L, seed=a.seed, virtual=not a.no_virtual)))
