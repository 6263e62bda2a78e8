"""``IterativeSelection``: the algorithm "Model Learning with Sample Selection" of Derner et al.

Input: a sample-selection method, a buffer, a test set, ``n0``, ``n_s``, ``n_i``, ``n_r``::

    TrainingSet <- the first n0 samples of Buffer;  Buffer <- Buffer minus them
    repeat  (i = 1, 2, ...)
        for each state variable
            run n_r instances of SR on TrainingSet          -> models f_r
            f* <- the f_r with the lowest RMSE on TestSet
            S  <- n_s samples of Buffer chosen by the method (model set: the f_r)
            TrainingSet <- TrainingSet + S;  Buffer <- Buffer minus S
    until i = n_i or the model-quality target is met

The inner loop is per state variable, literally: each variable's method picks ``n_s``
samples, and a sample is a whole transition ``(x_k, u_k) -> x_{k+1}``, so a sample chosen
for ``x`` also trains ``y`` and ``phi`` (the variables after ``x`` in the same iteration
already see it).  A training set therefore grows by ``n_s * n_variables`` per iteration.
For the same reason a sample that an outlier-aware method refuses for one variable is
withheld from the other variables' methods until that variable's next judgement.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np
import pandas as pd
from sklearn.base import BaseEstimator

from symid._utils._params import Interval, check_params
from symid._utils._random import check_random_state
from symid._utils._validation import check_finite, check_numeric_columns
from symid.sampling._base import SelectionMethod
from symid.sampling._history import SelectionHistory, SelectionStep
from symid.sampling._methods import PERMIT, MaxVariance, OutputCoverage, Random, Sequential
from symid.sampling._parallel import FIT_STREAM, SELECT_STREAM, fit_model_set, seed_of
from symid.sampling._robust import RobustPERMIT
from symid.sr import SNGPRegressor

METHODS = {"sequential": Sequential, "random": Random, "variance": MaxVariance,
           "coverage": OutputCoverage, "permit": PERMIT, "robust-permit": RobustPERMIT}
"""Names of the selection methods (``IterativeSelection(method="permit")``)."""

DEFAULT_SR = {"n_features": 4, "max_depth": 5, "population_size": 100, "n_epochs": 4,
              "epoch_length": 250, "n_jobs": 1}
"""Settings of the default regressor: a small, fast SNGP (about 10-20 ms a fit)."""


def make_method(method) -> SelectionMethod:
    """A :class:`SelectionMethod` from an instance or a name of :data:`METHODS`."""
    if isinstance(method, SelectionMethod):
        return method
    if isinstance(method, str) and method in METHODS:
        return METHODS[method]()
    raise ValueError(f"unknown selection method {method!r}; give a SelectionMethod or one "
                     f"of {list(METHODS)}")


def _check_method(value):
    try:
        make_method(value)
    except ValueError:
        return f"must be a SelectionMethod or one of {list(METHODS)}"
    return None


def _check_regressor(value):
    if value is None or (hasattr(value, "fit") and hasattr(value, "predict")
                         and hasattr(value, "get_params")):
        return None
    return "must be None or a scikit-learn regressor (fit, predict, get_params)"


def _check_target(value):
    if value is None:
        return None
    values = value.values() if isinstance(value, dict) else [value]
    if all(Interval(float, 0.0, None, closed="neither").accepts(v) for v in values):
        return None
    return "must be None, a positive number or a dict of variable -> positive number"


class IterativeSelection(BaseEstimator):
    """Learn a model of every state variable from a few informative buffer samples.

    Parameters
    ----------
    method : SelectionMethod or str, default="permit"
        The sample-selection method, or a name of :data:`METHODS`.
    regressor : scikit-learn regressor, optional
        Cloned ``n_r`` times per variable and iteration, each clone seeded through
        ``random_state`` when it has one.  Default: ``SNGPRegressor(**DEFAULT_SR)``.
    n0 : int, default=5
        Initial training-set size: the first ``n0`` usable buffer samples.
    n_s : int, default=1
        Samples each variable's method moves to the training set per iteration.
    n_i : int, default=20
        Maximum number of iterations.
    n_r : int, default=10
        SR instances (models) per variable and iteration.
    target_rmse : float or dict of str to float, optional
        Stop when every variable's best test RMSE is at most its target (a dict may
        name only some variables; the others have no target).
    n_jobs : int, optional
        Worker processes (joblib) fitting the ``n_r`` models; ``-1`` all cores.
    client : dask.distributed.Client, optional
        Fit the models on this Dask cluster instead.
    random_state : int, Generator or None
        The result does not depend on ``n_jobs`` or ``client``.

    Attributes
    ----------
    history_ : SelectionHistory
    models_ : dict of str to regressor
        Each variable's best model ``f*`` of the last iteration.
    model_sets_ : dict of str to list
        Each variable's ``n_r`` models of the last iteration.
    training_indices_ : ndarray of int
        Buffer positions of the final training set, in the order they were added.

    References
    ----------
    .. [1] E. Derner, J. Kubalik, R. Babuska, "Data-efficient model learning and
       control", slide "Model Learning with Sample Selection - Algorithm".

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from sklearn.linear_model import LinearRegression
    >>> rng = np.random.default_rng(0)
    >>> X = pd.DataFrame(rng.uniform(-1, 1, (60, 2)), columns=["x", "u"])
    >>> Y = pd.DataFrame({"x": X["x"] + 0.1 * X["u"]})
    >>> sel = IterativeSelection("permit", LinearRegression(), n0=3, n_i=4, n_r=2)
    >>> h = sel.fit(X[:40], Y[:40], X[40:], Y[40:]).history_
    >>> h.to_frame()["n_train"].tolist()
    [3, 4, 5, 6]
    """

    _parameter_constraints = {
        "method": _check_method,
        "regressor": _check_regressor,
        "n0": Interval(int, 1, None),
        "n_s": Interval(int, 1, None),
        "n_i": Interval(int, 1, None),
        "n_r": Interval(int, 1, None),
        "target_rmse": _check_target,
        "n_jobs": lambda v: None if v is None or (isinstance(v, int) and not isinstance(
            v, bool) and v != 0) else "must be None or a non-zero int (-1: all cores)",
    }

    def __init__(self, method="permit", regressor=None, n0=5, n_s=1, n_i=20, n_r=10,
                 target_rmse=None, n_jobs=None, client=None, random_state=None):
        self.method = method
        self.regressor = regressor
        self.n0 = n0
        self.n_s = n_s
        self.n_i = n_i
        self.n_r = n_r
        self.target_rmse = target_rmse
        self.n_jobs = n_jobs
        self.client = client
        self.random_state = random_state

    # ------------------------------------------------------------------ fit
    def fit(self, buffer_X, buffer_Y, test_X, test_Y):
        """Run the selection.

        Parameters
        ----------
        buffer_X : DataFrame or array-like of shape (n_buffer, n_features)
            Inputs of the buffer samples, e.g. ``x_k, u_k`` (``Dataset.transitions``).
        buffer_Y : DataFrame or array-like of shape (n_buffer, n_variables)
            Targets, one column per modelled variable, e.g. ``x_{k+1}``.  Rows with NaN
            or infinity in ``buffer_X`` or ``buffer_Y`` are skipped and counted.
        test_X : DataFrame or array-like of shape (n_test, n_features)
            Same columns as ``buffer_X`` (any order); no NaN.
        test_Y : DataFrame or array-like of shape (n_test, n_variables)
            Same columns as ``buffer_Y``; no NaN.

        Returns
        -------
        self : IterativeSelection
        """
        check_params(type(self).__name__, self.get_params(deep=False),
                     self._parameter_constraints)
        method = make_method(self.method)
        bX, bY, tX, tY = _check_data(buffer_X, buffer_Y, test_X, test_Y)
        variables = tuple(bY.columns)
        targets = _targets(self.target_rmse, variables)
        valid = np.isfinite(bX.to_numpy(float)).all(axis=1) & np.isfinite(
            bY.to_numpy(float)).all(axis=1)
        self._check_size(int(valid.sum()), int((~valid).sum()), len(variables))
        run = _Run(self, method, bX, bY, tX, tY, valid)
        start = time.perf_counter()
        stopped_by = run.loop(targets)
        self.history_ = SelectionHistory(
            tuple(run.steps), variables, tuple(run.initial), tuple(run.nan_rows), len(bX),
            stopped_by, time.perf_counter() - start)
        self.models_ = run.best
        self.model_sets_ = run.model_sets
        self.training_indices_ = np.asarray(self.history_.training_indices, dtype=int)
        return self

    def _check_size(self, n_valid: int, n_nan: int, n_variables: int) -> None:
        need = self.n0 + self.n_i * self.n_s * n_variables
        if n_valid < need:
            skipped = f" ({n_nan} row(s) with NaN skipped)" if n_nan else ""
            raise ValueError(
                f"IterativeSelection: the buffer has {n_valid} usable sample(s){skipped}; "
                f"n0 + n_i * n_s * n_variables = {self.n0} + {self.n_i} * {self.n_s} * "
                f"{n_variables} = {need} are needed")

    def _regressor(self):
        if self.regressor is not None:
            return self.regressor
        return SNGPRegressor(**DEFAULT_SR)


class _Run:
    """The mutable state of one ``fit``: training positions, steps, latest models."""

    def __init__(self, owner: IterativeSelection, method, bX, bY, tX, tY, valid):
        self.owner, self.method = owner, method
        self.bX, self.bY, self.tX, self.tY = bX, bY, tX, tY
        self.regressor = owner._regressor()
        self.entropy = int(check_random_state(owner.random_state).integers(0, 2**63 - 1))
        self.initial = np.flatnonzero(valid)[:owner.n0].tolist()
        self.nan_rows = np.flatnonzero(~valid).tolist()   # NaN in any column of the row
        self.train = list(self.initial)
        self.steps: list[SelectionStep] = []
        self.best: dict[str, object] = {}
        self.model_sets: dict[str, list] = {}
        self.refused: dict[str, set[int]] = {}

    def loop(self, targets: dict) -> str:
        with _pool(self.owner.n_jobs, self.owner.client) as parallel:
            for i in range(1, self.owner.n_i + 1):
                short = False
                for j, variable in enumerate(self.bY.columns):
                    step = self.step(i, j, variable, parallel)
                    self.steps.append(step)
                    short |= len(step.chosen) < self.owner.n_s
                last = self.steps[-len(self.bY.columns):]
                if targets and all(s.test_rmse <= targets.get(s.variable, np.inf)
                                   for s in last):
                    return "target"
                if short:
                    return "buffer"
        return "n_i"

    def step(self, i: int, j: int, variable: str, parallel) -> SelectionStep:
        o = self.owner
        n_train = len(self.train)
        X, y = self.bX.iloc[self.train], self.bY[variable].iloc[self.train]
        seeds = [seed_of(self.entropy, FIT_STREAM, i, j, r) for r in range(o.n_r)]
        t0 = time.perf_counter()
        fits = fit_model_set(self.regressor, seeds, X, y, self.tX, self.tY[variable],
                             parallel, o.client)
        t1 = time.perf_counter()
        rmse = np.array([f.test_rmse for f in fits])
        best = fits[int(np.argmin(rmse))].model
        models = [f.model for f in fits]
        # a transition another variable's method refused is withheld from this one too
        withheld = set().union(*(r for v, r in self.refused.items() if v != variable))
        sel = self.method.select(self.bX, self.bY[variable], o.n_s,
                                 exclude=sorted(withheld.union(self.train, self.nan_rows)),
                                 models=models, training_y=y.to_numpy(float),
                                 random_state=seed_of(self.entropy, SELECT_STREAM, i, j))
        t2 = time.perf_counter()
        self.train += sel.indices.tolist()
        self.refused[variable] = set(sel.refused.tolist())
        self.best[variable], self.model_sets[variable] = best, models
        return SelectionStep(i, variable, n_train, float(rmse.min()), float(np.median(rmse)),
                             tuple(sel.indices.tolist()), tuple(sel.refused.tolist()),
                             t1 - t0, t2 - t1, getattr(best, "equation_", None))


@contextmanager
def _pool(n_jobs, client):
    """A joblib pool kept open for the whole selection (``None``: in-process or Dask)."""
    if client is not None or n_jobs in (None, 1):
        yield None
        return
    from joblib import Parallel

    with Parallel(n_jobs=n_jobs) as parallel:
        yield parallel


# ------------------------------------------------------------------ input checks
def _frame(A, prefix: str, what: str) -> pd.DataFrame:
    if isinstance(A, pd.Series):
        A = A.to_frame()
    if isinstance(A, pd.DataFrame):
        check_numeric_columns(A, what)
        return A.set_axis([str(c) for c in A.columns], axis=1)
    arr = np.asarray(A, dtype=float)
    arr = arr[:, None] if arr.ndim == 1 else arr
    if arr.ndim != 2:
        raise ValueError(f"{what} must be 2-D (n_samples, n_columns), got shape {arr.shape}")
    return pd.DataFrame(arr, columns=[f"{prefix}{k}" for k in range(arr.shape[1])])


def _same_columns(test: pd.DataFrame, buffer: pd.DataFrame, what: str) -> pd.DataFrame:
    missing = [c for c in buffer.columns if c not in test.columns]
    extra = [c for c in test.columns if c not in buffer.columns]
    if missing or extra:
        parts = ([f"missing {missing}"] if missing else []) + (
            [f"extra {extra}"] if extra else [])
        raise ValueError(f"{what} has other variables than the buffer: "
                         + ", ".join(parts) + f" (buffer: {list(buffer.columns)})")
    return test[list(buffer.columns)]


def _check_data(buffer_X, buffer_Y, test_X, test_Y):
    bX, bY = _frame(buffer_X, "x", "buffer_X"), _frame(buffer_Y, "y", "buffer_Y")
    tX = _same_columns(_frame(test_X, "x", "test_X"), bX, "test_X")
    tY = _same_columns(_frame(test_Y, "y", "test_Y"), bY, "test_Y")
    for a, b, what in ((bX, bY, "buffer"), (tX, tY, "test set")):
        if len(a) != len(b):
            raise ValueError(f"the {what} has {len(a)} input row(s) but {len(b)} target row(s)")
    if len(tX) == 0:
        raise ValueError("the test set is empty")
    check_finite(tX, list(tX.columns), what="test_X")
    check_finite(tY, list(tY.columns), what="test_Y")
    return bX, bY, tX, tY


def _targets(target_rmse, variables) -> dict:
    if target_rmse is None:
        return {}
    if not isinstance(target_rmse, dict):
        return {v: float(target_rmse) for v in variables}
    unknown = sorted(set(target_rmse) - set(variables))
    if unknown:
        raise ValueError(f"IterativeSelection: target_rmse names unknown variable(s) "
                         f"{unknown}; the variables are {list(variables)}")
    return {str(k): float(v) for k, v in target_rmse.items()}
