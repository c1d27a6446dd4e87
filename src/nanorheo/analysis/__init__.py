"""Analysis: velocity profiles, viscosity estimators with block errors, theory fits."""
