"""Reference formulas the solvers are checked against, each in one place (issue 22 moves the
rest here: periodic corrections, lubrication, SRD transport, FEM references)."""
