"""Studies: complete measurements built from the solvers, with their outputs."""
