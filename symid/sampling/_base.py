"""The ritual every sample-selection method shares; a method fills one hook, ``_scores``.

:meth:`SelectionMethod.select` validates the buffer, skips rows with NaN, keeps the
bookkeeping of what is already chosen, predicts the model set on the candidates once
(for the methods that use one) and picks greedily: each pick is the candidate with the
highest score, after which the scores are computed again on the rest (so a method whose
score depends on the chosen targets, like output coverage, sees its own picks).
"""

from __future__ import annotations

import functools
import numbers
import warnings
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from symid._utils._random import check_random_state

REFUSED = -np.inf
"""Score of a candidate the method refuses (it is never selected)."""


@dataclass(frozen=True)
class Selection:
    """What one call of :meth:`SelectionMethod.select` chose.

    Attributes
    ----------
    indices : ndarray of int, shape (n_chosen,)
        Buffer positions (0-based rows, not index labels) in the order they were picked;
        at most ``n``, fewer when the admissible candidates ran out.
    refused : ndarray of int
        Positions the method refused (sorted), e.g. suspected sensor faults.
    n_skipped : int
        Buffer rows skipped because ``X`` or ``y`` holds NaN or infinity.
    """

    indices: np.ndarray
    refused: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    n_skipped: int = 0


@dataclass
class SelectionContext:
    """What a method's hook sees: the remaining candidates of one pick.

    Attributes
    ----------
    indices : ndarray of int, shape (m,)
        Buffer positions of the candidates.
    X : ndarray of shape (m, n_features)
        Their inputs.
    y : ndarray of shape (m,)
        Their targets.
    predictions : ndarray of shape (n_models, m) or None
        The model set's outputs (non-finite outputs as NaN); ``None`` for methods that
        need no models.
    training_y : ndarray of shape (k,)
        Targets already in the training set, including this call's earlier picks.
    rng : numpy.random.Generator
    """

    indices: np.ndarray
    X: np.ndarray
    y: np.ndarray
    predictions: np.ndarray | None
    training_y: np.ndarray
    rng: np.random.Generator


class SelectionMethod:
    """Base class of the sample-selection methods of Derner et al.

    A subclass implements ``_scores(context) -> ndarray of shape (m,)``: the higher the
    score, the more the candidate is wanted; :data:`REFUSED` (``-inf``) or NaN refuses
    it.  Ties go to the lowest buffer position.  ``requires_models`` says whether the
    method needs a set of fitted models.

    References
    ----------
    .. [1] E. Derner, J. Kubalik, R. Babuska, "Data-efficient model learning and
       control", slides "Model Learning with Sample Selection" (sample-selection
       methods).
    """

    requires_models: ClassVar[bool] = False
    min_models: ClassVar[int] = 1

    def __repr__(self) -> str:
        params = ", ".join(f"{k}={v!r}" for k, v in vars(self).items())
        return f"{type(self).__name__}({params})"

    def get_params(self, deep: bool = True) -> dict:
        """Constructor parameters (scikit-learn style)."""
        return dict(vars(self))

    def select(self, X, y, n: int = 1, *, exclude=(), models=None, training_y=(),
               random_state=None) -> Selection:
        """Choose up to ``n`` buffer samples.

        Parameters
        ----------
        X : array-like or DataFrame of shape (n_buffer, n_features)
            Inputs of the buffer samples (passed to the models' ``predict`` as given).
        y : array-like of shape (n_buffer,)
            Targets of the buffer samples (one modelled variable).
        n : int, default=1
            Number of samples to choose.
        exclude : sequence of int, default=()
            Positions that are not available (already in the training set).
        models : sequence of fitted regressors, optional
            The model set (required when ``requires_models``).
        training_y : array-like of shape (k,), default=()
            Targets of the training set (used by output coverage).
        random_state : int, Generator or None

        Returns
        -------
        Selection
        """
        name = type(self).__name__
        Xa, ya = _check_buffer(X, y, name)
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 1:
            raise ValueError(f"{name}.select: n must be an int >= 1, got {n!r}")
        valid = np.isfinite(Xa).all(axis=1) & np.isfinite(ya)
        available = valid & ~_mask(exclude, len(ya), name)
        candidates = np.flatnonzero(available)
        context = SelectionContext(
            indices=candidates, X=Xa[candidates], y=ya[candidates],
            predictions=self._predictions(models, X, candidates),
            training_y=_training_targets(training_y, name), rng=check_random_state(random_state))
        picks, refused = self._greedy(context, int(n))
        return Selection(np.asarray(picks, dtype=int), np.asarray(sorted(refused), dtype=int),
                         int((~valid).sum()))

    def _greedy(self, context: SelectionContext, n: int):
        picks, refused = [], set()
        for _ in range(n):
            if context.indices.size == 0:
                break
            scores = np.asarray(self._scores(context), dtype=float).reshape(-1)
            if scores.shape != context.indices.shape:
                raise RuntimeError(f"{type(self).__name__}._scores returned {scores.shape}, "
                                   f"expected {context.indices.shape}")
            ok = ~np.isnan(scores) & (scores > REFUSED)
            refused.update(context.indices[~ok].tolist())
            if not ok.any():
                break
            k = int(np.argmax(np.where(ok, scores, REFUSED)))
            picks.append(int(context.indices[k]))
            refused.discard(picks[-1])
            context = _without(context, k)
        return picks, refused

    def _predictions(self, models, X, candidates):
        name = type(self).__name__
        if not self.requires_models:
            return None
        models = list(models or ())
        if len(models) < self.min_models:
            raise ValueError(f"{name} needs a set of at least {self.min_models} fitted "
                             f"model(s) (models=...), got {len(models)}")
        if candidates.size == 0:
            return np.zeros((len(models), 0))
        rows = X.iloc[candidates] if hasattr(X, "iloc") else np.asarray(X)[candidates]
        with np.errstate(all="ignore"):
            P = np.vstack([np.asarray(m.predict(rows), dtype=float).reshape(-1)
                           for m in models])
        P[~np.isfinite(P)] = np.nan
        return P

    def _scores(self, context: SelectionContext) -> np.ndarray:
        """The hook: one score per candidate of ``context`` (higher is chosen first)."""
        raise NotImplementedError(f"{type(self).__name__} does not define _scores(context)")


