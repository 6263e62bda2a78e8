"""Adapters of the learners compared by the peer benchmark, behind one tiny interface.

``PEERS[name].fit(X, y, budget_s, seed, variables=..., X_test=...)`` returns a
:class:`Result`: the model as text SymPy parses (over the variable names), its size,
its predictions on ``X_test``, the wall time of the fit and a status (``"ok"`` or
``"crashed"``; the runner adds ``"timeout"``, ``"overrun"`` and ``"skipped"``).  An
exception inside a fit is recorded, never raised.  A peer whose package is missing
reports it through :meth:`Peer.available` and the runner skips it with one line.

Size
----
``Result.size`` is the same measure for every peer: the number of nodes of the
model's SymPy expression (``sympy.preorder_traversal``, operators, symbols and
numbers each one node) after dropping numbers below ``1e-10`` times the largest one
(least-squares debris such as ``1e-17 cos(y)``).  ``Result.native_size`` is the
peer's own count: symid's ``complexity_`` (nodes of the feature trees), Operon's
tree length (scaling nodes included), gplearn's ``length_`` (before the unscaling
of the target), PySINDy's number of non-zero terms.

Settings (what a fair user would choose, same wall-time budget ``B`` per run)
----------------------------------------------------------------------------
``symid-sngp``
    ``symid.SNGPRegressor`` defaults (functions ``+ - * / sin cos sign``, 10 features,
    depth 7, 400 nodes, 30 epochs x 1000 generations) with ``time_limit=B``,
    ``n_jobs=1``, ``random_state=seed``; fitted on a DataFrame so the model is
    over the variable names.  Model: ``model_.sympy()``; native size ``complexity_``.
``symid-sngp-budget``
    The same with ``n_epochs=10**6``: the defaults end in well under a second on
    these problems, so this variant keeps searching (a stalled run restarts at an
    epoch boundary) until ``time_limit=B``, and spends the budget the other peers
    spend.
``symid-sngp-auto``, ``symid-mggp-auto``
    The same engines with the model size chosen on held-out rows
    (``n_features="auto"``, ``max_genes="auto"``: sizes 1, 2, 3, 5, 10 fitted on three
    quarters of the rows, the smallest within 10 % of the best held-out RMSE refitted
    on all rows; ``time_limit`` shared out between the six searches).
``symid-mggp``
    ``symid.MGGPRegressor`` defaults (4 genes, depth 4, population 500, 100
    generations) with ``time_limit=B``, ``n_jobs=1``, ``random_state=seed``.
``symid-bosngp``
    ``symid.BOSNGPRegressor`` plain (``prior=None``: no prior knowledge, so it runs as
    bi-objective SNGP on error and complexity), defaults, ``time_limit=B``.
``symid-srbench``
    symid's SRBench entry, ``symid.srbench.est`` (functions ``+ - * / sin cos exp log
    sqrt tanh``, 10 features, depth 7, 500 nodes, 4 restarts sharing the budget, the four
    target transforms, rounded constants), with ``time_limit=B``, ``n_jobs=1``,
    ``random_state=seed``; its model is ``symid.srbench.model``'s: an ``Abs`` whose
    argument keeps its sign on the training rows is dropped.
``symid-srbench-units``
    ``symid-srbench`` given the problem's physical units (Feynman: the unit table of
    ``feynman_units.py``): ``fit(X, y, units=...)`` searches the dimensionless groups of
    the inputs and multiplies by a product of their powers with the target's unit.
    Problems without units are ``crashed`` runs for it.
``operon-srbench``
    ``operon`` with the same primitives as ``symid-srbench``:
    ``add,sub,mul,div,sin,cos,exp,log,sqrt,tanh,constant,variable``.
``operon``, ``operon-mo``
    ``pyoperon.sklearn.SymbolicRegressor`` with ``allowed_symbols =
    "add,sub,mul,div,sin,cos,constant,variable"`` (Operon's default plus sin and
    cos, the robots' trigonometry; Operon has no ``sign`` primitive, so dry friction is
    out of its reach, as it is of PySINDy's generic library), ``optimizer_iterations=5``
    (Levenberg-Marquardt coefficient tuning, inside the 0-10 that SRBench's Operon
    tunes), ``population_size=1000``, the budget as the limit that ends the run:
    ``max_time=max(1, int(B))`` (whole seconds), ``generations = max(100, 20 B)``
    (about twice the rate measured on the robots, so the time limit, not the count,
    normally ends the run) and no evaluation cap (pyoperon's default ``max_evaluations
    = 1e6`` ends a run after about 100 generations, 7-10 s, whatever the budget),
    otherwise the defaults (``max_length=50``, tournament 5, ``epsilon=1e-5``),
    ``n_threads=1``, ``random_state=seed``.  Single-objective: ``objectives=["r2"]``;
    multi-objective: ``objectives=["r2", "length"]`` (NSGA-II, SRBench's Operon
    objectives) with the final model chosen on the front by the Bayesian information
    criterion (``model_selection_criterion="bayesian_information_criterion"``).
    pyoperon's default choice, minimum description length, needs the noise standard
    deviation (``uncertainty``, documented as required for MDL, default 1): with the
    default, the codelength's likelihood term (residuals over ``sigma = 1``) is
    negligible on targets of spread ~1 and MDL picks ``a*x + b``, whatever the front
    holds.  That was the harness's setting until 2026-12-21, and why it reported
    Operon MO recovering 3/36 robot problems.  Model:
    ``get_model_string(model_, 12, names)``; native size: ``model_.Length``.
``gplearn``
    ``gplearn.genetic.SymbolicRegressor`` with ``function_set = (add, sub, mul, div,
    sin, cos)``, ``metric="mse"``, ``parsimony_coefficient=0.001`` on the target
    standardised to zero mean and unit variance (so the parsimony pressure does not
    depend on the target's units; the model is unscaled afterwards), otherwise the
    defaults (population 1000, tournament 20, ``const_range=(-1, 1)``).  gplearn has
    no time limit: generations are added one at a time by ``warm_start=True`` while
    the next one is expected to end within ``B`` (at most 1000).  Model: the
    ``_program`` string, read with ``add/sub/mul/div/sin/cos`` as SymPy operations;
    ``div`` (gplearn's protected division) is read as plain ``a/b``, as SRBench reads it
    and as symid prints its own protected division; predictions come from gplearn.
``sindy``, ``sindy-hand``
    PySINDy's ``STLSQ`` on a feature library's output (static regression: the target
    is given, nothing is differentiated).  Generic: ``GeneralizedLibrary(
    [PolynomialLibrary(degree=3), FourierLibrary(n_frequencies=1)])``; hand-picked
    ("best case"): a ``CustomLibrary`` of the problem's hand-picked terms
    (``Problem.library``: the true model's terms and a few distractors) plus a
    bias.  The columns are scaled to unit RMS and the target to unit variance
    before STLSQ (so the threshold is a fraction of the target's spread); the
    threshold is chosen from ``(1e-4, 1e-3, 1e-2, 3e-2, 0.1)`` by 5-fold
    cross-validated RMSE (the sparsest within 1 % of the best), ``alpha=0.05``,
    ``unbias=True``, then refitted on all the training data.  Not time-limited (a
    fit takes well under a second).
``pysr``
    Listed and skipped: PySR needs Julia at first import, and this machine is
    offline.
"""

