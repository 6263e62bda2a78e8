"""``Normalizer``: columns mapped linearly onto ``[-0.5, 0.5]`` and back (Kim & Billard 2012)."""

from __future__ import annotations

import numpy as np
import pandas as pd


class Normalizer:
    """Per-column affine map of training data onto ``feature_range`` (default ``[-0.5, 0.5]``).

    ``fit`` records each column's minimum and maximum; ``transform`` maps the minimum to
    ``feature_range[0]`` and the maximum to ``feature_range[1]``; ``inverse_transform`` undoes
    it.  A constant column is only shifted to the middle of the range.  Data outside the
    training span map outside the range (nothing is clipped).

    Parameters
    ----------
    feature_range : tuple of float, default=(-0.5, 0.5)

    Attributes
    ----------
    columns_ : list of str or None
        Column names when fitted on a DataFrame.
    low_, high_ : ndarray of shape (n_columns,)
        Training minimum and maximum of each column.

    References
    ----------
    S. Kim, A. Billard, Robotics and Autonomous Systems 60 (2012) 1108-1122, Sec. 4.1.2: "we
    normalized the linear and angular acceleration trajectories to be comprised within -0.5
    and +0.5".

    Examples
    --------
    >>> import numpy as np
    >>> norm = Normalizer().fit(np.array([[0.0, 10.0], [2.0, 30.0]]))
    >>> norm.transform(np.array([[1.0, 30.0]])).tolist()
    [[0.0, 0.5]]
    >>> Normalizer.from_dict(norm.to_dict()).inverse_transform([[0.0, 0.5]]).tolist()
    [[1.0, 30.0]]
    """

    def __init__(self, feature_range: tuple = (-0.5, 0.5)):
        self.feature_range = feature_range

    def fit(self, Y) -> Normalizer:
        """Record the span of each column of ``Y`` ``(n_samples, n_columns)`` (NaN ignored)."""
        lo, hi = (float(v) for v in self.feature_range)
        if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
            raise ValueError(f"Normalizer: parameter 'feature_range' must be (low, high) with "
                             f"low < high, got {self.feature_range!r}")
        self.columns_ = list(map(str, Y.columns)) if isinstance(Y, pd.DataFrame) else None
        values = _values(Y)
        if len(values) == 0 or not np.all(np.any(np.isfinite(values), axis=0)):
            raise ValueError("Normalizer.fit needs at least one finite value in every column")
        self.low_ = np.nanmin(values, axis=0)
        self.high_ = np.nanmax(values, axis=0)
        return self

    def _scale(self):
        if not hasattr(self, "low_"):
            raise RuntimeError("this Normalizer is not fitted yet; call fit first")
        lo, hi = (float(v) for v in self.feature_range)
        span = self.high_ - self.low_
        scale = np.where(span > 0, (hi - lo) / np.where(span > 0, span, 1.0), 1.0)
        return scale, 0.5 * (self.low_ + self.high_), 0.5 * (lo + hi)

    def transform(self, Y):
        """``Y`` mapped onto the range; a DataFrame stays a DataFrame (same index, columns)."""
        scale, centre, middle = self._scale()
        return _like(Y, (self._check(Y) - centre) * scale + middle)

    def inverse_transform(self, Z):
        """Normalised ``Z`` mapped back to the original units."""
        scale, centre, middle = self._scale()
        return _like(Z, (self._check(Z) - middle) / scale + centre)

    def fit_transform(self, Y):
        return self.fit(Y).transform(Y)

    def _check(self, Y) -> np.ndarray:
        values = _values(Y)
        if values.shape[1] != len(self.low_):
            raise ValueError(f"Normalizer was fitted on {len(self.low_)} column(s), got "
                             f"{values.shape[1]}")
        return values

    def to_dict(self) -> dict:
        """JSON-safe description (plain lists and floats) for :meth:`from_dict`."""
        self._scale()
        return {"feature_range": [float(v) for v in self.feature_range],
                "columns": self.columns_, "low": self.low_.tolist(), "high": self.high_.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> Normalizer:
        """The fitted normaliser that :meth:`to_dict` described."""
        new = cls(tuple(float(v) for v in d["feature_range"]))
        new.columns_ = None if d.get("columns") is None else list(d["columns"])
        new.low_ = np.asarray(d["low"], dtype=float)
        new.high_ = np.asarray(d["high"], dtype=float)
        return new


def _values(Y) -> np.ndarray:
    values = np.asarray(Y.to_numpy() if isinstance(Y, pd.DataFrame) else Y, dtype=float)
    return values.reshape(len(values), -1)


def _like(Y, values):
    if isinstance(Y, pd.DataFrame):
        return pd.DataFrame(values, index=Y.index, columns=Y.columns)
    return values