def _check_buffer(X, y, name: str):
    try:
        Xa = np.asarray(X, dtype=float)
        ya = np.asarray(y, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}.select: the buffer must be numeric ({exc})") from None
    if Xa.ndim != 2:
        raise ValueError(f"{name}.select: X must have shape (n_buffer, n_features), "
                         f"got {Xa.shape}")
    if ya.ndim == 2 and ya.shape[1] == 1:
        ya = ya[:, 0]
    if ya.ndim != 1 or len(ya) != len(Xa):
        raise ValueError(f"{name}.select: y must have shape ({len(Xa)},) like X's rows, "
                         f"got {ya.shape}")
    return Xa, ya


def _mask(exclude, n: int, name: str) -> np.ndarray:
    idx = np.asarray(list(exclude) if not isinstance(exclude, np.ndarray) else exclude)
    mask = np.zeros(n, dtype=bool)
    if idx.size == 0:
        return mask
    if idx.dtype.kind not in "iu" or idx.min() < 0 or idx.max() >= n:
        raise ValueError(f"{name}.select: exclude must hold buffer positions in [0, {n}), "
                         f"got {idx.tolist()[:10]}")
    mask[idx] = True
    return mask


def _training_targets(training_y, name: str) -> np.ndarray:
    t = np.asarray(training_y, dtype=float).reshape(-1)
    if not np.isfinite(t).all():
        raise ValueError(f"{name}.select: training_y contains NaN or infinity")
    return t


def _without(context: SelectionContext, k: int) -> SelectionContext:
    """The context after candidate ``k`` was picked (its target joins the training set)."""
    keep = np.ones(context.indices.size, dtype=bool)
    keep[k] = False
    P = context.predictions
    return SelectionContext(context.indices[keep], context.X[keep], context.y[keep],
                            None if P is None else P[:, keep],
                            np.append(context.training_y, context.y[k]), context.rng)


def nan_quiet(func):
    """Run ``func`` with numpy's all-NaN warnings silenced (a model set may not answer)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore", RuntimeWarning)
            return func(*args, **kwargs)
    return wrapper