from __future__ import annotations

import importlib.util
import re
import time
import traceback
from dataclasses import dataclass, field

import numpy as np
import sympy

DEBRIS = 1e-10
UNLIMITED_EPOCHS = 10 ** 6
GPLEARN_MAX_GENERATIONS = 1000
SINDY_THRESHOLDS = (1e-4, 1e-3, 1e-2, 3e-2, 0.1)
SINDY_FOLDS = 5
OPERON_POPULATION = 1000
OPERON_LOCAL_ITERATIONS = 5
OPERON_GENERATIONS_PER_S = 20
OPERON_MIN_GENERATIONS = 100
#: no evaluation cap (pyoperon's default, 1e6, ends a run at ~100 generations)
OPERON_UNLIMITED_EVALUATIONS = 2 ** 62


@dataclass
class Result:
    """What one fit produced."""

    status: str
    wall_s: float = float("nan")
    model: str | None = None
    size: int | None = None
    native_size: float | None = None
    y_pred: np.ndarray | None = None
    error: str = ""
    info: dict = field(default_factory=dict)


def _symbols(variables):
    return {v: sympy.Symbol(v, real=True) for v in variables}


def clean(expr: sympy.Expr) -> sympy.Expr:
    """``expr`` without numbers below ``DEBRIS`` times its largest number."""
    floats = [f for f in expr.atoms(sympy.Number) if f.is_finite]
    largest = max((abs(float(f)) for f in floats), default=0.0)
    if largest == 0.0:
        return expr
    tiny = {f: sympy.Integer(0) for f in floats
            if isinstance(f, sympy.Float) and abs(float(f)) <= DEBRIS * largest}
    return expr.xreplace(tiny) if tiny else expr


