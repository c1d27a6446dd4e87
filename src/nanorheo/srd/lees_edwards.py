"""Lees–Edwards sheared periodic boundaries for the SRD fluid (flow x, gradient z).

The box holds the shear (:class:`nanorheo.core.box.Box` ``shear_rate``): the periodic image
above it (z + Lz) slides along x at U = gamma_dot Lz, at time t displaced by delta(t) = U t mod
Lx (Lees & Edwards, J. Phys. C 5, 1921 (1972)). A particle leaving through z = Lz re-enters at
z = 0 displaced by -delta with v_x - U; collision cells straddling that boundary take the
particles from the other side as images (x +- delta, v_x +- U), so the collisions are done in
the sheared frame (Kikuchi, Pooley, Ryder & Yeomans, J. Chem. Phys. 119, 6388 (2003)). The cell
thermostats act on velocities relative to the cell mean, i.e. on the peculiar velocities, as a
sheared fluid needs.

The steady flow is u_x(z) = gamma_dot (z - Lz/2) (total momentum zero); the shear stress is
measured from the momentum flux Pi_xz (kinetic + collisional), eta = -<Pi_xz> / gamma_dot
(:class:`nanorheo.analysis.viscosity.LeesEdwardsViscosity`). The viscous heat
eta gamma_dot^2 per volume is removed by :class:`ProfileThermostat` (``srd.thermostat =
"profile"``).
"""

from __future__ import annotations

from nanorheo.core.errors import require
from nanorheo.operation import Operation
from nanorheo.srd._kernels import SUM_CHUNKS, profile_rescale


class ProfileThermostat(Operation):
    """Keeps a Lees–Edwards fluid at ``kT`` by rescaling, every ``period`` steps, all velocities
    relative to the imposed flow u_x = gamma_dot (z - Lz/2) by one global factor (their mean
    kept, so total momentum is unchanged): the viscous heat leaves without touching the cell
    dynamics, unlike the cell thermostats, which raise eta by ~5 % (docs/srd.md).
    """

    name = "profile_thermostat"

    def __init__(self, kT: float, shear_rate: float, period: int = 1):
        require(kT > 0, "system.kT", kT, "must be > 0")
        super().__init__(int(period))
        self.kT, self.rate = float(kT), float(shear_rate)
        #: kinetic energy taken out so far [energy] (for the run's energy budget)
        self.heat = 0.0

    def act(self, sim, timestep: int) -> None:
        st = sim.state
        f = profile_rescale(st.positions, st.velocities, self.rate, st.box.Lz,
                            self.kT / st.species[0].mass, SUM_CHUNKS)
        # the relative kinetic energy went from 3/2 (N - 1) kT / f^2 to 3/2 (N - 1) kT
        self.heat += 1.5 * (st.N - 1) * self.kT * (1.0 / (f * f) - 1.0)

    def state_dict(self) -> dict:
        return {"heat": self.heat}

    def load_state_dict(self, state: dict) -> None:
        self.heat = float(state["heat"])
