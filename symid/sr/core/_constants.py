"""Constants tuned inside the features of a linear-in-features model (variable projection).

A model ``y = b0 + sum_i b_i F_i(x; theta)`` is linear in ``b`` and nonlinear in the
constants ``theta`` of its feature trees.  :func:`tune_constants` keeps ``b`` the exact
least-squares solution for every ``theta`` (on centred, equilibrated columns, SVD) and
optimises ``theta`` on the projected residual ``(I - P(theta)) y`` with SciPy's
trust-region reflective Levenberg--Marquardt (``least_squares(method="trf")``), Kaufman's
Jacobian ``-(I - P) (dF/dtheta) b`` built from exact derivative trees
(:func:`symid.expr.derivative`) that run in the same compiled evaluator as the features:
one call of the program gives the features, their derivatives and the guard values, with
no Python loop over samples.

A tuning is accepted only when it lowers the training RMSE, keeps every value finite, and
leaves every protected or branching operator (``/``, ``log``, ``sqrt``, ``sign``, ``exp``,
``tan``) on the same branch on every training row: a step that would switch one is
reported to the optimiser as non-finite, which shrinks its trust region.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares

from symid.expr import Expr, LinearModel, compile_trees, parse, plan_printing
from symid.sr.core._parametrised import Parametrised

MAX_CONSTANTS = 40
"""Most constants tuned at once (a model with more is returned as it is)."""
MAX_EVALUATIONS = 100
"""Default bound on the optimiser's evaluations of the model (each one program run)."""
BLOCK_EVALUATIONS = 8
"""Least evaluations a pass over one feature's constants may take."""
HUGE = 1e150
"""Feature values beyond this magnitude count as overflow."""
TERM_RATIO = 4.0
"""A tuning may not make the model's gross size, ``|b0| + sum_i |b_i F_i|`` on a training
row, larger than this many times the target's range (or largest magnitude), nor larger
than it was before if that is more: terms that cancel (``17*cos(0.18*x*y) - 17``) are not
created."""


@dataclass(frozen=True)
class TunedFeatures:
    """What :func:`tune_constants` returns.

    Attributes
    ----------
    features : tuple of Expr
        The feature trees, with the tuned constants (the given trees when not accepted).
    coefficients : ndarray of shape (n_features,)
    intercept : float
    rmse : float
        Training RMSE of this model (never above ``rmse_before``).
    rmse_before : float
        Training RMSE of the given features with least-squares coefficients.
    n_constants : int
        Constants that were free to move.
    n_evaluations : int
        Program runs the optimiser made.
    accepted : bool
        Whether the tuned constants were kept.
    reason : str
        ``"improved"``, ``"no constants"``, ``"too many constants"``, ``"not better"``,
        ``"not worth its constants"`` (the Bayesian information criterion, :func:`pays`),
        ``"non-finite"``, ``"branch switch"`` or ``"cancelling terms"``.
    constants : tuple of (float, float)
        ``(before, after)`` of each tuned constant, in tree order.
    """

    features: tuple[Expr, ...]
    coefficients: np.ndarray
    intercept: float
    rmse: float
    rmse_before: float
    n_constants: int = 0
    n_evaluations: int = 0
    accepted: bool = False
    reason: str = "no constants"
    constants: tuple = field(default=())


SPREAD_REL = 1e-9
"""A column whose standard deviation is below this fraction of its mean is a constant to
the least squares (coefficient 0): what varies is rounding, and a coefficient fitted to it
(``-4.4e13*exp(1e-15*x) + 4.4e13``) predicts differently on every evaluation."""


def stable_lstsq(F: np.ndarray, y: np.ndarray):
    """``(coef, b0, rmse, basis)``: least squares with intercept on centred, equilibrated
    columns; ``basis`` is an orthonormal basis of the centred columns' span (SVD).  A
    column that is constant to rounding (``SPREAD_REL``) gets coefficient 0."""
    n = y.shape[0]
    ym = float(np.mean(y))
    if F.shape[1] == 0:
        return np.zeros(0), ym, float(np.sqrt(np.mean((y - ym) ** 2))), np.zeros((n, 0))
    means = F.mean(axis=0)
    centred = F - means
    scale = np.sqrt(np.mean(centred**2, axis=0))
    flat = ~(scale > SPREAD_REL * np.abs(means))   # only rounding varies: a constant
    centred[:, flat] = 0.0
    scale[flat] = 1.0
    U, s, Vt = np.linalg.svd(centred / scale, full_matrices=False)
    keep = s > s[0] * max(F.shape) * np.finfo(float).eps if s.size and s[0] > 0 else s > 0
    U, s, Vt = U[:, keep], s[keep], Vt[keep]
    coef = (Vt.T @ ((U.T @ (y - ym)) / s)) / scale
    b0 = ym - float(means @ coef)
    rmse = float(np.sqrt(np.mean((y - b0 - F @ coef) ** 2)))
    return coef, b0, rmse, U


