"""nanorheo: multiscale simulation of nanoparticle suspension rheology.

The public Python API::

    import nanorheo
    state = nanorheo.srd.build.random_fluid(box=nanorheo.Box(10, 10, 20), density=5, seed=1)
    sim = nanorheo.Simulation(state, seed=1)
    sim.operations.integrator = nanorheo.srd.SRDIntegrator(dt=0.1)
    sim.run(1000)
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("nanorheo")
except PackageNotFoundError:  # running from a source tree without installation
    __version__ = "0.0.0+unknown"

from nanorheo.core.box import Box
from nanorheo.core.errors import ConfigError, NanorheoError, SimulationError
from nanorheo.core.state import Species, State
from nanorheo.simulation import Simulation
from nanorheo.trigger import After, On, Periodic

__all__ = [
    "Box",
    "ConfigError",
    "NanorheoError",
    "SimulationError",
    "Species",
    "State",
    "Simulation",
    "Periodic",
    "After",
    "On",
    "__version__",
]
