"""Human-readable reports of designs."""

from __future__ import annotations

from nanorheo.design.srd import SRDDesign


def _g(x) -> str:
    return "-" if x is None else f"{x:.3g}"


def srd_text(d: SRDDesign) -> str:
    """The SRD design as a short text report: parameters, numbers, time scales, warnings."""
    s = d.suspension
    r = d.reduced()
    lines = [
        f"Suspension: R = {s.radius * 1e9:.4g} nm, T = {s.temperature:.4g} K, "
        f"eta_s = {s.solvent_viscosity:.4g} Pa s, rho = {s.solvent_density:.5g} kg/m^3, "
        f"phi = {s.phi:.3g}",
        f"Colloid diffusion D = kT/({'6' if d.no_slip else '4'} pi eta R) = "
        f"{d.D_colloid:.4g} m^2/s",
        "",
        f"SRD parameters (a0 = R/{s.radius / d.a0:.3g}, lambda = {d.mean_free_path:g} a0, "
        "matched D and density; the report's rules: a0 = R/2, lambda = 0.6 a0)",
        f"  a0 = {d.a0 * 1e9:.4g} nm   M = {d.M:g}   rule = {d.rule}, alpha = {d.alpha:g} deg",
        f"  m_f = {d.m_f:.4g} kg   dt = {d.dt:.4g} s = {d.dt_over_R2_D:.5f} R^2/D "
        f"(report: 0.003125 R^2/D)",
        f"  kT_model = {d.kT_model:.4g} J = {d.kT_model / s.kT:.4g} kT   tau = {d.tau:.4g} s",
        f"  model solvent viscosity = {d.eta_model:.4g} Pa s "
        f"(reduced {d.transport.eta:.4g} m/(a0 tau)); real {s.solvent_viscosity:.4g} Pa s",
        "",
        "Reduced units (a0 = m_f = kT_model = 1):",
        f"  colloid radius = {r['colloid_radius']:g}, dt = {r['dt']:.4g}, "
        f"lambda = {d.mean_free_path:g}, M = {d.M:g}",
    ]
    if r["shear_rates"]:
        lines.append("  shear rates = " + ", ".join(f"{g:.4g}" for g in r["shear_rates"])
                     + " / tau")
    for key, q in d.interactions.items():
        lines.append(f"  {key:18s} {q['reduced']:.5g} {q['reduced_units']}   "
                     f"(SI {q['si']:.4g} {q['si_units']})")
    lines += ["", "Dimensionless numbers (at the largest shear rate)   real      model"]
    for name, v in d.numbers.items():
        lines.append(f"  {name:4s}{'':44s}{_g(v['real']):>8s}  {_g(v['model']):>8s}")
    lines += ["", "Time scales [s]"]
    for name, t in d.timescales.items():
        lines.append(f"  {name:16s} {_g(t)}")
    lines.append("")
    if d.warnings:
        lines += [f"warning: {w}" for w in d.warnings]
    else:
        lines.append("all design rules satisfied")
    return "\n".join(lines)
