"""``nanorheo bench fem``: the c = 0.125 simple cubic cell at several uniform refinement
levels — unknowns, peak memory, wall time, drag error — fully coupled Stokes versus the
projection scheme run to steady state, at each thread count (the report's Fig. 4 question).

Each (level, method, threads) case runs in its own process so its peak memory (max RSS) and
thread pool are its own.
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import time

from nanorheo.core.errors import require
from nanorheo.fem import reference as ref
from nanorheo.fem.mesh import simple_cubic_cell
from nanorheo.studies import drag_array

C = 0.125


def one_case(level: int, method: str, threads: int, maxh: float, velocity_solver: str,
             dt: float) -> dict:
    """Mesh, solve and measure one case in this process."""
    t0 = time.perf_counter()
    domain = simple_cubic_cell(C, maxh=maxh, refinements=level)
    t_mesh = time.perf_counter() - t0
    flow = drag_array.solve_array(domain, method, dt=dt, threads=threads,
                                  velocity_solver=velocity_solver)
    t_solve = time.perf_counter() - t0 - t_mesh
    K = drag_array.drag_coefficient(flow)
    K_ref = ref.ZICK_HOMSY_SC[C]
    return {"level": level, "h": domain.h, "method": method, "threads": threads,
            "velocity_solver": velocity_solver, "unknowns": flow.unknowns, "K": K,
            "relative_error": K / K_ref - 1, "mesh_s": t_mesh, "solve_s": t_solve,
            "wall_s": t_mesh + t_solve,
            "iterations": flow.info.get("iterations", flow.info.get("steps")),
            "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}


def fem(levels: int = 3, maxh: float = 0.2, threads=(1, 2), methods=("coupled", "projection"),
        velocity_solver: str = "amg", dt: float = 0.1, echo=None) -> dict:
    """Run every case in a child process; summarize time-per-unknown growth and the first
    level whose drag is within 1 % of Zick & Homsy."""
    require(1 <= levels <= 5, "levels", levels, "must lie in 1..5")
    cases = []
    for method in methods:
        for nt in threads:
            for level in range(levels):
                args = [sys.executable, "-m", "nanorheo.bench.fem", str(level), method,
                        str(nt), str(maxh), velocity_solver, str(dt)]
                done = subprocess.run(args, capture_output=True, text=True,
                                      env={**os.environ, "OMP_NUM_THREADS": str(nt)})
                if done.returncode != 0:
                    raise RuntimeError(f"bench fem case {' '.join(args[3:])} failed with exit "
                                       f"code {done.returncode}: {done.stderr.strip()[-500:]}")
                cases.append(json.loads(done.stdout.strip().splitlines()[-1]))
                if echo is not None:
                    c = cases[-1]
                    echo(f"{method:10s} {nt} thread(s) level {level}: {c['unknowns']:>8d} "
                         f"unknowns, K {c['K']:.5f} ({c['relative_error']:+.2%}), "
                         f"{c['wall_s']:.1f} s, {c['peak_rss_mib']:.0f} MiB")
    summary = []
    for method in methods:
        for nt in threads:
            rows = [c for c in cases if c["method"] == method and c["threads"] == nt]
            growth = []
            for a, b in zip(rows, rows[1:], strict=False):
                if a["unknowns"] >= 1e5 or b["unknowns"] >= 1e5:
                    ratio = (b["solve_s"] / b["unknowns"]) / (a["solve_s"] / a["unknowns"])
                    growth.append(ratio ** (1 / math.log2(b["unknowns"] / a["unknowns"])))
            within = [c for c in rows if abs(c["relative_error"]) < 0.01]
            summary.append({"method": method, "threads": nt,
                            "time_per_unknown_growth_per_doubling": growth,
                            "first_within_1pct": within[0] if within else None})
    return {"c": C, "K_ref": ref.ZICK_HOMSY_SC[C], "cases": cases, "summary": summary}


if __name__ == "__main__":
    lv, meth, nt, mh, vs, step = sys.argv[1:7]
    print(json.dumps(one_case(int(lv), meth, int(nt), float(mh), vs, float(step))))
