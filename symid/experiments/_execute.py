"""One run of an experiment: data, fit, metrics -> a :class:`RunRecord` (a pure function).

``execute(run)`` depends only on the run's problem, method, variable and seed: the
training data use the seed, test set ``i`` uses ``seed + 1000 (i + 1)``, the
estimator's ``random_state`` is the seed.  The same seed gives every method the same
data, so methods are compared on paired samples.  A problem with a ``data_seed`` (the
papers' one measured data set) gives every run the same data; only the learner's seed
changes.  A problem's ``prior`` names the paper's prior knowledge of each variable; a
regressor that keeps candidate models (BOSNGP) gets the final model selection of
Algorithm 2 on the problem's ``model["validation"]`` set.
"""

from __future__ import annotations

import json
import platform
import time
import traceback
import warnings

import numpy as np
from threadpoolctl import threadpool_limits

from symid._version import __version__
from symid.dynamics import NARXModel, StateSpaceModel, offers_candidates, takes_prior
from symid.experiments._registry import STANDARD_KINDS, run_kind
from symid.experiments._spec import RunSpec
from symid.experiments._store import RunRecord
from symid.integrate import SimulationDiverged
from symid.learners import learner_class, learner_names
from symid.prior import data_bounds, paper_prior
from symid.sr import FitInterrupted, pareto_indices
from symid.systems import make

TEST_SEED_STRIDE = 1000


class BusyRegressor:
    """A calibration learner: burns ``seconds`` of CPU, then predicts the mean.

    Used to measure the runner's own overhead (``benchmarks/experiments.py``).
    """

    def __init__(self, seconds: float = 1.0, random_state=None):
        self.seconds = seconds
        self.random_state = random_state

    def get_params(self, deep=True):
        return {"seconds": self.seconds, "random_state": self.random_state}

    def set_params(self, **params):
        for k, v in params.items():
            setattr(self, k, v)
        return self

    def fit(self, X, y):
        end = time.process_time() + self.seconds
        acc = 0.0
        while time.process_time() < end:
            acc += float(np.sum(np.sqrt(np.arange(1000.0))))
        self.mean_ = float(np.mean(y))
        return self

    def predict(self, X):
        return np.full(len(X), self.mean_)


ESTIMATORS = (*learner_names(), "busy")
PAPERS_RULE = {"validation_fraction": 0.0, "tune_constants": False}
"""The studies reproduce the papers: SNGP and MGGP keep every feature the search evolved
(no accuracy--complexity front) and tune no constant inside a feature, unless a method's
``params`` set ``validation_fraction`` or ``tune_constants``."""


FIXED = {"sngp": {"n_jobs": 1, **PAPERS_RULE}, "mggp": {"n_jobs": 1, **PAPERS_RULE},
         "bosngp": {"n_jobs": 1}, "busy": {}}
"""The settings a method's estimator always gets (its ``params`` may override them);
a learner without an entry is deterministic and gets no seed."""


def _estimator_class(name: str, method_name: str):
    if name == "busy":
        return BusyRegressor, FIXED[name]
    try:
        cls = learner_class(name, ESTIMATORS[:-1], "estimator")
    except ValueError:
        raise ValueError(f"unknown estimator {name!r} in method {method_name!r}; "
                         f"known: {', '.join(repr(e) for e in ESTIMATORS)}") from None
    return cls, FIXED.get(name)


def estimator_params(method, problem=None, variable: str | None = None) -> dict:
    """The settings a method's estimator gets on a problem and variable.

    The problem's ``estimator`` settings that the estimator takes, then the method's
    ``params``, then its ``per_variable[variable]`` (later ones win).
    """
    cls, _ = _estimator_class(method.estimator, method.name)
    accepted = cls().get_params(deep=False) if problem is not None and problem.estimator else {}
    shared = {k: v for k, v in (problem.estimator if problem is not None else {}).items()
              if k in accepted}
    return {**shared, **method.params, **method.per_variable.get(variable, {})}


def make_estimator(method, seed: int, problem=None, variable: str | None = None):
    """The estimator of a method, seeded (``random_state``; deterministic learners none).

    With ``problem`` and ``variable`` it also gets the problem's shared settings and
    the method's settings for the variable (:func:`estimator_params`).
    """
    cls, fixed = _estimator_class(method.estimator, method.name)
    params = estimator_params(method, problem, variable)
    if fixed is None:  # deterministic: no seed
        return cls(**params)
    return cls(**{**fixed, **params, "random_state": seed})


def prior_of(problem, variable: str):
    """The problem's prior knowledge of ``variable`` (``problem.prior``), or None."""
    if problem is None or problem.prior is None:
        return None
    try:
        return paper_prior(problem.prior, variable)
    except ValueError as exc:
        raise ValueError(f"problem {problem.name!r}: {exc}") from None


