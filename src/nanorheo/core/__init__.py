"""Core objects shared by every solver: box, particle state, RNG, cell lists, units, errors."""
