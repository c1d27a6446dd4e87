"""``nanorheo validate md``: the explicit-solvent MD engine on LJ liquids — energy drift of NVE
over 1e5 steps, thermostats holding T, the NPT density at the report's solvent state point
against LAMMPS ``fix npt``, the Green–Kubo viscosity at the triple point."""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from nanorheo.analysis.blocks import block_mean
from nanorheo.validate.checks import Check, run_checks

#: LAMMPS ``fix npt`` at T = 1, P = 0.1 for ``lj/cut 3.0`` without tail corrections (quoted by
#: issue 23): density [1/sigma^3] ± error and U/N [epsilon]
LAMMPS_NPT_DENSITY = (0.657, 0.001)
LAMMPS_NPT_ENERGY = -4.39


def _simulation(method, cells: int, density: float, kT: float, r_cut: float = 2.5,
                mode: str = "shift", seed: int = 1, threads: int | None = None,
                tail: bool = False):
    from nanorheo import Simulation, force, md, nlist
    from nanorheo.md.build import lj_liquid

    state = lj_liquid(density, (cells, cells, cells), kT, seed=seed)
    lj = force.LJ(nlist.Multi(buffer=0.3), default_r_cut=r_cut, mode=mode, tail=tail)
    lj.params[("lj", "lj")] = dict(epsilon=1.0, sigma=1.0)
    integ = md.Integrator(0.005, methods=[method], forces=[lj], virial_tensor=True)
    sim = Simulation(state, seed=seed, threads=threads)
    sim.operations.integrator = integ
    return sim, integ


def _series(sim, integ, blocks: int, steps: int) -> list[dict]:
    from nanorheo.md.thermo import thermo

    out = []
    for _ in range(blocks):
        sim.run(steps, progress=False)
        out.append(thermo(sim.state, integ))
    return out


#: the report's solvent cutoff [sigma]
REPORT_SOLVENT_CUT = 3.0