def make_data(problem, seed: int):
    """``(train, {name: test dataset})`` of a problem for one seed.

    Every method and variable of a seed uses the same data, so a worker process keeps
    the last few data sets (simulating a pendulum log costs more than fitting it).
    A problem with a ``data_seed`` gives every run the data of that seed.
    """
    seed = seed if getattr(problem, "data_seed", None) is None else int(problem.data_seed)
    key = (json.dumps(problem.config(), sort_keys=True, default=str), seed)
    if key not in _DATA_CACHE:
        if len(_DATA_CACHE) >= DATA_CACHE_SIZE:
            _DATA_CACHE.pop(next(iter(_DATA_CACHE)))
        _DATA_CACHE[key] = _make_data(problem, seed)
    return _DATA_CACHE[key]


DATA_CACHE_SIZE = 32
_DATA_CACHE: dict = {}


def _make_data(problem, seed: int):
    system = make(problem.system)
    data = system.collect(problem.protocol, seed=seed, **problem.options)
    if problem.split:
        parts = data.split(problem.split, seed=seed)
        names = problem.split_names or tuple(f"part{i}" for i in range(1, len(parts)))
        return parts[0], dict(zip(names, parts[1:], strict=True))
    tests = {}
    for i, (name, test) in enumerate(problem.tests.items()):
        if "protocol" not in test:
            raise ValueError(f"problem {problem.name!r}: test {name!r} has no protocol "
                             "(only the parts of a split may go without)")
        tests[name] = system.collect(test["protocol"], seed=seed + TEST_SEED_STRIDE * (i + 1),
                                     **test.get("options", {}))
    return data, tests


def make_model(problem, variable: str, estimator):
    """The dynamic model of one variable; a state-space model gets the problem's prior
    when its regressor can use it (takes a prior, or keeps candidates to select from)."""
    opts = dict(problem.model)
    opts.setdefault("refine", None)   # the papers fit on one-step error (PAPERS_RULE)
    opts.setdefault("selection_tolerance", 0.0)   # and select by Algorithm 2 as published
    kind = opts.pop("kind", "state-space")
    opts.pop("horizon", None)
    opts.pop("validation", None)
    if kind == "state-space":
        inputs = opts.pop("model_inputs", {})
        model_inputs = {variable: inputs[variable]} if variable in inputs else None
        prior = prior_of(problem, variable)
        if prior is not None and (takes_prior(estimator) or offers_candidates(estimator)):
            opts["prior"] = {variable: prior}
        return StateSpaceModel(estimator, states=[variable], model_inputs=model_inputs, **opts)
    if kind == "narx":
        return NARXModel(regressor=estimator, outputs=[variable], **opts)
    raise ValueError(f"unknown model kind {kind!r} in problem {problem.name!r}; "
                     "known: 'state-space', 'narx'")


def _sim(model, data, variable: str, horizon) -> float:
    kw = {"horizon": horizon} if horizon is not None else {}
    try:
        with np.errstate(all="ignore"):
            value = model.rmse_sim(data, variable, **kw)
    except SimulationDiverged:
        return float("inf")
    return value if np.isfinite(value) else float("inf")


DEFAULT_SET_METRICS = ("rmse", "rmse_sim")
SET_METRICS = ("rmse", "rmse_sim", "c_c", "ed", "offset", "rmse_sim_end")
C_C_SEED = 0
"""Seed of the constraint samples of the ``c_c`` metric (as final model selection's)."""


def set_metrics(problem, name: str) -> tuple[str, ...]:
    """What to measure on test set ``name`` of ``problem`` (its entry's ``"metrics"``)."""
    entry = problem.tests.get(name, {}) if problem is not None else {}
    wanted = tuple(entry.get("metrics", DEFAULT_SET_METRICS))
    unknown = [m for m in wanted if m not in SET_METRICS]
    if unknown:
        raise ValueError(f"problem {problem.name!r}, test {name!r}: unknown metric(s) "
                         f"{unknown}; known: {list(SET_METRICS)}")
    return wanted


def c_c_on(model, variable: str, prior, data, seed: int = C_C_SEED) -> float:
    """``C_c`` of ``variable``'s model on constraint samples drawn in ``data``'s bounds."""
    predictor = model.predictors_[variable]
    cols = list(predictor.columns)
    samples = prior.samples(cols, data_bounds(data.frame[cols].to_numpy(), cols), seed=seed)
    with np.errstate(all="ignore"):
        return samples.violation(predictor.predict)