def expr_size(expr: sympy.Expr) -> int:
    """Nodes of a SymPy expression tree (the benchmark's common size)."""
    return sum(1 for _ in sympy.preorder_traversal(expr))


def parse_model(text: str, variables, extra: dict | None = None) -> sympy.Expr:
    """A model's text as SymPy over real symbols named like ``variables``."""
    local = dict(_symbols(variables))
    local.update(extra or {})
    return sympy.sympify(text, locals=local)


def lambdify_model(text: str, variables):
    """``f(X) -> y`` from a model's text (the check that a model string is usable)."""
    syms = _symbols(variables)
    fn = sympy.lambdify([syms[v] for v in variables], parse_model(text, variables), "numpy")

    def predict(X):
        with np.errstate(all="ignore"):
            out = fn(*np.asarray(X, dtype=float).T)
        return np.broadcast_to(np.asarray(out, dtype=float), (len(X),)).copy()
    return predict


_WARM: set[str] = set()


class Peer:
    """One learner: ``name``, the modules it needs, and ``_fit``."""

    name = ""
    modules: tuple[str, ...] = ()
    family = ""
    skip_reason: str | None = None

    def available(self) -> tuple[bool, str]:
        """``(True, "")`` or ``(False, why)`` (a one-line notice for the runner)."""
        if self.skip_reason:
            return False, self.skip_reason
        for module in self.modules:
            if importlib.util.find_spec(module) is None:
                return False, f"{module} is not installed (pip install -e \".[bench]\")"
        return True, ""

    def warm_up(self) -> None:
        """Import the peer's modules (and compile what it compiles) before any timed
        fit, so a forked run does not pay for it inside its wall time."""
        if self.name in _WARM:
            return
        for module in self.modules:
            importlib.import_module(module)
        self._warm_up()
        _WARM.add(self.name)

    def _warm_up(self) -> None:
        pass

    #: whether the peer reads the problem's physical units (``fit(..., units=...)``)
    uses_units = False

    def fit(self, X, y, budget_s: float, seed: int, *, variables, X_test,
            library=(), units=None) -> Result:
        """Fit on ``(X, y)`` within ``budget_s`` seconds; predictions on ``X_test``.
        ``units`` (variables and ``"y"`` to unit text) reach peers that use them."""
        variables = tuple(variables)
        start = time.perf_counter()
        try:
            if self.uses_units and units is None:
                raise ValueError(f"{self.name} needs the problem's units; it has none")
            extra = {"units": units} if self.uses_units else {}
            predict, expr, native = self._fit(np.array(X, dtype=float),
                                              np.array(y, dtype=float), float(budget_s),
                                              int(seed), variables, tuple(library), **extra)
            wall = time.perf_counter() - start
            expr = clean(sympy.sympify(expr))
            with np.errstate(all="ignore"):
                y_pred = np.asarray(predict(np.array(X_test, dtype=float)),
                                    dtype=float).reshape(-1)
            return Result("ok", wall, str(expr), expr_size(expr), native, y_pred)
        except Exception as exc:  # a crash is a result, not an error
            text = " ".join("".join(traceback.format_exception_only(type(exc), exc)).split())
            return Result("crashed", time.perf_counter() - start, error=text[:300])

    def _fit(self, X, y, budget, seed, variables, library):
        """Returns ``(predict(X_test) -> y, sympy expression, native size)``."""
        raise NotImplementedError


