"""The working subsample of a large fit, and the refit of its model on all the rows.

Design (*ours*).  The caches of the SR engines hold one row of values per node and per
sample, and a generation costs time in proportion to the samples, so on a million rows
a search needs gigabytes and seconds per generation.  Above ``max_search_samples`` rows
the search therefore works on a *working subsample*: that many rows drawn uniformly
without replacement with the estimator's seed.  Each restart finalizes its model on
those rows (identical features merged, useless ones dropped), the restarts are ranked
there, and only the winner is refitted on all the rows: its columns are evaluated on
every row in blocks of ``BLOCK_ROWS`` rows and its coefficients refined by least squares
on the residual of all the rows (:func:`refit_result`), so the coefficients and the
reported RMSE are those of all the data.

Of the alternatives, chunked evaluation bounds memory but not the time of a
generation, and float32 caches only halve the memory and break the exact-fit test
(``1e-10`` of the target's spread); a subsample bounds both, and a uniform subsample of
20 000 rows measures an RMSE to about 1 % (``1/sqrt(2 n)``), finer than the
differences the search has to tell apart.  Data sets up to the threshold -- all those
of the papers, tens to thousands of rows -- are searched whole, exactly as before.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from symid.expr import compile_trees
from symid.sr.core._final import QUANTUM_REL, finalize, snap_coefficients

SEARCH_SAMPLES = 20_000
"""Default ``max_search_samples`` of SNGP and MGGP (a cache of about 0.1 GiB for SNGP's
default population, at most 0.6 GiB for MGGP's)."""
BO_SEARCH_SAMPLES = 5_000
"""Default ``max_search_samples`` of BOSNGP, which holds ``2 * n_models`` SNGP
populations at once (about 1.6 GiB with the defaults)."""
BLOCK_ROWS = 1 << 16
"""Rows evaluated at once when features are computed on all the rows."""
REFIT_SECONDS_PER_CELL = 6e-8
"""Time of the refit on all rows per row and term, kept out of a fit's search budget
(measured: about 0.4 s for 10 features on a million rows on one core, loaded)."""


def check_search_samples(value):
    """Parameter check of ``max_search_samples``: None or an int >= 2."""
    if value is None or (isinstance(value, int | np.integer) and not isinstance(value, bool)
                         and value >= 2):
        return None
    return "must be None or an int >= 2"


def working_rows(n_samples: int, max_rows: int | None, rng) -> np.ndarray | None:
    """The sorted rows of the working subsample, or None when all rows are searched.

    Draws from ``rng`` only when a subsample is taken, so fits of up to ``max_rows``
    rows use their generator exactly as before.
    """
    if max_rows is None or n_samples <= max_rows:
        return None
    return np.sort(rng.choice(n_samples, size=int(max_rows), replace=False))


def evaluate_blocks(trees, variables, X: np.ndarray) -> np.ndarray:
    """Columns ``(n_samples, n_trees)`` of ``trees`` on ``X``, ``BLOCK_ROWS`` rows at a
    time (a program's scratch holds one row per node: on all rows at once it would not
    be bounded).  The result is a Fortran-ordered view (one contiguous column a tree)."""
    out = np.empty((len(trees), X.shape[0]))
    if trees:
        program = compile_trees(list(trees), list(variables))
        for start in range(0, X.shape[0], BLOCK_ROWS):
            out[:, start:start + BLOCK_ROWS] = program.evaluate(X[start:start + BLOCK_ROWS])
    return out.T


def refine(columns: np.ndarray, y: np.ndarray, coef: np.ndarray, b0: float):
    """Coefficients refined on all rows: ``coef + d`` with ``d`` the least-squares fit
    of the residual, from the equilibrated normal equations (a few passes over the
    rows; the correction is small, so the conditioning of the normal equations costs
    little).  Returns ``(coef, b0, rmse)``, the refined fit only when it is not worse."""
    residual = y - b0 - columns @ coef
    rmse = float(np.sqrt(np.mean(residual**2)))
    r_mean = float(np.mean(residual))
    if columns.shape[1] == 0:
        return coef, b0 + r_mean, float(np.sqrt(max(rmse**2 - r_mean**2, 0.0)))
    # centred normal equations without a centred copy of the columns: the rounding of
    # C'C - n m m' only blurs the correction, and a worse one is refused below
    n = columns.shape[0]
    means = columns.mean(axis=0)
    gram = columns.T @ columns - n * np.outer(means, means)
    scale = np.sqrt(np.clip(np.diag(gram), 0.0, None) / n)
    scale[~(scale > 0)] = 1.0
    rhs = columns.T @ residual - n * means * r_mean
    d = np.linalg.lstsq(gram / np.outer(scale, scale), rhs / scale, rcond=1e-13)[0] / scale
    d0 = r_mean - float(means @ d)
    residual -= d0 + columns @ d
    new_rmse = float(np.sqrt(np.mean(residual**2)))
    if new_rmse <= rmse:
        return coef + d, b0 + d0, new_rmse
    return coef, b0, rmse


def refit_seconds(n_rows: int, n_terms: int) -> float:
    """Seconds to keep for :func:`refit_result` on ``n_rows`` rows."""
    return REFIT_SECONDS_PER_CELL * n_rows * (n_terms + 2)


def refit_result(result, X: np.ndarray, y: np.ndarray, variables):
    """``result`` (a model finalized on the working rows) with its coefficients refined
    on all the rows and its RMSE measured there; its features stay as they are."""
    y = np.asarray(y, dtype=np.float64)
    columns = evaluate_blocks(result.features, variables, X)
    coef, b0, rmse = refine(columns, y, np.asarray(result.coefficients, dtype=float),
                            float(result.intercept))
    quantum = QUANTUM_REL * max(float(np.std(y)), 1e-300)
    coef, b0, rmse = snap_coefficients(columns, y, coef, b0, rmse, quantum)
    return dataclasses.replace(result, coefficients=coef, intercept=b0, rmse=rmse)


def refit_all_rows(trees, work_columns, y_work, X, y, variables, quanta, fixed):
    """``finalize`` on the working rows, then the kept features refitted on all rows.

    Parameters
    ----------
    trees : list of Expr
        The model's features.
    work_columns, y_work : ndarray
        Their columns and the target on the working rows.
    X, y : ndarray
        All the rows (``X`` over ``variables``).
    quanta : tuple of float
        The objective's quantum on the working rows and on all rows.
    fixed : set of Expr
        Prior features, never dropped.

    Returns
    -------
    (trees, coef, b0, rmse) with ``rmse`` on all the rows.
    """
    trees, coef, b0, _ = finalize(trees, work_columns, y_work, quanta[0], fixed)
    columns = evaluate_blocks(trees, variables, X)
    coef, b0, rmse = refine(columns, y, coef, b0)
    return (trees, *snap_coefficients(columns, y, coef, b0, rmse, quanta[1]))