def _feedback(model, data, variable: str):
    """The fed-back runs of Eq. (4), or None when the simulation diverges."""
    try:
        with np.errstate(all="ignore"):
            preds, truths = model.feedback_runs(data, variable)
    except SimulationDiverged:
        return None
    if not all(np.all(np.isfinite(p)) for p in preds):
        return None
    return preds, truths


def settle_offset(model, data, variable: str, rest: float = 0.0) -> float:
    """``|y_sim(end) - rest|`` of the fed-back simulation (Eq. 4), averaged over sequences.

    Magman (Kubalik et al. 2021, Fig. 10): the ball released near the active coil
    should settle above it, at ``y = 0``; a model that settles elsewhere (or drifts)
    has a large offset.  Infinite when the simulation diverges.
    """
    runs = _feedback(model, data, variable)
    if runs is None:
        return float("inf")
    return float(np.mean([abs(p[-1] - rest) for p in runs[0]]))


def rmse_sim_end(model, data, variable: str, window: float = 1.5) -> float:
    """RMSE of the fed-back simulation over the last ``window`` seconds of each sequence."""
    runs = _feedback(model, data, variable)
    if runs is None:
        return float("inf")
    n = max(1, int(round(window / data.Ts)))
    err = np.concatenate([model._error(p[-n:], t[-n:], variable)
                          for p, t in zip(*runs, strict=True)])
    return float(np.sqrt(np.mean(err ** 2)))


def metrics_of(model, variable: str, train, tests: dict, horizon=None, problem=None) -> dict:
    """Training RMSE, and one-step RMSE and RMSE_sim on every test set.

    With ``problem``, each test set gets the metrics its entry asks for
    (:func:`set_metrics`): ``{name}_rmse``, ``{name}_rmse_sim``, ``{name}_c_c`` (needs
    ``problem.prior``), ``{name}_offset``, ``{name}_rmse_sim_end``, and ``test_ed``: the
    one-step error as a forward-difference derivative error (RMSE / Ts), pooled over
    the sets that ask for ``"ed"`` (the seed's ``e_d^test``).
    """
    with np.errstate(all="ignore"):
        out = {"train_rmse": model.rmse_step(train)[variable]}
    prior = prior_of(problem, variable)
    ed_sum, ed_n = 0.0, 0
    for name, data in tests.items():
        wanted = set_metrics(problem, name)
        entry = problem.tests.get(name, {}) if problem is not None else {}
        if "rmse" in wanted or "ed" in wanted:
            with np.errstate(all="ignore"):
                step = model.rmse_step(data)[variable]
            if "rmse" in wanted:
                out[f"{name}_rmse"] = step
            if "ed" in wanted:
                n = len(data.transitions("next")[0])
                ed_sum, ed_n = ed_sum + n * (step / data.Ts) ** 2, ed_n + n
        lengths = [len(a) for a in data.arrays(data.variables[:1])]
        long_enough = min(lengths) > getattr(model, "lag", 1) + 1
        if "rmse_sim" in wanted and long_enough:
            out[f"{name}_rmse_sim"] = _sim(model, data, variable, horizon)
        if "c_c" in wanted and prior is not None:
            out[f"{name}_c_c"] = c_c_on(model, variable, prior, data)
        if "offset" in wanted:
            out[f"{name}_offset"] = settle_offset(model, data, variable,
                                                  float(entry.get("rest", 0.0)))
        if "rmse_sim_end" in wanted:
            out[f"{name}_rmse_sim_end"] = rmse_sim_end(model, data, variable,
                                                       float(entry.get("window", 1.5)))
    if ed_n:
        out["test_ed"] = float(np.sqrt(ed_sum / ed_n))
    est = model.models_[variable]
    for attr, name in (("complexity_", "complexity"), ("n_features_used_", "n_features_used")):
        if hasattr(est, attr):
            out[name] = float(getattr(est, attr))
    return out


