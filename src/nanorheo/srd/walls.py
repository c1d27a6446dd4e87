"""Planar no-slip walls for Couette flow: z = 0 and z = Lz, moving along x."""

from __future__ import annotations

from dataclasses import dataclass

from nanorheo.core.errors import require


@dataclass(frozen=True)
class Walls:
    """No-slip walls bounding the box in z, moving along x.

    Particles hitting a wall bounce back (v <- 2 u_wall - v at the time of impact). In the
    collision cells cut by a wall (there are such cells whenever the grid is shifted), a cell
    with 1 <= n < ``virtual_density`` particles is filled with virtual particles moving with the
    wall at temperature kT (Lamura et al., Europhys. Lett. 56, 319 (2001)), so the wall is
    no-slip and does not lower the local viscosity. ``virtual_density`` = 0 turns this off.

    Parameters
    ----------
    u_bottom, u_top : wall velocities along x [a0/tau].
    virtual_density : particles per full cell the virtual particles fill up to (usually M).
    """

    u_bottom: float = 0.0
    u_top: float = 0.0
    virtual_density: int = 5

    def __post_init__(self) -> None:
        require(int(self.virtual_density) >= 0, "walls.virtual_density", self.virtual_density,
                "must be an integer >= 0")
