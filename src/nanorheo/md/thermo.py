"""Thermodynamic quantities of the particle engine: energies, temperature, the pressure tensor.

The pressure tensor is P_ab = (sum_i m_i v_ia v_ib + sum_pairs r_ij,a F_ij,b) / V plus the tail
pressure on the diagonal (Allen & Tildesley, section 2.4); the temperature counts the degrees
of freedom the methods leave (:attr:`nanorheo.md.Integrator.dof`: 3 N - 3 when they keep the
momentum, as LAMMPS' ``compute temp``; 3 N under a Langevin bath).
"""

from __future__ import annotations

import numpy as np

from nanorheo.analysis.blocks import block_mean
from nanorheo.analysis.correlator import MultipleTau, green_kubo_viscosity
from nanorheo.core.errors import require
from nanorheo.operation import Operation
from nanorheo.trigger import Periodic

#: the order of the six components of symmetric tensors (LAMMPS' order)
TENSOR_COMPONENTS = ("xx", "yy", "zz", "xy", "xz", "yz")
_PAIRS = ((0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2))


def kinetic_tensor(state) -> np.ndarray:
    """sum_i m_i v_ia v_ib (6,) [energy] in :data:`TENSOR_COMPONENTS` order."""
    mv = state.masses[:, None] * state.velocities
    v = state.velocities
    return np.array([float(mv[:, a] @ v[:, b]) for a, b in _PAIRS])


def tail_corrections(state, forces) -> tuple[float, float]:
    """(energy [energy], pressure [energy/length^3]) beyond the cutoffs, summed over
    ``forces`` (:meth:`nanorheo.force.Pair.tail_correction`; 0 for forces without tails)."""
    energy = pressure = 0.0
    for f in forces:
        u, p = f.tail_correction(state.typeid, state.species, state.box.volume)
        energy, pressure = energy + u, pressure + p
    return energy, pressure


def thermo(state, integrator) -> dict[str, float]:
    """Energies [energy], temperature [energy], pressure [energy/length^3] of ``state`` under
    ``integrator`` (an :class:`nanorheo.md.Integrator` with ``virial_tensor=True``, forces
    computed): kinetic_energy, potential_energy and pressure with the tail corrections of the
    forces that have them, conserved = kinetic + potential + the thermostats' energy,
    temperature 2 KE / dof, pressure = trace / 3 and the tensor p_xx ... p_yz."""
    require(integrator.virial_tensor, "md.Integrator.virial_tensor", False,
            "must be True for the pressure tensor")
    box = state.box
    volume = box.volume
    kinetic = kinetic_tensor(state)
    tail_u, tail_p = tail_corrections(state, integrator.force_list)
    tensor = (kinetic + integrator.virial) / volume
    tensor[:3] += tail_p
    ke = 0.5 * float(kinetic[:3].sum())
    pe = integrator.potential_energy + tail_u
    out = {"kinetic_energy": ke, "potential_energy": pe,
           "conserved": ke + pe + integrator.reservoir_energy(),
           "temperature": 2.0 * ke / integrator.dof,
           "pressure": float(tensor[:3].sum() / 3.0)}
    out.update({f"p_{c}": float(t) for c, t in zip(TENSOR_COMPONENTS, tensor, strict=True)})
    return out


class StressCorrelation(Operation):
    """Green–Kubo shear viscosity of an MD run: every ``period`` steps the off-diagonal
    pressure tensor (xy, xz, yz) goes into a multiple-tau correlator, a fresh one per block of
    ``block_steps`` steps from step ``start`` on (``blocks`` holds each finished block's
    correlation); eta per block is V/kT int_0^t_max <P_ab(0) P_ab(t)> dt
    (:func:`nanorheo.analysis.correlator.green_kubo_viscosity`), their block mean and error
    the result."""

    name = "stress_correlation"

    def __init__(self, integrator, period: int, block_steps: int, start: int = 0):
        super().__init__(Periodic(period, start))
        require(block_steps >= 10 * period, "green_kubo.block_steps", block_steps,
                f"must be >= 10 sampling periods ({10 * period})")
        self.integrator, self.period, self.block_steps = integrator, period, block_steps
        self.blocks: list[tuple[np.ndarray, np.ndarray]] = []
        self._correlator = None
        self._samples = 0

    def act(self, sim, timestep: int) -> None:
        if self._correlator is None:
            self._correlator = MultipleTau(self.period * self.integrator.dt, components=3)
        state = sim.state
        tensor = (kinetic_tensor(state) + self.integrator.virial) / state.box.volume
        self._correlator.add(tensor[3:])
        self._samples += 1
        if self._samples * self.period >= self.block_steps:
            self.blocks.append(self._correlator.result())
            self._correlator, self._samples = None, 0

    def state_dict(self) -> dict:
        """Finished blocks (stacked; their lags are the same) and the open block's correlator."""
        out = {"samples": self._samples, "finished": len(self.blocks)}
        if self.blocks:
            out["lags"] = self.blocks[0][0]
            out["correlations"] = np.stack([c for _, c in self.blocks])
        if self._correlator is not None:
            out.update({f"open_{k}": v for k, v in self._correlator.state_dict().items()})
        return out

    def load_state_dict(self, state: dict) -> None:
        self._samples = int(state["samples"])
        n = int(state["finished"])
        self.blocks = ([(np.asarray(state["lags"]), np.asarray(c))
                        for c in state["correlations"]] if n else [])
        self._correlator = None
        if "open_buffer" in state:
            self._correlator = MultipleTau(self.period * self.integrator.dt, components=3)
            self._correlator.load_state_dict({k[5:]: v for k, v in state.items()
                                              if k.startswith("open_")})

    def viscosity(self, volume: float, kT: float, t_max: float) -> tuple[float, float]:
        """(eta, its standard error over the finished blocks) [mass/(length time)]."""
        etas = [green_kubo_viscosity(lags, corr, volume, kT, t_max) for lags, corr in self.blocks]
        return block_mean(etas)