def pool_metrics(model, variable: str) -> dict:
    """Where a multi-model learner's candidates and choices come from (Table 1, Fig. 8).

    For a regressor with ``candidates_`` (BOSNGP): ``n_candidates_p1/_p2`` (final models
    of phase I / II), ``n_front_p1/_p2`` (of them on the training Pareto front in
    ``(C_t, C_c)``), ``n_model_evaluations``; after final model selection on validation data
    also ``n_vfront_p1/_p2`` (on the validation front in ``(RMSE_sim, C_c)``),
    ``selected_phase`` and ``pool``: JSON text of every candidate's ``phase``, training
    ``c_t`` and ``c_c`` and validation ``rmse_sim`` and ``c_c``.  Empty otherwise.
    """
    est = model.models_[variable]
    cands = getattr(est, "candidates_", None)
    if not cands or not hasattr(cands[0], "phase"):   # a front's models are not a pool
        return {}
    phase = np.array([c.phase for c in cands])
    front = {id(c) for c in getattr(est, "pareto_front_", ())}
    on_front = np.array([id(c) in front for c in cands])
    out: dict[str, float | str] = {f"n_candidates_p{k}": float(np.sum(phase == k))
                                   for k in (1, 2)}
    out.update({f"n_front_p{k}": float(np.sum(on_front & (phase == k))) for k in (1, 2)})
    result = getattr(est, "result_", None)
    if result is not None and hasattr(result, "n_model_evaluations"):
        out["n_model_evaluations"] = float(result.n_model_evaluations)
    pool = {"phase": phase.tolist(), "c_t": [float(c.c_t) for c in cands],
            "train_c_c": [float(c.c_c) for c in cands]}
    selection = getattr(model, "selection_", {}).get(variable)
    if selection is not None:
        rmse, cc = np.asarray(selection.rmse_sim, float), np.asarray(selection.c_c, float)
        finite = np.where(np.isfinite(rmse), rmse, np.finfo(float).max)
        vfront = np.zeros(len(cands), dtype=bool)
        vfront[list(pareto_indices(np.column_stack([finite, cc])))] = True
        out.update({f"n_vfront_p{k}": float(np.sum(vfront & (phase == k))) for k in (1, 2)})
        out["selected_phase"] = float(phase[selection.index])
        pool.update({"rmse_sim": rmse.tolist(), "c_c": cc.tolist(),
                     "selected": int(selection.index)})
    out["pool"] = json.dumps(pool, allow_nan=True)
    return out


def _versions() -> dict:
    import numba
    import numpy
    import sklearn

    return {"symid": __version__, "numpy": numpy.__version__,
            "numba": numba.__version__, "scikit-learn": sklearn.__version__,
            "python": platform.python_version()}


def execute(run: RunSpec) -> RunRecord:
    """Run one experiment run; failures become a ``failed`` record with the traceback."""
    wall, cpu = time.perf_counter(), time.process_time()
    metrics, model_doc, error, status = {}, None, None, "done"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            # one BLAS thread in every worker: the rounding of least squares (and of the
            # constant tuning it steers) must not depend on how many workers run
            with threadpool_limits(limits=1):
                metrics, model_doc = _fit_and_measure(run, wall)
        except Exception:  # noqa: BLE001 -- a failed run is data: stored with its traceback
            status, error = "failed", traceback.format_exc()
    if any(issubclass(w.category, FitInterrupted) for w in caught):
        # Ctrl-C shortened a search: the run is unfinished, not done with a worse model
        raise KeyboardInterrupt
    if caught:  # kept with the run instead of flooding the terminal of a parallel runner
        metrics["warnings"] = "; ".join(sorted({str(w.message) for w in caught}))[:2000]
    return RunRecord(
        key=run.key, experiment=run.experiment, spec_hash="", problem=run.problem.name,
        method=run.method.name, variable=run.variable, seed=run.seed, status=status,
        metrics=metrics, model=model_doc, wall_s=time.perf_counter() - wall,
        cpu_s=time.process_time() - cpu, versions=_versions(), host=platform.node(),
        error=error, finished_at=time.time(), params=run.params)


def _fit_and_measure(run: RunSpec, wall: float):
    problem = run.problem
    kind = problem.model.get("kind", "state-space")
    if kind not in STANDARD_KINDS:     # a study measures its own runs
        return run_kind(kind)(run)
    train, tests = make_data(problem, run.seed)
    estimator = make_estimator(run.method, run.seed, problem, run.variable)
    model = make_model(problem, run.variable, estimator)
    validation = problem.model.get("validation")
    if validation is not None and validation not in tests:
        raise ValueError(f"problem {problem.name!r}: validation set {validation!r} is not "
                         f"one of its test sets {list(tests)}")
    start = time.perf_counter()
    if validation is not None and offers_candidates(estimator):
        model.fit(train, validation=tests[validation])   # Algorithm 2 picks the model
    else:
        model.fit(train)
    train_s = time.perf_counter() - start
    metrics = metrics_of(model, run.variable, train, tests, problem.model.get("horizon"),
                         problem=problem)
    metrics.update(pool_metrics(model, run.variable))
    metrics["fit_s"] = time.perf_counter() - wall   # data, fit and measures
    metrics["train_s"] = train_s                     # the model's fit alone
    try:
        model_doc = model.to_dict()
    except TypeError:       # a learner without a symbolic model (no JSON form)
        model_doc = None
    return metrics, model_doc