# ----------------------------------------------------------------------------- symid
class _SymidPeer(Peer):
    modules = ("symid",)
    family = "symid"
    estimator = ""
    #: settings on top of the estimator's defaults
    params: dict = {}
    #: the model as ``symid.srbench.model`` gives it: an ``Abs`` whose argument keeps its
    #: sign on the training rows dropped
    resolve_abs = False

    def make(self, budget, seed):
        import symid

        cls = getattr(symid, self.estimator)
        return cls(time_limit=budget, random_state=seed, n_jobs=1, **self.params)

    def _warm_up(self) -> None:
        # loads numba's cached kernels (about 0.4 s a process), which forked runs inherit:
        # a noisy fit long enough to pass through the tuning and the front's paths too
        rng = np.random.default_rng(0)
        X = rng.uniform(-1, 1, size=(300, 2))
        y = X[:, 0] * np.cos(X[:, 1]) / (1.5 + X[:, 0]) + 0.01 * rng.standard_normal(300)
        extra = {"units": {"a": "1", "b": "1", "y": "1"}} if self.uses_units else {}
        self._fit(X, y, 1.0, 0, ("a", "b"), (), **extra)

    def _fit(self, X, y, budget, seed, variables, library, units=None):
        import pandas as pd

        extra = {} if units is None else {"units": units}
        est = self.make(budget, seed).fit(pd.DataFrame(X, columns=list(variables)),
                                          pd.Series(y, name="y"), **extra)

        def predict(Xt):
            return est.predict(pd.DataFrame(Xt, columns=list(variables)))
        model = est.model_.sympy()
        if self.resolve_abs:
            from symid.expr import resolve_abs

            model = resolve_abs(model, X, list(variables))
        return predict, model, est.complexity_


class SymidSNGP(_SymidPeer):
    name = "symid-sngp"
    estimator = "SNGPRegressor"


class SymidSNGPBudget(_SymidPeer):
    """SNGP that uses the whole budget: unlimited epochs, stopped by ``time_limit``."""

    name = "symid-sngp-budget"
    estimator = "SNGPRegressor"
    params = {"n_epochs": UNLIMITED_EPOCHS}


class SymidMGGP(_SymidPeer):
    name = "symid-mggp"
    estimator = "MGGPRegressor"


class SymidSNGPAuto(_SymidPeer):
    """SNGP with the number of features chosen on held-out rows (``n_features="auto"``)."""

    name = "symid-sngp-auto"
    estimator = "SNGPRegressor"
    params = {"n_features": "auto"}


class SymidMGGPAuto(_SymidPeer):
    """MGGP with the number of genes chosen on held-out rows (``max_genes="auto"``)."""

    name = "symid-mggp-auto"
    estimator = "MGGPRegressor"
    params = {"max_genes": "auto"}


class SymidBOSNGP(_SymidPeer):
    name = "symid-bosngp"
    estimator = "BOSNGPRegressor"


class SymidSRBench(_SymidPeer):
    """symid's SRBench entry (:mod:`symid.srbench`): its estimator with ``time_limit=B``."""

    name = "symid-srbench"
    resolve_abs = True
    estimator = "SNGPRegressor"

    def make(self, budget, seed):
        from sklearn.base import clone

        from symid.srbench import est

        return clone(est).set_params(time_limit=budget, random_state=seed, n_jobs=1)


# ----------------------------------------------------------------------------- Operon
def operon_generations(budget: float) -> int:
    """Operon's generation limit for a budget: :data:`OPERON_GENERATIONS_PER_S` per
    second, at least :data:`OPERON_MIN_GENERATIONS` (the time limit normally ends the run
    first)."""
    return max(OPERON_MIN_GENERATIONS, int(np.ceil(OPERON_GENERATIONS_PER_S * budget)))


