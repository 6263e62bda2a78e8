"""The sample-selection methods of Derner et al.: two uninformed, three informed.

Each fills the one hook of :class:`~symid.sampling.SelectionMethod`, a score per
candidate (the highest is picked; ties go to the lowest buffer position).

========================  =====================================================
method                    score of a buffer sample
========================  =====================================================
``Sequential``            minus its position: the order the buffer was stored in
``Random``                a uniform random number: a uniform random pick
``MaxVariance``           variance of the model set's outputs at the sample
``OutputCoverage``        distance of its target to the nearest training target
``PERMIT``                mean absolute error of the model set at the sample
========================  =====================================================
"""

from __future__ import annotations

import numpy as np

from symid.sampling._base import SelectionContext, SelectionMethod, nan_quiet


class Sequential(SelectionMethod):
    """New samples in the order in which they were stored to the buffer.

    Examples
    --------
    >>> import numpy as np
    >>> X = np.arange(12.0).reshape(6, 2)
    >>> Sequential().select(X, X[:, 0], n=2, exclude=[0, 1]).indices.tolist()
    [2, 3]
    """

    def _scores(self, context: SelectionContext) -> np.ndarray:
        return -context.indices.astype(float)


class Random(SelectionMethod):
    """New samples drawn uniformly at random from the buffer (without replacement).

    Examples
    --------
    >>> import numpy as np
    >>> X = np.arange(12.0).reshape(6, 2)
    >>> pick = Random().select(X, X[:, 0], n=3, exclude=[0], random_state=0).indices
    >>> sorted(set(pick.tolist())) == sorted(pick.tolist()) and 0 not in pick
    True
    """

    def _scores(self, context: SelectionContext) -> np.ndarray:
        return context.rng.random(context.indices.size)


class MaxVariance(SelectionMethod):
    """The sample where the outputs of the model set vary the most (``ddof = 0``).

    Models whose output at a sample is not finite are left out of its variance; a
    sample where fewer than two models answer scores ``+inf`` (nothing is known there).

    Examples
    --------
    >>> import numpy as np
    >>> class Scale:
    ...     def __init__(self, a): self.a = a
    ...     def predict(self, X): return self.a * np.asarray(X)[:, 0]
    >>> X = np.array([[0.0], [3.0], [1.0]])
    >>> MaxVariance().select(X, X[:, 0], models=[Scale(1.0), Scale(2.0)]).indices.tolist()
    [1]
    """

    requires_models = True
    min_models = 2

    @nan_quiet
    def _scores(self, context: SelectionContext) -> np.ndarray:
        P = context.predictions
        assert P is not None   # requires_models: select() made them
        answered = np.isfinite(P).sum(axis=0)
        return np.where(answered >= 2, np.nanvar(P, axis=0), np.inf)


class OutputCoverage(SelectionMethod):
    """The sample whose target is farthest from every target already chosen.

    Greedy max-min coverage of the output domain of the modelled variable: the score
    is ``min_j |y - y_j|`` over the training targets ``y_j`` (this call's earlier picks
    included).  With an empty training set every score is 0 and the first sample wins.

    Examples
    --------
    >>> import numpy as np
    >>> y = np.array([0.0, 0.1, 0.5, 1.0])
    >>> OutputCoverage().select(y[:, None], y, n=2, training_y=[0.0]).indices.tolist()
    [3, 2]
    """

    def _scores(self, context: SelectionContext) -> np.ndarray:
        if context.training_y.size == 0:
            return np.zeros(context.indices.size)
        return np.abs(context.y[:, None] - context.training_y[None, :]).min(axis=1)


class PERMIT(SelectionMethod):
    """Maximum prediction error: the sample with the highest mean absolute error of the
    model set, ``mean_r |f_r(x) - y|``.

    Models whose output at a sample is not finite are left out of its mean; a sample
    where no model answers scores ``+inf``.

    Examples
    --------
    >>> import numpy as np
    >>> class Zero:
    ...     def predict(self, X): return np.zeros(len(X))
    >>> y = np.array([0.1, -2.0, 0.5])
    >>> PERMIT().select(y[:, None], y, models=[Zero()]).indices.tolist()
    [1]
    """

    requires_models = True

    @nan_quiet
    def _scores(self, context: SelectionContext) -> np.ndarray:
        return mean_abs_error(context.predictions, context.y)


@nan_quiet
def mean_abs_error(P: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``mean_r |P[r] - y|`` per column, NaN predictions left out (``+inf`` if all are).

    Parameters
    ----------
    P : ndarray of shape (n_models, m)
    y : ndarray of shape (m,)

    Returns
    -------
    ndarray of shape (m,)
    """
    err = np.nanmean(np.abs(P - y[None, :]), axis=0)
    return np.where(np.isnan(err), np.inf, err)