def nve_drift(threads=None, steps: int = 100_000, r_cut: float = REPORT_SOLVENT_CUT) -> Check:
    """NVE of an LJ liquid (864 atoms, ``r_cut`` shifted (the report's 3.0), melted at
    kT ~ 0.7, dt 0.005): the drift of the conserved energy over ``steps`` (slope of a linear
    fit x the run time)."""
    from nanorheo import md

    sim, integ = _simulation(md.methods.NVE(), 6, 0.8442, 1.44, r_cut=r_cut, threads=threads)
    sim.run(2000, progress=False)
    every = 500
    series = _series(sim, integ, steps // every, every)
    n = sim.state.N
    e = np.array([s["conserved"] for s in series]) / n
    t = np.arange(1, len(e) + 1) * every * 0.005
    drift = float(np.polyfit(t, e, 1)[0] * (t[-1] - t[0]))
    return Check("nve-drift-lj", abs(drift) < 1e-4,
                 f"drift {drift:+.2e} eps/particle over {steps} steps, rc {r_cut} (fluctuation "
                 f"{e.std():.1e}, T {np.mean([s['temperature'] for s in series]):.3f})",
                 "|drift| < 1e-4 eps per particle", {"drift": drift, "spread": float(e.std())})


def thermostat(kind: str, threads=None, steps: int = 40_000) -> Check:
    """A thermostat holds an LJ liquid (864 atoms, rc 2.5) at kT = 0.722 from the lattice at
    1.44: the mean temperature of the last 3/4 of ``steps`` within 1 %, its 2 sigma too
    (Nosé–Hoover tau 0.5; Langevin as fix langevin with damp 2, the method of the report's
    damp 100 on a faster clock)."""
    from nanorheo import md

    method = (md.methods.NoseHoover(kT=0.722, tau=0.5) if kind == "nose-hoover"
              else md.methods.Langevin(kT=0.722, damp=2.0))
    sim, _ = _simulation(method, 6, 0.8442, 1.44, threads=threads)
    sim.run(steps // 4, progress=False)
    temps = []
    for _ in range(20):
        block = []
        for _ in range(15):
            sim.run(steps * 3 // 4 // 300, progress=False)
            block.append(sim.state.temperature())
        temps.append(np.mean(block))
    mean, err = block_mean(temps)
    dev = mean / 0.722 - 1.0
    return Check(f"nvt-{kind}", abs(dev) < 0.01 and 2 * err / 0.722 < 0.01,
                 f"kT {mean:.4f} ± {err:.4f} ({100 * dev:+.2f} %)",
                 "0.722 within 1 % (and 2 sigma < 1 %)", {"mean": mean, "error": err})


def npt_density(threads=None, equilibrate: int = 20_000, sample: int = 40_000) -> Check:
    """NPT (MTK, tau 0.5, tau_p 2.5) of 2 048 LJ atoms at kT = 1, P = 0.1, ``lj/cut 3.0``
    unshifted without tail corrections (the report's solvent as LAMMPS runs it): density and
    U/N against LAMMPS ``fix npt`` on the same system."""
    from nanorheo import md

    method = md.methods.NPT(kT=1.0, pressure=0.1, tau=0.5, tau_p=2.5)
    sim, integ = _simulation(method, 8, 0.7, 1.0, r_cut=3.0, mode="none", threads=threads)
    sim.run(equilibrate, progress=False)
    n = sim.state.N
    rho, energy = [], []
    for _ in range(20):
        block_rho, block_u = [], []
        for s in _series(sim, integ, 20, sample // 400):
            block_rho.append(n / sim.state.box.volume)
            block_u.append(s["potential_energy"] / n)
        rho.append(np.mean(block_rho))
        energy.append(np.mean(block_u))
    (r, dr), (u, du) = block_mean(rho), block_mean(energy)
    ref, ref_err = LAMMPS_NPT_DENSITY
    z = abs(r - ref) / math.hypot(dr, ref_err)
    return Check("npt-density-lj", z < 3.0 and abs(u - LAMMPS_NPT_ENERGY) < 0.02,
                 f"rho {r:.4f} ± {dr:.4f} ({z:.1f} sigma), U/N {u:.3f} ± {du:.3f}",
                 f"LAMMPS fix npt rho {ref} ± {ref_err} within 3 sigma, U/N "
                 f"{LAMMPS_NPT_ENERGY} within 0.02",
                 {"density": r, "density_error": dr, "energy": u, "energy_error": du})


#: the LJ shear viscosity at the triple point rho = 0.8442, kT = 0.722 [m/(sigma tau)]
#: (Ferrario et al. 1991; Meier, Laesecke & Kabelac 2004 give 3.26)
TRIPLE_POINT_VISCOSITY = 3.24


def _green_kubo_eta(density: float, kT: float, r_cut: float, threads, blocks: int,
                    block_steps: int) -> tuple[float, float, float, int]:
    """(eta, its error, the mean kT, atoms) by Green–Kubo of 864 LJ atoms at ``density``
    (rc ``r_cut`` shifted, NVE after Nosé–Hoover equilibration at ``kT``): the stress every
    5 steps, the integral to 2 tau, ``blocks`` independent correlators for the error."""
    from nanorheo import md
    from nanorheo.md.thermo import StressCorrelation

    sim, integ = _simulation(md.methods.NoseHoover(kT=kT, tau=0.5), 6, density, 2.0 * kT,
                             r_cut=r_cut, threads=threads)
    sim.run(10_000, progress=False)
    n = sim.state.N
    nve = md.methods.NVE()
    integ.methods = [nve]
    integ.select(sim.state)
    gk = StressCorrelation(integ, 5, block_steps)
    sim.operations.computes.append(gk)
    kT = []
    for _ in range(blocks):
        sim.run(block_steps, progress=False)
        kT.append(sim.state.temperature())
    eta, err = gk.viscosity(sim.state.box.volume, float(np.mean(kT)), 2.0)
    return eta, err, float(np.mean(kT)), n


def green_kubo(threads=None, blocks: int = 10, block_steps: int = 50_000,
               r_cut: float = 2.5) -> Check:
    """Green–Kubo viscosity of the LJ liquid at the triple point (:func:`_green_kubo_eta`)
    against Ferrario et al. within 5 %."""
    eta, err, kT, n = _green_kubo_eta(0.8442, 0.722, r_cut, threads, blocks, block_steps)
    dev = eta / TRIPLE_POINT_VISCOSITY - 1.0
    return Check("green-kubo-triple-point", abs(dev) < 0.05,
                 f"eta {eta:.3f} ± {err:.3f} ({100 * dev:+.1f} %) at kT {kT:.3f}, "
                 f"rc {r_cut}, {n} atoms", f"{TRIPLE_POINT_VISCOSITY} within 5 % (full LJ)",
                 {"eta": eta, "error": err, "kT": kT})


#: LAMMPS SLLOD viscosity of the report's solvent (T = 1, rho = 0.657, lj/cut 3.0) at
#: gamma_dot = 0.05 / tau (quoted by issue 23) and the report's eta_s [m/(sigma tau)]
LAMMPS_SOLVENT_VISCOSITY = (1.12, 0.03)
REPORT_SOLVENT_VISCOSITY = (1.01, 0.02)


def green_kubo_solvent(threads=None, blocks: int = 10, block_steps: int = 50_000) -> Check:
    """Green–Kubo viscosity of the report's solvent (kT = 1 at the NPT density at P = 0.1,
    rc 3 shifted) against LAMMPS' Green–Kubo on the same system (run side by side when LAMMPS
    is installed: :func:`nanorheo.backends.lammps.md.green_kubo`) within 3 combined standard
    errors; LAMMPS' SLLOD value at 0.05 / tau and the report's eta_s beside it."""
    from nanorheo.backends.lammps import lammps_available

    rho = LAMMPS_NPT_DENSITY[0]
    eta, err, kT, n = _green_kubo_eta(rho, 1.0, REPORT_SOLVENT_CUT, threads, blocks,
                                      block_steps)
    sllod, sllod_err = LAMMPS_SOLVENT_VISCOSITY
    z_sllod = (eta - sllod) / math.hypot(err, sllod_err)
    z_report = (eta - REPORT_SOLVENT_VISCOSITY[0]) / math.hypot(err, REPORT_SOLVENT_VISCOSITY[1])
    beside = (f"{z_sllod:+.1f} sigma from LAMMPS SLLOD {sllod} ± {sllod_err}, {z_report:+.1f} "
              f"sigma from the report's {REPORT_SOLVENT_VISCOSITY[0]}")
    values = {"eta": eta, "error": err, "z_sllod": z_sllod, "z_report": z_report}
    if not lammps_available():
        return Check("green-kubo-report-solvent", abs(z_sllod) < 3.0,
                     f"eta {eta:.3f} ± {err:.3f} at rho {rho}, kT {kT:.3f}, rc 3, {n} atoms: "
                     f"{beside} (LAMMPS not installed: no Green–Kubo beside)",
                     f"LAMMPS SLLOD {sllod} ± {sllod_err} within 3 sigma", values)
    from nanorheo.backends.lammps import md as reference

    etas = reference.green_kubo(rho, 1.0, REPORT_SOLVENT_CUT, blocks=blocks,
                                block_steps=block_steps)
    ref, ref_err = block_mean(etas)
    z = (eta - ref) / math.hypot(err, ref_err)
    values.update({"lammps_green_kubo": ref, "lammps_green_kubo_error": ref_err, "z": z})
    return Check("green-kubo-report-solvent", abs(z) < 3.0,
                 f"eta {eta:.3f} ± {err:.3f} at rho {rho}, kT {kT:.3f}, rc 3, {n} atoms; LAMMPS "
                 f"Green–Kubo on the same system {ref:.3f} ± {ref_err:.3f} ({z:+.1f} sigma); "
                 f"{beside}", "LAMMPS Green–Kubo within 3 sigma", values)


#: liquid state points (kT, rho) of the equation-of-state check, each with P >= 1
EOS_POINTS = ((1.2, 0.85), (1.5, 0.8), (2.0, 0.7))
#: the cutoff of the equation-of-state runs [sigma] (unshifted, with tail corrections)
EOS_CUT = 4.0


def equation_of_state(threads=None, blocks: int = 20, block_steps: int = 1000) -> Check:
    """U/N and P of 864 LJ atoms (rc 4 unshifted + tail corrections, Nosé–Hoover) at
    :data:`EOS_POINTS` against the Thol et al. 2016 equation of state (teqp) within 0.02 eps and
    0.02 eps/sigma^3; Johnson et al. 1993 beside it."""
    import teqp

    from nanorheo import md
    from nanorheo.md.thermo import thermo

    eos = {k: teqp.make_model({"kind": k, "model": {}})
           for k in ("LJ126_TholJPCRD2016", "LJ126_Johnson1993")}
    z = np.array([1.0])
    rows, ok = [], True
    for kT, rho in EOS_POINTS:
        sim, integ = _simulation(md.methods.NoseHoover(kT=kT, tau=0.5), 6, rho, kT,
                                 r_cut=EOS_CUT, mode="none", threads=threads, tail=True)
        sim.run(5000, progress=False)
        u, p = [], []
        for _ in range(blocks):
            bu, bp = [], []
            for _ in range(block_steps // 50):
                sim.run(50, progress=False)
                t = thermo(sim.state, integ)
                bu.append(t["potential_energy"] / sim.state.N)
                bp.append(t["pressure"])
            u.append(np.mean(bu))
            p.append(np.mean(bp))
        (um, ue), (pm, pe) = block_mean(u), block_mean(p)
        ref = {k: (kT * float(m.get_Ar10(kT, rho, z)),
                   rho * kT * (1.0 + float(m.get_Ar01(kT, rho, z)))) for k, m in eos.items()}
        tu, tp = ref["LJ126_TholJPCRD2016"]
        ok &= abs(um - tu) < 0.02 and abs(pm - tp) < 0.02
        rows.append({"kT": kT, "rho": rho, "U": um, "U_err": ue, "P": pm, "P_err": pe,
                     "U_thol": tu, "P_thol": tp, "U_johnson": ref["LJ126_Johnson1993"][0],
                     "P_johnson": ref["LJ126_Johnson1993"][1]})
    text = "; ".join(f"T {r['kT']} rho {r['rho']}: U {r['U']:.4f} ± {r['U_err']:.4f} "
                     f"(Thol {r['U_thol']:.4f}), P {r['P']:.4f} ± {r['P_err']:.4f} "
                     f"(Thol {r['P_thol']:.4f})" for r in rows)
    return Check("eos-lj", bool(ok), text, "U/N within 0.02 eps, P within 0.02 eps/sigma^3 of "
                 "Thol et al. 2016 at three points", {"points": rows})


def nve_drift_suspension(threads=None, steps: int = 100_000) -> Check:
    """NVE at dt 0.005 of 10 nanoparticles of a = 5 at phi_v 0.25 in ~8 700 solvent atoms
    (A_nn 1, A_ns 72; cutoffs 3, a + 4 and 12.5: the benchmark input's, as 5 a needs a box
    of > 52 sigma), after relax, NPT and 5 000 Nosé–Hoover steps: the conserved energy's drift
    per particle over ``steps`` (linear fit of log.csv-like samples)."""
    from nanorheo import md
    from nanorheo.io.config import parse
    from nanorheo.md.thermo import thermo
    from nanorheo.run import md as md_run

    config = parse({"seed": 5, "md": {
        "nanoparticles": {"count": 10, "radius": 5.0, "volume_fraction": 0.25,
                          "r_cut_nn": 12.5},
        "solvent": {"density": 0.66}, "method": {"kind": "nose-hoover"},
        "prepare": {"relax_steps": 1000, "npt_steps": 10_000}},
        "run": {"equilibration_steps": 5000, "production_steps": 10_000, "blocks": 2}})
    job = md_run.build(config, threads)
    job.advance(job.production.start)
    integ = job.integrator
    integ.methods = [md.methods.NVE()]
    integ.select(job.sim.state)
    every = 500
    e, temps = [], []
    for _ in range(steps // every):
        job.sim.run(every, progress=False)
        t = thermo(job.sim.state, integ)
        e.append(t["conserved"] / job.sim.state.N)
        temps.append(t["temperature"])
    e = np.array(e)
    time = np.arange(1, len(e) + 1) * every * config.dt
    drift = float(np.polyfit(time, e, 1)[0] * (time[-1] - time[0]))
    return Check("nve-drift-suspension", abs(drift) < 1e-4,
                 f"drift {drift:+.2e} eps/particle over {steps} steps ({job.sim.state.N} "
                 f"particles, T {np.mean(temps):.3f}, fluctuation {e.std():.1e})",
                 "|drift| < 1e-4 eps per particle", {"drift": drift, "spread": float(e.std())})


def checks(threads: int | None = None) -> dict[str, Callable]:
    return {
        "nve-drift-lj": lambda: nve_drift(threads),
        "nvt-nose-hoover": lambda: thermostat("nose-hoover", threads),
        "nvt-langevin": lambda: thermostat("langevin", threads),
        "npt-density-lj": lambda: npt_density(threads),
        "green-kubo-triple-point": lambda: green_kubo(threads),
        "green-kubo-report-solvent": lambda: green_kubo_solvent(threads),
        "eos-lj": lambda: equation_of_state(threads),
        "nve-drift-suspension": lambda: nve_drift_suspension(threads),
    }


def run_all(threads: int | None = None, only: list[str] | None = None,
            echo: Callable[[str], None] | None = print) -> list[Check]:
    table = checks(threads)
    return run_checks(table, list(table) if only is None else only, echo)