class Operon(Peer):
    name = "operon"
    modules = ("pyoperon",)
    family = "operon"
    objectives = ("r2",)
    symbols = "add,sub,mul,div,sin,cos,constant,variable"
    #: final choice on the front (a single-objective front is one model: pyoperon's default)
    selection = "minimum_description_length"

    def settings(self, budget: float, seed: int) -> dict:
        """The ``SymbolicRegressor`` keywords of one run."""
        return {"allowed_symbols": self.symbols, "objectives": list(self.objectives),
                "optimizer_iterations": OPERON_LOCAL_ITERATIONS,
                "population_size": OPERON_POPULATION,
                "generations": operon_generations(budget),
                "max_evaluations": OPERON_UNLIMITED_EVALUATIONS,
                "max_time": max(1, int(budget)),
                "model_selection_criterion": self.selection,
                "n_threads": 1, "random_state": seed}

    def _fit(self, X, y, budget, seed, variables, library):
        from pyoperon.sklearn import SymbolicRegressor

        est = SymbolicRegressor(**self.settings(budget, seed))
        est.fit(X, y)
        text = est.get_model_string(est.model_, 12, list(variables))
        return est.predict, parse_model(text, variables), int(est.model_.Length)


class SymidSRBenchUnits(SymidSRBench):
    """symid's SRBench entry with the problem's physical units (``fit(..., units=...)``):
    the search runs in the dimensionless groups of the inputs."""

    name = "symid-srbench-units"
    uses_units = True


class OperonSRBench(Operon):
    """Operon with the primitives of symid's SRBench entry (``+ - * / sin cos exp log
    sqrt tanh``), those of the Feynman equations but ``arcsin``."""

    name = "operon-srbench"
    symbols = "add,sub,mul,div,sin,cos,exp,log,sqrt,tanh,constant,variable"


class OperonMO(Operon):
    """NSGA-II on (R^2, length); the final model is the front's smallest BIC."""

    name = "operon-mo"
    objectives = ("r2", "length")
    selection = "bayesian_information_criterion"


# ----------------------------------------------------------------------------- gplearn
def _gplearn_locals():
    return {"add": lambda a, b: a + b, "sub": lambda a, b: a - b,
            "mul": lambda a, b: a * b, "div": lambda a, b: a / b,
            "sin": sympy.sin, "cos": sympy.cos, "neg": lambda a: -a}


class GPLearn(Peer):
    name = "gplearn"
    modules = ("gplearn",)
    family = "gplearn"
    parsimony = 0.001

    def _fit(self, X, y, budget, seed, variables, library):
        from gplearn.genetic import SymbolicRegressor

        mu, sd = float(np.mean(y)), float(np.std(y))
        sd = sd if sd > 0 else 1.0
        # gplearn's own names must be identifiers it prints back verbatim
        est = SymbolicRegressor(function_set=("add", "sub", "mul", "div", "sin", "cos"),
                                metric="mse", parsimony_coefficient=self.parsimony,
                                feature_names=list(variables), random_state=seed,
                                warm_start=True, generations=1)
        start = time.perf_counter()
        generations = 0
        while True:
            generations += 1
            est.set_params(generations=generations)
            est.fit(X, (y - mu) / sd)
            spent = time.perf_counter() - start
            if (generations >= GPLEARN_MAX_GENERATIONS
                    or spent + spent / generations > budget):
                break
        program = est._program
        body = parse_model(str(program), variables, _gplearn_locals())
        expr = sympy.Float(mu) + sympy.Float(sd) * body

        def predict(Xt):
            return mu + sd * est.predict(Xt)
        return predict, expr, int(program.length_)


# ----------------------------------------------------------------------------- PySINDy
def _sindy_name(name: str) -> str:
    """A PySINDy feature name (``"x^2 y"``, ``"sin(1 x)"``) as SymPy text."""
    return re.sub(r"\s+", "*", name.strip().replace("^", "**"))


def _stlsq(Theta, y, threshold):
    import pysindy as ps

    opt = ps.STLSQ(threshold=threshold, alpha=0.05, unbias=True)
    opt.fit(Theta, y)
    return np.asarray(opt.coef_, dtype=float).reshape(-1)


def _folds(n, k, seed):
    order = np.random.default_rng(seed).permutation(n)
    return [order[i::k] for i in range(k)]


