"""``symid fit`` on a table: one target column from the others (static regression)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from symid.cli._common import UserError, names, out, read_prior
from symid.cli._csv import check_finite, check_variable_names, file_lines
from symid.cli._front_table import print_front


def select_columns(frame, target: str, inputs: str | None, path: Path, drop_nan: bool = False):
    """The input columns and the target column, checked: present, numeric, finite (or
    dropped with ``drop_nan``), the target not among the inputs, distinct variable names."""
    columns = [str(c) for c in frame.columns]
    if target not in columns:
        raise UserError(f"{path}: no target column {target!r}; columns are {columns}")
    chosen = names(inputs)
    missing = [c for c in chosen if c not in columns]
    if missing:
        raise UserError(f"{path}: no input column(s) {missing}; columns are {columns}")
    if target in chosen:
        raise UserError(f"{path}: the target {target!r} is also listed in --inputs; a model "
                        "cannot use the column it predicts")
    chosen = chosen or [c for c in columns if c != target]
    if not chosen:
        raise UserError(f"{path}: no input columns besides the target {target!r}")
    check_variable_names([*chosen, target], path)
    for col in [*chosen, target]:
        _check_numeric(frame, col, path)
    frame = check_finite(frame, [*chosen, target], path, drop_nan)
    return frame[chosen], frame[target]


def _check_numeric(frame, col: str, path: Path) -> None:
    import pandas as pd

    if pd.api.types.is_numeric_dtype(frame[col]) or pd.api.types.is_bool_dtype(frame[col]):
        return
    bad = ~frame[col].map(_is_number).to_numpy()
    if not bad.any():
        raise UserError(f"{path}: column {col!r} is not numeric")
    row = int(np.flatnonzero(bad)[0])
    raise UserError(f"{path}: column {col!r} is not numeric (line "
                    f"{file_lines(path, [row])[0]}: {frame[col].iloc[row]!r})")


def _is_number(value) -> bool:
    try:
        float(value)
    except (TypeError, ValueError):
        return False
    return True


def _rmse(est, X, y) -> float:
    return float(np.sqrt(np.mean((est.predict(X) - np.asarray(y, float)) ** 2)))


def fit_table(frame, path: Path, target: str, inputs: str | None, validation: str | None,
              estimator, seed: int, out_path: Path | None, prior: Path | None = None,
              drop_nan: bool = False) -> None:
    """Fit ``target`` from the input columns; hold out a random fraction of rows.

    ``prior``: a TOML file whose constraints (those without ``target`` or with
    ``target`` = the target column) go to ``estimator``'s ``prior``.  ``drop_nan``:
    rows with NaN, infinite or empty cells are dropped (and counted) instead of refused.
    """
    X, y = select_columns(frame, target, inputs, path, drop_nan)
    if prior is not None:
        pk = read_prior(prior, [target], list(X.columns), estimator)[0][target]
        if pk is not None:
            estimator.set_params(prior=pk)
    try:
        fraction = float(validation or 0.0)
    except ValueError:
        raise UserError("--validation on a table is a fraction of rows in [0, 1) (a "
                        "validation file needs a dynamic model: give --states)") from None
    if not 0.0 <= fraction < 1.0:
        raise UserError(f"--validation must be in [0, 1), got {fraction}")
    rng = np.random.default_rng(seed)
    order = rng.permutation(len(y))
    n_val = int(round(fraction * len(y)))
    val, train = order[:n_val], order[n_val:]
    est = estimator.fit(X.iloc[train], y.iloc[train])
    out.print(f"[bold]{est.equation_}[/bold]")
    out.print(f"training RMSE   {_rmse(est, X.iloc[train], y.iloc[train]):.6g}"
              f"  ({len(train)} rows)")
    if n_val:
        out.print(f"validation RMSE {_rmse(est, X.iloc[val], y.iloc[val]):.6g}  ({n_val} rows)")
    else:
        out.print("validation RMSE -  (no rows held out; --validation 0.2 holds out a fifth)")
    out.print(f"complexity {est.complexity_}, {est.model_.n_features} feature(s)")
    print_front(est)
    if getattr(est, "constraint_samples_", None) is not None:
        out.print(f"constraint violation C_c {est.c_c_:.4g}  "
                  f"({est.constraint_samples_.n_samples} constraint samples)")
    if out_path is not None:
        est.save(out_path)
        out.print(f"saved to {out_path}")