def tune_constants(features, X, y, variables, *, max_evaluations: int = MAX_EVALUATIONS,
                   max_constants: int = MAX_CONSTANTS, min_gain: float = 1e-9,
                   scale_arguments: bool = True, max_depth: int | None = None,
                   ) -> TunedFeatures:
    """Tune the constants inside ``features`` by variable projection.

    Parameters
    ----------
    features : sequence of Expr or str
        Feature trees ``F_i`` (text is parsed over ``variables``).
    X : array-like of shape (n_samples, n_variables)
        Inputs, columns in the order of ``variables``.
    y : array-like of shape (n_samples,)
        Target.
    variables : sequence of str
        Variable names.
    max_evaluations : int, default=100
        Bound on the optimiser's model evaluations (one compiled program run each: the
        features, their derivatives with respect to every constant and the guards),
        shared by a pass over each feature's constants (the other features' columns
        stay in the least squares) and a final joint pass.
    max_constants : int, default=40
        A model with more constants than this is returned as it is.
    min_gain : float, default=1e-9
        Relative RMSE decrease below which the tuning is not kept.
    scale_arguments : bool, default=True
        Also tune a scale inserted in the argument of every ``exp``, ``sin``, ``cos``,
        ``tan`` and ``tanh`` that depends on a variable (see
        :data:`symid.sr.core._parametrised.SCALED`).
    max_depth : int or None, default=None
        Deepest feature tree an inserted scale may make (a search's ``max_depth``).

    Returns
    -------
    TunedFeatures
        Never a higher training RMSE than least squares on the given features.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 3, 50)[:, None]
    >>> out = tune_constants(["exp(-(0.5*t))"], t, 2.0 * np.exp(-0.73 * t[:, 0]), ["t"])
    >>> out.reason, round(out.constants[0][1], 6)
    ('improved', 0.73)
    """
    features, X, y, variables = _check_inputs(features, X, y, variables, max_evaluations)
    coef, b0, rmse0, _ = stable_lstsq(_columns(features, X, variables), y)
    base = TunedFeatures(tuple(features), coef, b0, rmse0, rmse0)
    if rmse0 <= 1e-14 * max(float(np.std(y)), 1e-300):
        return base
    try:
        par = Parametrised(features, variables, scale_arguments, max_depth)
    except (RecursionError, ValueError):
        return base
    k = len(par.values)
    if k == 0 or k > max_constants:
        return _replace(base, n_constants=k, reason="no constants" if k == 0
                        else "too many constants")
    return _optimise(par, X, y, base, max_evaluations, min_gain)


