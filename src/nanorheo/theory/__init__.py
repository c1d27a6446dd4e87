"""Reference formulas the solvers are checked against, each in one place:
:mod:`nanorheo.theory.suspension` (Einstein–Batchelor, Krieger–Dougherty and Quemada viscosity of
hard-sphere suspensions), :mod:`nanorheo.theory.periodic` (Stokes drag, the periodic-array and
Yeh–Hummer corrections of a cubic box). SRD transport theory is :mod:`nanorheo.srd.theory`;
the finite-element references are :mod:`nanorheo.fem.reference`."""
