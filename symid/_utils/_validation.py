"""Input validation with messages that name the column and count the rows."""

from __future__ import annotations

import numpy as np


def column_names(X) -> list[str] | None:
    """String column names of a DataFrame, else ``None``."""
    cols = getattr(X, "columns", None)
    if cols is None:
        return None
    names = [str(c) for c in cols]
    return names


def check_numeric_columns(X, what: str = "X") -> None:
    """For a DataFrame, raise naming every column that is not numeric."""
    if not hasattr(X, "columns") or not hasattr(X, "dtypes"):
        return
    from pandas.api.types import is_bool_dtype, is_numeric_dtype

    bad = [str(c) for c in X.columns
           if not (is_numeric_dtype(X[c]) or is_bool_dtype(X[c]))]
    if bad:
        raise ValueError(f"{what} column(s) {bad} are not numeric; symid needs numbers")


def check_finite(X, names=None, what: str = "X") -> None:
    """Raise ``ValueError`` naming the columns of ``X`` with NaN or infinite values.

    Arrays that are not numeric are left for the general validation to reject.
    """
    try:
        arr = np.asarray(X)
    except (TypeError, ValueError):
        return
    if arr.dtype.kind not in "fc" or arr.size == 0:
        return
    bad = ~np.isfinite(arr)
    if not bad.any():
        return
    if arr.ndim == 1:
        n = int(bad.sum())
        rows = np.flatnonzero(bad)[:5].tolist()
        raise ValueError(f"{what} contains NaN or infinity in {n} row(s) (first rows: {rows})")
    per_col = bad.sum(axis=0)
    names = names or [f"x{i}" for i in range(arr.shape[1])]
    parts = [f"{names[j]!r} ({int(per_col[j])} row(s), first row "
             f"{int(np.flatnonzero(bad[:, j])[0])})" for j in np.flatnonzero(per_col)]
    raise ValueError(f"{what} contains NaN or infinity in column(s) " + ", ".join(parts))
