"""Outlier-aware PERMIT: the highest mean error among samples consistent with the model set.

The seed lists "training set maintenance, such as outlier detection and removal" as
future work.  Plain PERMIT is drawn to exactly the samples a sensor fault produces:
a wrong target is far from every model, so its mean error is the largest in the
buffer.  But an *informative* sample, in a region the models do not know yet, also
has a large error: the size of the error cannot tell the two apart (a global z-score
of the error would refuse the very samples PERMIT is for).  The rule here (ours)
uses its *shape* instead.  The system and the models are smooth, so the residual of
the model set, ``r(x) = y(x) - f(x)``, is a smooth function of the input: in a region
the models do not know, neighbouring samples share a large residual; a fault is an
isolated jump that its neighbours do not share.

Every model of the set judges each candidate.  For model ``r`` with residuals
``r_r = y - f_r`` over the candidates of one call, and each candidate's
``n_neighbors`` nearest other candidates ``NN`` (inputs standardised by their robust
spread) at median distance ``h``:

- the residual's local slope ``g_r = |r_r - median_NN r_r| / h``: how much the
  residual jumps against the neighbours', per unit of distance (so a sample of a
  sparse part of the buffer, far from its neighbours, is not penalised for it);
- the robust z-score ``z_r = g_r / (median_NN g_r + 1.4826 median g_r + eps)``: the
  slope against the slopes *of its neighbours*, plus the slope typical of the buffer
  (so a region fitted exactly does not make every small misfit infinitely large).

The inconsistency of a candidate is the median over the judges, ``z = median_r z_r``;
the judges are the better half of the model set (median absolute residual over the
candidates at most the set's median: a poor model's residual is rough everywhere and
would vouch for any sample).  A candidate with ``z > threshold`` is refused: for most
judges its residual rises steeply where its neighbours' does not.  A fault of size
``delta`` adds ``delta`` to the residual of *every* model at that sample and at none
of its neighbours (the median over the neighbours drops it when it is one of
theirs); a sample of a region the models do not know yet shares the steep residual
with its neighbours, so it stays admissible and PERMIT can pick it.  Refusal is not
permanent: a refused sample stays in the buffer and is judged again by the next
model set.

Blind spots: a cluster of faults that agree with each other looks like a region;
while most models of the set are poor (the first iterations) a fault of the size of
their errors can pass; a fault at a sample far from all others (a one-off input) is
hard to tell from the system's own behaviour there.
"""

from __future__ import annotations

import numpy as np

from symid._utils._params import Interval, check_params
from symid.sampling._base import REFUSED, SelectionContext, SelectionMethod, nan_quiet
from symid.sampling._methods import mean_abs_error

MAD_TO_STD = 1.4826
"""``1.4826 * MAD`` estimates the standard deviation of normal data."""


@nan_quiet
def inconsistency(P: np.ndarray, y: np.ndarray, X: np.ndarray,
                  n_neighbors: int = 5) -> np.ndarray:
    """Median over the better half of the models of the robust z-score of each
    sample's residual slope against its neighbours' (see the module docstring).

    Parameters
    ----------
    P : ndarray of shape (n_models, m)
        Model outputs at ``m`` samples (NaN where a model gave no finite output: that
        model's residual there counts as 0).
    y : ndarray of shape (m,)
        The samples' targets.
    X : ndarray of shape (m, n_features)
        The samples' inputs.
    n_neighbors : int, default=5

    Returns
    -------
    ndarray of shape (m,)
        ``median_r z_r`` over the judges; all 0 when ``m <= n_neighbors``.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.linspace(0, 1, 30)[:, None]
    >>> y = 2 * X[:, 0]
    >>> y[12] += 0.5                                  # a fault
    >>> P = np.vstack([1.5 * X[:, 0], 2.5 * X[:, 0] ** 2])   # poor but smooth models
    >>> np.flatnonzero(inconsistency(P, y, X) > 6).tolist()
    [12]
    """
    P, y, X = (np.asarray(a, dtype=float) for a in (P, y, X))
    m = y.size
    if m <= n_neighbors:
        return np.zeros(m)
    h, nn = _neighbours(X, n_neighbors)
    R = np.nan_to_num(y[None, :] - P)
    fit = np.median(np.abs(R), axis=1)
    R = R[fit <= np.median(fit)]           # the judges: the better half of the model set
    slope = np.abs(R - np.median(R[:, nn], axis=2)) / h
    local = np.median(slope[:, nn], axis=2)
    typical = MAD_TO_STD * np.median(slope, axis=1, keepdims=True)
    eps = 1e-12 * (1.0 + float(np.max(np.abs(y)))) / float(np.median(h))
    return np.median(slope / (local + typical + eps), axis=0)


