"""Particle dynamics: pair potentials of colloids and solvent (explicit-solvent MD comes later)."""
