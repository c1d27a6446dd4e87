"""Weighted linear least squares with absolute errors (the fits of the studies)."""

from __future__ import annotations

import numpy as np


def weighted_lstsq(design: np.ndarray, y: np.ndarray, err: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, float]:
    """Coefficients c of y ~ design @ c weighted by 1/err^2 (``design`` (n, p), ``y`` and
    ``err`` (n,), err the absolute standard errors of y), their covariance (p, p) and the
    fit's chi^2."""
    a = design / err[:, None]
    coef, *_ = np.linalg.lstsq(a, y / err, rcond=None)
    cov = np.linalg.inv(a.T @ a)
    chi2 = float(np.sum(((design @ coef - y) / err) ** 2))
    return coef, cov, chi2
