"""Optional external simulation engines used as reference benchmarks (e.g. LAMMPS)."""
