"""symid's entry for SRBench (La Cava et al., 2021): ``est``, ``model``, ``complexity``.

SRBench imports a method's module and uses:

* ``est``: the scikit-learn regressor, fitted with ``est.fit(X, y)``;
* ``model(est, X)``: the fitted model as a SymPy-compatible string whose variables
  are the columns of ``X`` (SRBench parses it with ``sympy.parse_expr``);
* ``complexity(est)``: the model size;
* ``hyper_params``: the grid of its hyper-parameter tuning;
* ``eval_kwargs``: keyword arguments of its ``evaluate_model``.

To submit symid, the file ``regressor.py`` of the submission may be just::

    from symid.srbench import complexity, est, eval_kwargs, hyper_params, model

Budget: SRBench tunes with ``HalvingGridSearchCV`` (5-fold CV over
``hyper_params``, then a refit), about 21 fits for the three settings below.
With ``time_limit=1200`` s for the whole fit (its ``n_restarts=4`` runs share it, about
300 s each) a fit takes at most about 20 minutes (the search reads the clock within its
epochs), so tuning and refit stay within SRBench's 8 hours on one core.

Examples
--------
>>> import numpy as np
>>> import pandas as pd
>>> from sklearn.base import clone
>>> rng = np.random.default_rng(0)
>>> X = pd.DataFrame(rng.uniform(-1, 1, size=(40, 2)), columns=["x", "phi"])
>>> y = X["x"] + 0.5 * np.cos(X["phi"])
>>> fitted = clone(est).set_params(population_size=60, n_epochs=2, epoch_length=200,
...                                n_restarts=1, time_limit=None, random_state=0)
>>> fitted = fitted.fit(X, y)
>>> isinstance(model(fitted, X), str), complexity(fitted) == fitted.complexity_
(True, True)
"""

from __future__ import annotations

import keyword

import numpy as np
import sympy
from sklearn.utils.validation import check_is_fitted

from symid.expr import resolve_abs
from symid.sr import SNGPRegressor

__all__ = ["complexity", "est", "eval_kwargs", "hyper_params", "model"]

FUNCTIONS = ("+", "-", "*", "/", "sin", "cos", "exp", "log", "sqrt", "tanh")
"""Function set of the entry (the functions of the Feynman equations but ``arcsin``, which
symid does not have); ``/``, ``log`` and ``sqrt`` are protected (see
:data:`symid.expr.FUNCTIONS`), and their SymPy forms (``log(Abs(a))``,
``sqrt(Abs(a))``) agree with the numeric ones wherever the protection is off."""

est = SNGPRegressor(
    functions=FUNCTIONS,
    n_features=10,
    max_depth=7,
    population_size=500,
    # n_epochs and patience: the defaults (the run stops when its front stalls)
    epoch_length=1000,
    n_restarts=4,
    n_jobs=1,               # SRBench gives a job one core
    time_limit=1200.0,      # seconds for the whole fit (4 restarts)
    round_constants=True,   # the laws' constants are round: 0.05, not 0.0501
    # y = sqrt(S), 1/sqrt(S), 1/S or exp(S) with S a sum of small terms
    target_transforms=("square", "inverse_square", "inverse", "log"),
)
"""The regressor SRBench fits (SRBench sets ``random_state`` itself)."""

hyper_params = [
    {"n_features": [5], "max_depth": [5]},
    {"n_features": [10], "max_depth": [7]},
    {"n_features": [10], "max_depth": [5], "population_size": [1000]},
]
"""Grid of SRBench's hyper-parameter tuning: small and shallow, the default, wide."""

eval_kwargs = {"scale_x": False, "scale_y": False}
"""No standardisation: least squares supplies the scale and offset of ``y`` anyway,
and unscaled inputs keep the model in the problem's own variables, the ones the
true model of a ground-truth problem is written in."""


def model(est, X=None) -> str:
    """The fitted model as a SymPy-compatible string (SRBench's ``model``).

    Parameters
    ----------
    est : fitted symid estimator
        Any estimator whose ``model_`` is a :class:`~symid.expr.LinearModel`.
    X : DataFrame or array, optional
        The training rows.  When given, an ``Abs`` whose argument keeps one sign on
        every row is dropped (:func:`symid.expr.resolve_abs`: the protected
        ``sqrt(Abs(a))`` is ``sqrt(a)`` there), and a DataFrame's columns rename the
        model's variables, by position (SRBench's convention: the i-th training column
        is the i-th variable); an array or ``None`` keeps the model's own names (the
        training DataFrame's columns, or ``x0, x1, ...``).

    Returns
    -------
    str
        E.g. ``"1.0*x + 0.05*vf*cos(phi)"``; protected functions appear as their
        SymPy forms (``log(Abs(a))``, ``sqrt(Abs(a))``), numbers at 15 significant
        digits.

    Raises
    ------
    ValueError
        If ``X`` has a different number of columns from the model's variables, or a
        column name is not a plain identifier (the string would not read back).
        A nonnumeric ``X`` raises NumPy's error.
    """
    check_is_fitted(est, "model_")
    fitted = est.model_
    expr = fitted.sympy()
    if X is not None:       # sqrt(Abs(a)) is sqrt(a) where a > 0 on every row of X
        values = np.asarray(X, dtype=float)
        if values.ndim != 2 or values.shape[1] != len(fitted.variables):
            n = values.shape[1] if values.ndim == 2 else 0
            raise ValueError(f"X has {n} columns (shape {values.shape}), the model has "
                             f"{len(fitted.variables)} variables {list(fitted.variables)}")
        expr = resolve_abs(expr, values, fitted.variables)
    columns = getattr(X, "columns", None)
    if columns is not None:
        if len(columns) != len(fitted.variables):
            raise ValueError(f"X has {len(columns)} columns, the model has "
                             f"{len(fitted.variables)} variables {list(fitted.variables)}")
        _check_column_names(columns)
        symbols = {s.name: s for s in expr.free_symbols}
        renames = {symbols[v]: sympy.Symbol(str(c))
                   for v, c in zip(fitted.variables, columns, strict=True) if v in symbols}
        expr = expr.xreplace(renames)
    return sympy.sstr(expr)


def _check_column_names(columns) -> None:
    """Refuse a column name that is not a plain identifier: SRBench reads the model
    string with ``sympy.parse_expr``, which would misread it or run it as code."""
    for c in columns:
        name = str(c)
        if not name.isidentifier() or keyword.iskeyword(name) or name.startswith("__"):
            raise ValueError(f"column name {name!r} is not a plain identifier; SRBench "
                             "parses the model string, so rename the column (e.g. with "
                             "symid.expr.sanitize_names)")


def complexity(est) -> int:
    """Size of the fitted model: the number of nodes of its feature trees (``complexity_``)."""
    check_is_fitted(est, "model_")
    return int(est.complexity_)