def _neighbours(X: np.ndarray, k: int):
    """Each row's median distance to its ``k`` nearest other rows, shape (m,), and their
    indices, shape (m, k), in inputs scaled by their robust spread (a column without
    spread by its standard deviation, a constant one not at all).  Distances are
    floored at 1e-9 of their median (duplicate rows)."""
    from scipy.spatial import cKDTree

    centre = np.median(X, axis=0)
    scale = MAD_TO_STD * np.median(np.abs(X - centre), axis=0)
    std = X.std(axis=0)
    scale = np.where(scale > 0, scale, np.where(std > 0, std, 1.0))
    Z = (X - centre) / scale
    dist, nn = cKDTree(Z).query(Z, k=k + 1)
    own = nn == np.arange(len(Z))[:, None]
    # a row's own index is normally first; with duplicate rows it may be elsewhere
    drop = np.where(own.any(axis=1), np.argmax(own, axis=1), k)
    keep = np.ones_like(nn, dtype=bool)
    keep[np.arange(len(Z)), drop] = False
    dist, nn = dist[keep].reshape(len(Z), k), nn[keep].reshape(len(Z), k)
    h = np.median(dist, axis=1)
    floor = 1e-9 * np.median(h) if np.median(h) > 0 else 1e-300
    return np.maximum(h, floor), nn


class RobustPERMIT(SelectionMethod):
    """PERMIT that refuses samples whose error is inconsistent with the model set.

    The score is PERMIT's mean absolute error, except that a sample whose robust
    z-score (:func:`inconsistency`) exceeds ``threshold`` is refused: it is never
    chosen in this call and is reported in :attr:`Selection.refused`.

    Parameters
    ----------
    threshold : float, default=6.0
        Largest admissible inconsistency ``z``.  A clean sample's residual slope is
        within a few times its neighbours'; a sensor fault (a spike, a dropout, a stuck
        value) is usually tens to thousands of times steeper.  6 is ours: on a
        300-sample mobile-robot buffer (repetitive task) with ten faulty targets of
        0.3-3 m or rad it kept every fault out of the training set in 12 of 12 small
        selections (10: 11 of 12) and refused no clean sample of a fixed model set; on
        the clean buffer its selections reached the same test RMSE as PERMIT's.
    n_neighbors : int, default=5
        Neighbours a residual is compared with.

    Examples
    --------
    >>> import numpy as np
    >>> from symid.sampling import PERMIT
    >>> class Shift:
    ...     def __init__(self, b): self.b = b
    ...     def predict(self, X): return np.asarray(X)[:, 0] + self.b
    >>> X = np.linspace(0, 1, 20)[:, None]
    >>> y = X[:, 0] + np.linspace(-0.05, 0.05, 20)
    >>> y[7] = 25.0                                   # a sensor fault
    >>> models = [Shift(-0.01), Shift(0.0), Shift(0.01)]
    >>> int(PERMIT().select(X, y, models=models).indices[0])
    7
    >>> s = RobustPERMIT().select(X, y, models=models)
    >>> int(s.indices[0]) != 7, s.refused.tolist()
    (True, [7])
    """

    requires_models = True

    _parameter_constraints = {"threshold": Interval(float, 0.0, None, closed="neither"),
                              "n_neighbors": Interval(int, 1, None)}

    def __init__(self, threshold: float = 6.0, n_neighbors: int = 5):
        self.threshold = threshold
        self.n_neighbors = n_neighbors

    def select(self, X, y, n: int = 1, **kwargs):
        check_params(type(self).__name__, self.get_params(), self._parameter_constraints)
        return super().select(X, y, n, **kwargs)

    select.__doc__ = SelectionMethod.select.__doc__

    def _scores(self, context: SelectionContext) -> np.ndarray:
        error = mean_abs_error(context.predictions, context.y)
        z = inconsistency(context.predictions, context.y, context.X, self.n_neighbors)
        return np.where(z > self.threshold, REFUSED, error)