def _optimise(par: Parametrised, X, y, base: TunedFeatures, max_evaluations, min_gain):
    """Block passes (the constants of one feature at a time, the others' columns still in
    the least squares), then one joint pass; each pass is kept only when it passes
    :func:`_verdict` and lowers the RMSE."""
    theta0 = np.asarray(par.values, dtype=float)
    problem = _Problem(par, X, y, theta0)
    start = problem.residual(theta0)
    if start is None:
        return _replace(base, n_constants=theta0.size, reason="non-finite")
    free = _identifiable(start[1], start[2], theta0)
    if free.size == 0:
        return _replace(base, reason="no constants")
    owners = problem.owner[free]
    blocks = [free[owners == i] for i in np.unique(owners)] if np.unique(owners).size > 1 else []
    share = max(BLOCK_EVALUATIONS, max_evaluations // (2 * max(len(blocks), 1)))
    theta, best, reason = theta0, None, "not better"
    for k, block in enumerate(blocks + [free]):
        left = max_evaluations - problem.n_calls
        if left < 1:
            break
        trial = _solve(problem, theta, block, left if k == len(blocks) else min(share, left))
        verdict, fit = _verdict(par, problem, X, y, trial)
        if verdict == "ok" and fit[2] < (base.rmse_before if best is None else best[2]) * (
                1.0 - min_gain):
            theta, best, reason = trial, fit, "improved"
        elif best is None:
            reason = "not better" if verdict == "ok" else verdict
    done = _replace(base, n_constants=int(free.size), n_evaluations=problem.n_calls)
    if best is None:
        return _replace(done, reason=reason)
    moved = tuple((float(theta0[j]), float(theta[j])) for j in free)
    if not pays(base.rmse_before, best[2], y.shape[0], moved):
        return _replace(done, reason="not worth its constants")
    return _replace(done, features=par.trees_at(theta), coefficients=best[0],
                    intercept=best[1], rmse=best[2], accepted=True, reason="improved",
                    constants=moved)


def pays(rmse_before: float, rmse_after: float, n: int, moved) -> bool:
    """Whether moving constants lowers the Bayesian information criterion: ``n *
    log(RSS_before / RSS_after)`` must exceed ``log(n)`` for each constant that moved
    (*ours*).  On noisy data a scale inserted into ``cos(x)`` lowers the RSS by about one
    part in ``n`` and is refused; a wrong constant set right (``exp(-0.5*t)`` to
    ``exp(-0.73*t)``) lowers it by far more."""
    k = sum(1 for a, b in moved if abs(b - a) > 1e-12 * max(abs(a), 1.0))
    if k == 0 or not rmse_before > 0:
        return True
    if not rmse_after > 0:
        return True
    return 2.0 * n * float(np.log(rmse_before / rmse_after)) > k * float(np.log(max(n, 2)))


def _solve(problem: _Problem, theta: np.ndarray, free: np.ndarray, budget: int) -> np.ndarray:
    """``theta`` with the constants ``free`` optimised (trust-region LM, ``budget`` runs)."""
    problem.theta0, problem.free = theta, free
    try:
        with np.errstate(all="ignore"):
            sol = least_squares(problem.fun, theta[free], jac=problem.jac, method="trf",
                                x_scale="jac", max_nfev=budget, ftol=1e-12, xtol=1e-12,
                                gtol=1e-12)
        return problem.full(sol.x)
    except (ValueError, np.linalg.LinAlgError):
        return theta


def _verdict(par: Parametrised, problem: _Problem, X, y, theta):
    """``("ok", (coef, b0, rmse))`` when the model at ``theta`` is acceptable, else the
    reason it is not and None."""
    F, G, _ = par.evaluate(X, theta)
    if not _finite(F):
        return "non-finite", None
    if not np.array_equal(par.codes(G), problem.codes0):
        return "branch switch", None
    coef, b0, rmse, _ = stable_lstsq(F, y)
    if not (np.isfinite(rmse) and np.all(np.isfinite(coef)) and np.isfinite(b0)):
        return "non-finite", None
    if _gross(F, coef, b0) > problem.term_cap:
        return "cancelling terms", None
    return "ok", (coef, b0, rmse)


def _identifiable(J: np.ndarray, raw: np.ndarray, theta0: np.ndarray,
                  rtol: float = 1e-7) -> np.ndarray:
    """Indices of constants whose projected Jacobian columns ``J`` are independent (modified
    Gram--Schmidt, relative to the norms ``raw`` of the columns before the projection on
    the features' complement), those other than +-1 first: ``1 + 0.5*x**2`` in a denominator tunes
    the ``0.5`` and keeps the ``1`` (scaling both changes nothing the coefficient does not
    absorb), and a constant that is only a scale of its feature stays as it is."""
    order = sorted(range(theta0.size), key=lambda j: (abs(abs(theta0[j]) - 1.0) < 1e-12, j))
    basis: list[np.ndarray] = []
    free = []
    for j in order:
        v = J[:, j].astype(float).copy()
        for q in basis:
            v -= (q @ v) * q
        norm = float(np.linalg.norm(v))
        if norm > rtol * raw[j] and norm > 0:
            basis.append(v / norm)
            free.append(j)
    return np.asarray(sorted(free), dtype=np.int64)


class _Problem:
    """The projected residual and its Kaufman Jacobian, from one program run per point."""

    def __init__(self, par: Parametrised, X, y, theta0):
        self.par, self.X, self.y = par, X, y
        self.owner = np.asarray(par.owner, dtype=np.int64)
        F0, G0, _ = par.evaluate(X, theta0)
        self.codes0 = par.codes(G0)
        self.term_cap = TERM_RATIO * max(float(np.ptp(y)), float(np.max(np.abs(y))), 1e-300)
        if _finite(F0):
            fit0 = stable_lstsq(F0, y)
            self.term_cap = max(self.term_cap, _gross(F0, fit0[0], fit0[1]))
        self.theta0 = np.asarray(theta0, dtype=float)
        self.free = np.arange(self.theta0.size)
        self.n_calls = 0
        self._key: bytes | None = None
        self._value: tuple | None = None

    def full(self, phi) -> np.ndarray:
        """All constants, the free ones set to ``phi``."""
        theta = self.theta0.copy()
        theta[self.free] = phi
        return theta

    def residual(self, theta):
        """``(r, J)`` at ``theta``, or None where a value is non-finite or a guard switches."""
        key = np.asarray(theta, dtype=float).tobytes()
        if key == self._key:
            return self._value
        self.n_calls += 1
        F, G, D = self.par.evaluate(self.X, np.asarray(theta, dtype=float))
        value = None
        if _finite(F) and np.array_equal(self.par.codes(G), self.codes0):
            coef, b0, _, U = stable_lstsq(F, self.y)
            if np.all(np.isfinite(coef)) and _gross(F, coef, b0) <= self.term_cap:
                r = self.y - b0 - F @ coef
                dA = np.where(np.isfinite(D), D, 0.0) * coef[self.owner]
                dA -= dA.mean(axis=0)
                J = -(dA - U @ (U.T @ dA))
                value = (r, np.where(np.isfinite(J), J, 0.0), np.linalg.norm(dA, axis=0))
        self._key, self._value = key, value
        return value

    def fun(self, phi):
        value = self.residual(self.full(phi))
        return np.full(self.y.shape[0], np.nan) if value is None else value[0]

    def jac(self, phi):
        value = self.residual(self.full(phi))
        if value is None:
            return np.zeros((self.y.shape[0], phi.shape[0]))
        return value[1][:, self.free]


def _gross(F: np.ndarray, coef: np.ndarray, b0: float) -> float:
    """``max over rows of |b0| + sum_i |b_i F_i|``: the model's size before its terms
    cancel (``17*cos(0.18*x*y) - 17`` is 34 where it predicts 0)."""
    if F.shape[1] == 0:
        return abs(b0)
    return abs(b0) + float(np.max(np.abs(F * coef).sum(axis=1)))


def _finite(F: np.ndarray) -> bool:
    return bool(np.all(np.abs(F) < HUGE))


def _replace(base: TunedFeatures, **changes) -> TunedFeatures:
    from dataclasses import replace

    return replace(base, **changes)


def _columns(features, X, variables) -> np.ndarray:
    if not features:
        return np.empty((X.shape[0], 0))
    with np.errstate(all="ignore"):
        return compile_trees(features, variables).evaluate(X).T


def _check_inputs(features, X, y, variables, max_evaluations):
    """Parsed features and checked arrays; a ``ValueError`` names what is wrong."""
    if isinstance(variables, str) or not all(isinstance(v, str) for v in variables):
        raise ValueError("variables must be a sequence of names (str)")
    variables = list(variables)
    if isinstance(features, (str, Expr)):
        raise ValueError("features must be a sequence of trees or expressions, not one")
    features = [f if isinstance(f, Expr) else parse(str(f), variables, what=f"feature {i + 1}")
                for i, f in enumerate(features)]
    X = np.asarray(X, dtype=float)
    y = np.asarray(y, dtype=float)
    if X.ndim != 2 or X.shape[1] != len(variables):
        raise ValueError(f"X must have shape (n_samples, {len(variables)}) for variables "
                         f"{variables}, got {X.shape}")
    if y.ndim != 1 or y.shape[0] != X.shape[0]:
        raise ValueError(f"y must have shape ({X.shape[0]},), got {y.shape}")
    for name, arr in (("X", X), ("y", y)):
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            raise ValueError(f"{name} has a non-finite value at row {int(bad[0][0])}"
                             + (f", column {variables[int(bad[0][1])]!r}" if arr.ndim == 2
                                else ""))
    if not isinstance(max_evaluations, (int, np.integer)) or max_evaluations < 1:
        raise ValueError(f"max_evaluations must be a positive integer, got {max_evaluations!r}")
    return features, np.ascontiguousarray(X), y, variables


def tune_model(model: LinearModel, X, y, **options) -> LinearModel:
    """``model`` with the constants inside its features tuned on ``X, y``.

    The coefficients and intercept are refitted by least squares; the model's metadata
    gains ``"constants_tuned"`` (RMSE before and after, constants moved), and its printing
    is planned on ``X, y``.  When the tuning does not lower the training RMSE (or would
    switch a protected operator's branch, or overflow), ``model`` itself is returned.

    Parameters
    ----------
    model : LinearModel
    X : array-like of shape (n_samples, n_variables) or DataFrame
        Training inputs (a DataFrame is matched by column name).
    y : array-like of shape (n_samples,)
    **options
        Passed to :func:`tune_constants`.
    """
    if not isinstance(model, LinearModel):
        raise ValueError(f"model must be a LinearModel, got {type(model).__name__}")
    X = model._as_matrix(X)
    y = np.asarray(y, dtype=float).reshape(-1)
    own = float(np.sqrt(np.mean((y - model.predict(X)) ** 2))) if y.shape[0] == X.shape[0] \
        else np.inf
    out = tune_constants(model.features, X, y, model.variables, **options)
    if not out.accepted or not out.rmse < own:
        return model
    meta = dict(model.metadata)
    meta["constants_tuned"] = {"rmse_before": own, "rmse_after": out.rmse,
                               "n_constants": out.n_constants,
                               "n_evaluations": out.n_evaluations}
    tuned = LinearModel(out.intercept, out.coefficients, out.features, model.variables,
                        target=model.target, units=model.units, metadata=meta)
    plan_printing(tuned, X, y)
    return tuned