def sindy_regression(Theta, y, seed: int = 0):
    """STLSQ on library columns ``Theta``: threshold by cross-validation, then refit.

    Returns
    -------
    coef : ndarray of shape (n_columns,)
        Coefficients on the *unscaled* columns.
    threshold : float
    """
    Theta = np.asarray(Theta, dtype=float)
    rms = np.sqrt(np.mean(Theta ** 2, axis=0))
    rms = np.where(rms > 0, rms, 1.0)
    sd = float(np.std(y)) or 1.0
    Z, t = Theta / rms, np.asarray(y, dtype=float) / sd
    k = min(SINDY_FOLDS, len(t))
    folds = _folds(len(t), k, seed)
    scores = []
    for threshold in SINDY_THRESHOLDS:
        err = 0.0
        for test in folds:
            train = np.setdiff1d(np.arange(len(t)), test)
            coef = _stlsq(Z[train], t[train], threshold)
            err += float(np.sum((Z[test] @ coef - t[test]) ** 2))
        scores.append(np.sqrt(err / len(t)))
    scores = np.asarray(scores)
    best = float(np.nanmin(scores))
    ok = np.flatnonzero(scores <= best * 1.01 + 1e-12)
    threshold = SINDY_THRESHOLDS[int(ok.max())]
    coef = _stlsq(Z, t, threshold) * sd / rms
    return coef, threshold


class _Sindy(Peer):
    modules = ("pysindy",)
    family = "pysindy"

    def library(self, variables, library):
        """``(fitted-to-be library, names(fitted) -> SymPy text of each column)``."""
        raise NotImplementedError

    def _fit(self, X, y, budget, seed, variables, library):
        lib, names = self.library(variables, library)
        lib.fit(X)
        Theta = np.asarray(lib.transform(X), dtype=float)
        coef, _ = sindy_regression(Theta, y, seed)
        syms = _symbols(variables)
        local = dict(syms)
        expr = sympy.Add(*[sympy.Float(c) * sympy.sympify(n, locals=local)
                           for c, n in zip(coef, names(lib), strict=True) if c != 0.0])

        def predict(Xt):
            return np.asarray(lib.transform(np.asarray(Xt, dtype=float)), dtype=float) @ coef
        return predict, expr, int(np.count_nonzero(coef))


class SindyGeneric(_Sindy):
    name = "sindy"

    def library(self, variables, library):
        import pysindy as ps

        lib = ps.GeneralizedLibrary([ps.PolynomialLibrary(degree=3),
                                     ps.FourierLibrary(n_frequencies=1)])
        return lib, lambda fitted: [_sindy_name(n)
                                    for n in fitted.get_feature_names(list(variables))]


class SindyHand(_Sindy):
    name = "sindy-hand"

    def library(self, variables, library):
        import pysindy as ps

        if not library:
            raise ValueError("the problem has no hand-picked library")
        syms = _symbols(variables)
        args = [syms[v] for v in variables]
        functions, names = [], []
        for term in library:
            # lambdify's function takes every variable, so CustomLibrary (which reads the
            # arity from __code__.co_argcount) applies it to one combination: all of
            # them, in order; a constant term broadcasts on assignment
            functions.append(sympy.lambdify(args, parse_model(term, variables), "numpy"))
            names.append(lambda *a, term=term: term)
        lib = ps.CustomLibrary(library_functions=functions, function_names=names,
                               include_bias=True)
        return lib, lambda fitted: fitted.get_feature_names(list(variables))


class PySR(Peer):
    name = "pysr"
    modules = ("pysr",)
    family = "pysr"
    skip_reason = "needs a Julia download at first import (not offline)"


PEER_CLASSES = (SymidSNGP, SymidSNGPBudget, SymidSNGPAuto, SymidMGGP, SymidMGGPAuto, SymidBOSNGP,
                SymidSRBench, SymidSRBenchUnits, Operon, OperonSRBench, OperonMO, GPLearn,
                SindyGeneric, SindyHand, PySR)
PEERS = {cls.name: cls() for cls in PEER_CLASSES}
