"""The argument parser of every command."""

from __future__ import annotations

import argparse

DESCRIPTION = "nanorheo: multiscale simulation of nanoparticle suspension rheology"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="nanorheo", description=DESCRIPTION)
    p.add_argument("--version", action="store_true", help="print the version and exit")
    sub = p.add_subparsers(dest="command")

    r = sub.add_parser("run", help="run a simulation from a TOML file (or the built-in default)")
    r.add_argument("config", nargs="?", help="TOML input; omitted: the built-in default")
    r.add_argument("--out", default=None, help="output directory (default: runs/<config name>)")
    r.add_argument("--threads", type=int, default=None, help="numba threads")
    r.add_argument("--quiet", action="store_true", help="no progress bar, summary only")
    r.add_argument("--checkpoint-every", type=int, default=None, metavar="N",
                   help="write a checkpoint every N steps (overrides run.checkpoint_every)")
    r.add_argument("--fresh", action="store_true",
                   help="ignore an existing checkpoint in --out and start again")
    r.add_argument("--print-config", action="store_true",
                   help="print the full validated input as TOML and exit")
    r.add_argument("--max-steps", type=int, default=None, metavar="N",
                   help="stop after N steps (a quick look; status 'partial', the same command "
                        "again continues)")

    t = sub.add_parser("theory", help="transport theory")
    tsub = t.add_subparsers(dest="solver", required=True)
    ts = tsub.add_parser("srd", help="SRD transport coefficients (3D, random grid shift)")
    ts.add_argument("--M", type=float, default=5.0, help="mean particles per cell")
    ts.add_argument("--alpha", type=float, default=90.0, help="rotation angle [degrees]")
    ts.add_argument("--dt", type=float, default=0.1, help="collision time step [tau]")
    ts.add_argument("--rule", choices=["srd", "random-axis", "lammps"], default="srd",
                    help="srd/random-axis: angle alpha about a random axis; lammps: fix srd")
    ts.add_argument("--kT", type=float, default=1.0)
    ts.add_argument("--mass", type=float, default=1.0)
    ts.add_argument("--a0", type=float, default=1.0)
    ts.add_argument("--angular-momentum", action="store_true",
                    help="the angular-momentum-conserving collision SRD+a (Monte Carlo averages)")
    ts.add_argument("--json", action="store_true")

    b = sub.add_parser("bench", help="throughput benchmarks (JSON), LAMMPS side by side")
    bsub = b.add_subparsers(dest="solver", required=True)
    bs = bsub.add_parser("srd", help="pure SRD fluid in a cubic box")
    bs.add_argument("--cells", type=int, default=40, help="cells per box edge")
    bs.add_argument("--density", type=float, default=5.0, help="particles per cell M")
    bs.add_argument("--steps", type=int, default=200)
    bs.add_argument("--lam", type=float, default=0.1, help="mean free path / a0")
    bs.add_argument("--threads", type=int, default=None)
    bs.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    bs.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS run")
    bs.add_argument("--json", action="store_true")
    bc = bsub.add_parser("srd-colloid", help="343 colloids in SRD (the report's metric)")
    bc.add_argument("--srd-steps", type=int, default=20)
    bc.add_argument("--threads", type=int, default=None)
    bc.add_argument("--repeats", type=int, default=3)
    bc.add_argument("--no-lammps", action="store_true")
    bc.add_argument("--no-virtual", action="store_true",
                    help="no virtual particles in colloid-cut cells (as LAMMPS fix srd)")
    bc.add_argument("--json", action="store_true")

    bm = bsub.add_parser("md", help="explicit-solvent MD: LJ melt or nanoparticles in solvent")
    bm.add_argument("--problem", default="lj", help="lj (32 000-atom melt) or colloid (32 "
                    "nanoparticles a = 5 in ~35 000 solvent atoms)")
    bm.add_argument("--cells", type=int, default=20, help="lj: fcc cells per edge (4 n^3 atoms)")
    bm.add_argument("--steps", type=int, default=200, help="steps per timed run")
    bm.add_argument("--threads", type=int, default=None)
    bm.add_argument("--repeats", type=int, default=3, help="timed repeats (median reported)")
    bm.add_argument("--no-lammps", action="store_true", help="skip the LAMMPS runs")
    bm.add_argument("--json", action="store_true")

    bf = bsub.add_parser("fem", help="FEM drag cell c = 0.125: unknowns, memory, time")
    bf.add_argument("--levels", type=int, default=3, help="uniform refinement levels")
    bf.add_argument("--maxh", type=float, default=0.2, help="mesh size of level 0")
    bf.add_argument("--threads", default="1,2", help="comma-separated thread counts")
    bf.add_argument("--methods", default="coupled,projection",
                    help="comma-separated: coupled, projection")
    bf.add_argument("--velocity-solver", dest="velocity_solver", default="amg",
                    choices=["amg", "cholesky"])
    bf.add_argument("--json", action="store_true")

    d = sub.add_parser("design", help="map a real suspension onto solver parameters")
    dsub = d.add_subparsers(dest="solver", required=True)
    ds = dsub.add_parser("srd", help="SRD parameters by the report's rules (a0 = R/2, ...)")
    ds.add_argument("config", nargs="?", help="TOML file with a [suspension] table")
    ds.add_argument("--radius", help="colloid radius, e.g. 195nm")
    ds.add_argument("--diameter", help="colloid diameter, e.g. 390nm")
    ds.add_argument("--solvent", help="tabulated solvent (water)")
    ds.add_argument("--temperature", help="e.g. 298K")
    ds.add_argument("--phi", type=float, help="volume fraction")
    ds.add_argument("--zeta", help="surface (zeta) potential, e.g. 33mV")
    ds.add_argument("--debye-length", dest="debye_length", help="e.g. 4.4nm")
    ds.add_argument("--hamaker", help="Hamaker constant, e.g. 1e-20J")
    ds.add_argument("--solvent-viscosity", dest="solvent_viscosity", help="e.g. 0.89mPa*s")
    ds.add_argument("--solvent-density", dest="solvent_density", help="e.g. 997kg/m^3")
    ds.add_argument("--shear-rate", dest="shear_rates", type=float, nargs="+",
                    help="shear rates [1/s]")
    ds.add_argument("--M", type=float, default=5.0, help="SRD particles per cell (3..6)")
    ds.add_argument("--lambda", dest="mean_free_path", type=float, default=0.6,
                    help="mean free path / a0 (report: 0.6)")
    ds.add_argument("--rule", choices=["srd", "random-axis", "lammps"], default="srd")
    ds.add_argument("--slip", action="store_true", help="match slip Stokes-Einstein (4 pi)")
    ds.add_argument("--resolution", type=float, default=2.0,
                    help="colloid radius in cells, R/a0 (report: 2; 3 gives eta(phi) the "
                         "Krieger–Dougherty form at 11x the work per physical time)")
    ds.add_argument("--json", action="store_true")

    st = sub.add_parser("study", help="studies over a parameter (tables, plots, JSON)")
    stsub = st.add_subparsers(dest="study", required=True)
    for name, what, steps in (("viscosity-phi", "relative viscosity eta/eta_s", 120000),
                              ("diffusion-phi", "colloid self-diffusion D/D0", 50000)):
        sp = stsub.add_parser(name, help=f"{what} versus volume fraction")
        sp.add_argument("config", nargs="?",
                        help="base TOML (box, colloids, run); default: the built-in default")
        sp.add_argument("--phi", default="0.05,0.1,0.15,0.2,0.25,0.3" +
                        (",0.35" if name == "viscosity-phi" else ""),
                        help="comma-separated volume fractions")
        sp.add_argument("--steps", type=int, default=steps,
                        help="production steps per volume fraction")
        sp.add_argument("--out", default=None, help=f"output directory (default: runs/{name})")
        sp.add_argument("--threads", type=int, default=None)
        if name == "diffusion-phi":
            sp.add_argument("--window", default="10,50",
                            help="MSD fit window t_min,t_max [tau] (default 10,50: short "
                                 "time; several R^2/D0, e.g. 400,1200: long time)")
            sp.add_argument("--blocks", type=int, default=10, help="MSD blocks per run")
            sp.add_argument("--steps-dilute", dest="steps_dilute", type=int, default=None,
                            help="steps of the one-colloid D0 run (default 4 x --steps)")
            sp.add_argument("--refit", default=None, metavar="DIR",
                            help="no new run: fit the trajectories saved in DIR by an earlier "
                                 "run over --window (written to DIR/window_<t_min>-<t_max>)")

    vr = stsub.add_parser("viscosity-rate", help="relative viscosity eta/eta_s versus shear "
                                                 "rate (Lees-Edwards, Peclet number)")
    vr.add_argument("config", nargs="?",
                    help="base TOML (box, colloids, run); default: the built-in default")
    vr.add_argument("--phi", type=float, default=0.3, help="volume fraction")
    vr.add_argument("--rates", default="0.00225,0.0045,0.009,0.018",
                    help="comma-separated imposed shear rates [1/tau]")
    vr.add_argument("--steps", default="60000",
                    help="production steps: one number, or comma-separated, one per rate (the "
                         "error of eta grows as 1/rate; equal errors take steps ~ 1/rate^2)")
    vr.add_argument("--out", default=None, help="output directory (default: "
                                                "runs/viscosity-rate)")
    vr.add_argument("--threads", type=int, default=None)

    da = stsub.add_parser("drag-array", help="FEM drag K on a simple cubic array versus c "
                                             "(Zick & Homsy), and its mesh convergence")
    da.add_argument("--c", default=",".join(str(c) for c in (0.01, 0.027, 0.064, 0.125, 0.216,
                                                             0.343, 0.45)),
                    help="comma-separated volume fractions")
    da.add_argument("--maxh", type=float, default=0.07, help="mesh size (cell edges)")
    da.add_argument("--method", choices=["coupled", "projection"], default="coupled")
    da.add_argument("--convergence-levels", dest="levels", type=int, default=0,
                    help="also the refinement study at c = 0.27 with this many levels (>= 3)")
    da.add_argument("--convergence-cell", dest="conv_cell", choices=["periodic", "octant"],
                    default="periodic",
                    help="refinement study on the whole cell or its symmetry-plane octant")
    da.add_argument("--element", choices=["taylor-hood", "mini"], default="taylor-hood",
                    help="velocity/pressure pair: Taylor-Hood P2/P1 or MINI P1+bubble/P1")
    da.add_argument("--out", default=None, help="output directory (default: runs/drag-array)")
    da.add_argument("--threads", type=int, default=None)
    sd = stsub.add_parser("sphere-drag", help="FEM drag on an isolated sphere, Re = 1 ... 100 "
                                              "(steady Navier-Stokes), against correlations")
    sd.add_argument("--re", default="1,10,100", help="comma-separated Reynolds numbers (<= 200)")
    sd.add_argument("--half-width", dest="half_width", type=float, default=32.0,
                    help="box half-width in sphere diameters")
    sd.add_argument("--sphere-maxh", dest="sphere_maxh", type=float, default=0.1,
                    help="mesh size on the sphere (diameters)")
    sd.add_argument("--wake-maxh", dest="wake_maxh", type=float, default=0.4,
                    help="mesh size in the near wake (diameters)")
    sd.add_argument("--out", default=None, help="output directory (default: runs/sphere-drag)")
    sd.add_argument("--threads", type=int, default=None)
    ps = stsub.add_parser("pair-shear", help="FEM two free spheres passing in shear flow, "
                                             "re-meshed each step (Stokes reversibility)")
    ps.add_argument("--offset", type=float, default=2.0,
                    help="initial gradient-direction offset (sphere radii)")
    ps.add_argument("--separation", type=float, default=6.0,
                    help="initial and final flow-direction separation (sphere radii)")
    ps.add_argument("--dt", type=float, default=0.5, help="time step (1 / shear rate)")
    ps.add_argument("--out", default=None, help="output directory (default: runs/pair-shear)")
    ps.add_argument("--threads", type=int, default=None)
    po = stsub.add_parser("poiseuille", help="FEM plane Poiseuille flow: exactness and "
                                             "time-step independence")
    po.add_argument("--maxh", type=float, default=0.3)
    po.add_argument("--threads", type=int, default=None)

    vk = stsub.add_parser("viscosity-k", help="eta(k) of an SRD fluid at rest (transverse "
                                              "current autocorrelation), against theory")
    vk.add_argument("--cells", type=int, default=32, help="cubic box edge [a0]")
    vk.add_argument("--density", type=float, default=5.0, help="M, particles per cell")
    vk.add_argument("--lam", type=float, default=0.1, help="mean free path [a0]")
    vk.add_argument("--steps", type=int, default=40000, help="recorded steps (one per step)")
    vk.add_argument("--angular-momentum", dest="angular_momentum", action="store_true",
                    help="SRD+a collision (thermostat mbs unless --thermostat)")
    vk.add_argument("--thermostat", default=None, choices=["none", "mbs", "rescale"])
    vk.add_argument("--n-max", dest="n_max", type=int, default=8,
                    help="wavevectors k = 2 pi n / L, n = 1..n_max")
    vk.add_argument("--seed", type=int, default=1)
    vk.add_argument("--threads", type=int, default=None)
    vk.add_argument("--json", action="store_true")

    sq = stsub.add_parser("pair-squeeze", help="two colloids driven together and apart in SRD: "
                                               "force versus gap against Stokes' resistance")
    sq.add_argument("--steps", type=int, default=200000, help="SRD steps")
    sq.add_argument("--speed", type=float, default=0.05, help="each colloid's speed [a0/tau]")
    sq.add_argument("--radius", type=float, default=2.0, help="colloid radius [a0]")
    sq.add_argument("--cells", type=int, default=16, help="box L [a0]; the box is 1.5L x L x L")
    sq.add_argument("--gaps", default="0.1,5", help="turning gaps min,max [a0]")
    sq.add_argument("--virtual-density-ratio", dest="virtual_density_ratio", type=float,
                    default=None, help="virtual particles / M in cut cells (default 3)")
    sq.add_argument("--seed", type=int, default=1)
    sq.add_argument("--threads", type=int, default=None)
    sq.add_argument("--json", action="store_true")

    for name, what, phi in (("md-structure", "g_nn(r), g_ns(r): explicit against implicit "
                             "solvent (report Fig. 11)", "0.12,0.25,0.39"),
                            ("md-diffusion", "nanoparticle D(phi_v)/D0 per Hamaker pair "
                             "(report Fig. 12)", "0.05,0.12,0.25,0.39")):
        mp = stsub.add_parser(name, help=f"explicit-solvent MD: {what}")
        mp.add_argument("config", nargs="?", help="base [md] TOML (default: a = 2.5 sigma, the "
                        "report's cutoffs, studies.md.STUDY_BASE)")
        mp.add_argument("--phi", default=phi, help="comma-separated volume fractions")
        mp.add_argument("--steps", type=int, default=None,
                        help="production steps per point (default: the base's)")
        mp.add_argument("--edge", default=None,
                        help="box edge each point fills [sigma] (default 28); md-diffusion: "
                             "one per pair, comma-separated")
        if name == "md-diffusion":
            mp.add_argument("--pairs", default="hard-sphere-like,same-density",
                            help="Hamaker pairs: hard-sphere-like (1, 72), same-density "
                                 "(12.9, 258), gel (4 pi^2, 450)")
        mp.add_argument("--out", default=None, help=f"output directory (default: runs/{name})")
        mp.add_argument("--threads", type=int, default=None)

    v = sub.add_parser("validate", help="physics validation suites")
    vsub = v.add_subparsers(dest="solver", required=True)
    vs = vsub.add_parser("srd", help="SRD: conservation, Maxwell-Boltzmann, viscosity, ...")
    vs.add_argument("--threads", type=int, default=None)
    vs.add_argument("--only", default=None, help="comma-separated check names")
    vs.add_argument("--json", action="store_true")
    vf = vsub.add_parser("fem", help="FEM: Poiseuille, Zick & Homsy drag, projection, torque")
    vf.add_argument("--threads", type=int, default=None)
    vf.add_argument("--only", default=None, help="comma-separated check names")
    vf.add_argument("--json", action="store_true")
    vm = vsub.add_parser("md", help="explicit-solvent MD: NVE drift, thermostats, NPT density")
    vm.add_argument("--threads", type=int, default=None)
    vm.add_argument("--only", default=None, help="comma-separated check names")
    vm.add_argument("--json", action="store_true")
    vc = vsub.add_parser("srd-colloid", help="SRD-colloid: conservation, diffusion, drag, ...")
    vc.add_argument("--threads", type=int, default=None)
    vc.add_argument("--only", default=None, help="comma-separated check names")
    vc.add_argument("--long", action="store_true",
                    help="also the volume-fraction studies (D(phi), eta(phi); hours)")
    vc.add_argument("--json", action="store_true")
    return p
