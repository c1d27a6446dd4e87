"""Throughput benchmarks, one module per solver (``nanorheo bench ...``), LAMMPS side by side."""
