"""The noise floor of a data set: how close any model of ``y`` from ``X`` can come.

The Gamma test (A. Stefánsson, N. Končar and A. J. Jones, "A note on the Gamma test",
Neural Computing & Applications 5, 1997) estimates the variance of the noise on a smooth
function from the data alone: for the ``k``-th nearest neighbour ``j`` of each row ``i``
(in inputs scaled to unit spread), ``delta_k`` is the mean squared distance and
``gamma_k`` half the mean squared difference of the targets, and as the distance goes to
zero ``gamma`` goes to the noise variance.  The intercept of the least-squares line of
``gamma_k`` on ``delta_k``, ``k = 1 .. NEIGHBOURS``, is the estimate.  SciPy's k-d tree
finds the neighbours; symid writes the regression (no maintained package offers the test).

A search uses it as *the data's precision* (:mod:`symid.sr.core._stopping`): a model whose
training error is near the floor has nothing left to find but noise, one far above it has.
The estimate is rough on few rows or many inputs, where neighbours are far apart: the
function's own variation leaks in and the estimate mostly errs high (the fit then stops as
it would without it), but the extrapolation can also fall below the noise, to 0 (the fit
then restarts with the longer, bounded patience).
"""

from __future__ import annotations

import numpy as np

NEIGHBOURS = 10
"""Nearest neighbours of the Gamma test."""
MAX_ROWS = 5000
"""Most rows the test looks at (evenly strided)."""
MIN_ROWS = 3 * NEIGHBOURS
"""Fewer rows give no estimate."""


def noise_floor(X: np.ndarray, y: np.ndarray) -> float | None:
    """Estimated standard deviation of the noise on ``y`` (None: too few rows).

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(2000, 2))
    >>> y = np.sin(2 * X[:, 0]) * X[:, 1]
    >>> float(noise_floor(X, y + 0.1 * rng.standard_normal(2000))).__round__(2)
    0.1
    >>> noise_floor(X, y) < 0.01
    True
    """
    from scipy.spatial import cKDTree

    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    if X.ndim != 2 or len(y) < MIN_ROWS:
        return None
    step = -(-len(y) // MAX_ROWS)
    X, y = X[::step], y[::step]
    spread = X.std(axis=0)
    keep = spread > 0
    if not keep.any():
        return float(np.std(y))
    Z = (X[:, keep] - X[:, keep].mean(axis=0)) / spread[keep]
    distance, index = cKDTree(Z).query(Z, k=NEIGHBOURS + 1)
    delta = np.mean(distance[:, 1:] ** 2, axis=0)
    gamma = 0.5 * np.mean((y[index[:, 1:]] - y[:, None]) ** 2, axis=0)
    slope, intercept = np.polyfit(delta, gamma, 1)
    return float(np.sqrt(max(intercept, 0.0)))
