"""Conformance checkers for symid's registered components.

``tests/test_common.py`` runs every checker over every registered component, so
a new estimator is held to the same contract as the old ones the day it is
registered.
"""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np
import sympy

import symid
from symid import integrate
from symid.data import Dataset
from symid.dynamics import NARXModel, StateSpaceModel
from symid.expr import DIV_EPS, EXP_MAX, Call, compile_trees
from symid.sr import ESTIMATORS
from symid.systems import list_systems, system_class


def all_estimators() -> dict[str, type]:
    """The registered symbolic-regression estimators, by name."""
    return dict(ESTIMATORS)


def numeric_jacobian(predict, X, h: float = 1e-6) -> np.ndarray:
    """Central differences of ``predict`` at the rows of ``X``: ``(n, n_outputs, n_features)``.

    The reference that analytic Jacobians (SR models, baselines) are checked against.
    """
    X = np.asarray(X, dtype=float)
    cols = []
    for k in range(X.shape[1]):
        e = np.zeros(X.shape[1])
        e[k] = h
        diff = (np.asarray(predict(X + e)) - np.asarray(predict(X - e))) / (2 * h)
        cols.append(diff.reshape(len(X), -1))
    return np.stack(cols, axis=-1)


def small_settings(name: str) -> dict:
    """Constructor arguments that make an estimator fast enough for a test."""
    if name == "bosngp":
        return {"population_size": 30, "n_models": 6, "n_iterations": 8, "n_generations": 4,
                "n_mixing_generations": 2, "random_state": 0}
    if name == "mggp":
        return {"population_size": 30, "n_generations": 4, "random_state": 0}
    return {"population_size": 40, "n_epochs": 2, "epoch_length": 200, "random_state": 0}


def check_sr_estimator(estimator, rng: np.random.Generator | None = None) -> None:
    """Check the symid part of the SR estimator contract on a small problem.

    The fitted estimator must expose ``model_``, ``equation_``,
    ``complexity_``; its prediction must equal the value of its exported SymPy
    expression; its JSON file must load back into a model that predicts the
    same numbers exactly.  (scikit-learn's own contract is checked with
    ``sklearn.utils.estimator_checks``.)

    Raises
    ------
    AssertionError
        Naming the broken part of the contract.
    """
    rng = rng if rng is not None else np.random.default_rng(0)
    X = rng.uniform(-1.0, 1.0, size=(40, 3))
    y = 2.0 * X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 2]
    est = estimator.fit(X, y)
    for attr in ("model_", "equation_", "complexity_", "history_", "n_features_in_"):
        assert hasattr(est, attr), f"{type(est).__name__} has no fitted attribute {attr}"
    X_new = rng.uniform(-1.0, 1.0, size=(25, 3))
    predicted = est.predict(X_new)
    expr = est.sympy()
    symbols = [sympy.Symbol(v, real=True) for v in est.model_.variables]
    fn = sympy.lambdify(symbols, expr, modules="numpy")
    from_sympy = np.broadcast_to(np.asarray(fn(*X_new.T), dtype=float), predicted.shape)
    assert np.allclose(predicted, from_sympy, rtol=1e-9, atol=1e-9), (
        f"{type(est).__name__}: predict() differs from its SymPy expression")
    assert isinstance(est.latex(), str) and est.latex()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "model.json"
        est.save(path)
        doc = json.loads(path.read_text())
        assert doc["format"] == "symid", "saved file lacks the symid format marker"
        loaded = symid.load(path)
    assert np.array_equal(loaded.predict(X_new), predicted), (
        f"{type(est).__name__}: the JSON round trip changes predictions")


# ---------------------------------------------------------------------- systems
def _random_states(system, rng, n):
    b = np.asarray(system.state_bounds, dtype=float)
    return rng.uniform(b[:, 0], b[:, 1], size=(n, b.shape[0]))


def _random_inputs(system, rng, n):
    b = np.asarray(system.input_bounds, dtype=float).reshape(-1, 2)
    return rng.uniform(b[:, 0], b[:, 1], size=(n, b.shape[0]))


def check_system(system, rng: np.random.Generator | None = None) -> None:
    """Check the simulator contract of :class:`symid.systems.System`.

    Declarations (names, bounds, documented constants), a pure vectorised
    ``dynamics``, a step that stays finite and wraps angles, the declared order
    of the integrator on the system's own dynamics, and seeded determinism of the
    default protocol.

    Raises
    ------
    AssertionError
        Naming the broken part of the contract.
    """
    import dataclasses

    rng = rng if rng is not None else np.random.default_rng(0)
    name = type(system).__name__
    _check_declarations(system, name, dataclasses)
    X, U = _random_states(system, rng, 16), _random_inputs(system, rng, 16)
    X0, U0 = X.copy(), U.copy()
    batch = system.dynamics(X, U)
    assert batch.shape == X.shape, f"{name}.dynamics returns {batch.shape} for {X.shape}"
    single = np.stack([system.dynamics(X[i], U[i]) for i in range(len(X))])
    assert np.allclose(batch, single, rtol=1e-12, atol=1e-12), (
        f"{name}.dynamics on a batch differs from one state at a time")
    assert np.array_equal(X, X0) and np.array_equal(U, U0), f"{name}.dynamics mutates its input"
    assert np.array_equal(system.dynamics(X, U), batch), f"{name}.dynamics is not deterministic"
    nxt = system.step(X, U)
    assert nxt.shape == X.shape and np.all(np.isfinite(nxt)), f"{name}.step is not finite"
    for a in system.angles:
        if a in system.state_names:
            col = nxt[:, system.state_names.index(a)]
            assert np.all((col >= -np.pi) & (col < np.pi)), f"{name}: angle {a!r} not wrapped"
    order = integrate.scheme(system.integrator).order
    observed = _observed_order(system, X, U, integrate)
    assert observed > order - 0.7, (
        f"{name}: {system.integrator} shows order {observed:.2f} on the system's dynamics, "
        f"declared {order}")
    _check_protocol(system, name)


def _check_declarations(system, name, dataclasses) -> None:
    assert system.name in list_systems() and system_class(system.name) is type(system), (
        f"{name} is not registered as {system.name!r}")
    assert len(system.state_bounds) == len(system.state_names), f"{name}: state bounds"
    assert len(system.input_bounds) == len(system.input_names), f"{name}: input bounds"
    known = set(system.state_names) | set(system.output_names or ()) | set(system.derived_names)
    assert set(system.angles) <= known, f"{name}: angles {system.angles} are not variables"
    params = system.params
    assert dataclasses.is_dataclass(params) and params.__dataclass_params__.frozen, (
        f"{name}.params must be a frozen dataclass")
    for f in dataclasses.fields(params):
        assert "unit" in f.metadata and f.metadata.get("source"), (
            f"{name}: constant {f.name!r} lacks its unit or source")
    assert system.Ts > 0, f"{name}: Ts must be positive"


def _observed_order(system, X, U, integrate) -> float:
    """Median convergence order of one step of Ts/4 against a fine reference."""
    h = system.Ts / 4
    ref = integrate.step(system.dynamics, X, U, h, system.integrator, 64)
    e1 = np.abs(integrate.step(system.dynamics, X, U, h, system.integrator, 2) - ref).max(axis=1)
    e2 = np.abs(integrate.step(system.dynamics, X, U, h, system.integrator, 4) - ref).max(axis=1)
    ok = (e2 > 1e-13) & (e1 > 1e-13)
    if not ok.any():  # exact for this scheme (e.g. Euler on piecewise-constant fields)
        return np.inf
    return float(np.median(np.log2(e1[ok] / e2[ok])))


def _check_protocol(system, name) -> None:
    first = system.collect(seed=1)
    again = system.collect(seed=1)
    other = system.collect(seed=2)
    assert first.frame.equals(again.frame), f"{name}: the default protocol ignores the seed"
    assert first.n_samples > 1, f"{name}: the default protocol returns no data"
    assert not first.frame.equals(other.frame), f"{name}: different seeds give the same data"
    assert set(first.inputs) == set(system.input_names), f"{name}: protocol inputs"
    declared = (set(system.state_names) | set(system.output_names or ())
                | set(system.derived_names))
    assert set(first.states) | set(first.outputs) <= declared, (
        f"{name}: protocol records undeclared variables")


# ---------------------------------------------------------------------- dynamic models
def dynamic_models() -> dict[str, object]:
    """A fast instance of every kind of dynamic model, with a linear regressor."""
    from sklearn.linear_model import LinearRegression

    lin = LinearRegression()
    return {
        "state-space-next": StateSpaceModel(lin),
        "state-space-delta": StateSpaceModel(lin, target="delta"),
        "state-space-derivative-rk4": StateSpaceModel(lin, target="derivative",
                                                      integrator="rk4", substeps=2),
        "state-space-sngp": StateSpaceModel(symid.SNGPRegressor(**small_settings("sngp"))),
        "state-space-sngp-field-sincos": StateSpaceModel(
            symid.SNGPRegressor(**small_settings("sngp")), target="derivative",
            derivative="midpoint", integrator="rk4", angle_encoding="sincos"),
        "narx": NARXModel(ny=2, nu=2, regressor=lin),
        "narx-sngp": NARXModel(ny=2, nu=1, regressor=symid.SNGPRegressor(
            **small_settings("sngp"))),
    }


def _linear_system_data(rng, n_sequences=3, n_steps=30, lengths=None):
    """A stable two-state linear system with a heading-like angle, as a Dataset."""
    import pandas as pd

    frames = []
    for s in range(n_sequences):
        n = lengths[s] if lengths is not None else n_steps
        u = rng.uniform(-1, 1, size=n)
        x = np.zeros((n, 2))
        x[0] = rng.uniform(-1, 1, size=2)
        for k in range(n - 1):
            x[k + 1] = [0.9 * x[k, 0] + 0.1 * x[k, 1], 0.8 * x[k, 1] + 0.2 * u[k]]
        frames.append(pd.DataFrame({"sequence": s, "a": x[:, 0], "b": x[:, 1], "u": u}))
    frame = pd.concat(frames, ignore_index=True)
    return Dataset(frame, states=["a", "b"], inputs=["u"], Ts=0.1, sequence="sequence")


def check_dynamic_model(model, rng: np.random.Generator | None = None) -> None:
    """Check the dynamic-model contract (state-space or NARX) on a small linear system.

    Fitting returns the model; equations name every modelled variable;
    simulation starts from the given state and has the right shape; RMSE_sim of
    Eq. (4) equals the one-step RMSE on sequences of a single transition; the
    Jacobian agrees with finite differences of the step; the JSON round trip
    keeps every prediction; refitting with the same settings gives the same model.

    Raises
    ------
    AssertionError
        Naming the broken part of the contract.
    """
    from sklearn.base import clone

    rng = rng if rng is not None else np.random.default_rng(0)
    name = type(model).__name__
    data = _linear_system_data(rng)
    fitted = clone(model).fit(data)
    assert isinstance(fitted, type(model)), f"{name}.fit must return the model"
    eqs = fitted.equations()
    assert eqs and all(isinstance(e, str) for e in eqs.values()), f"{name}: equations()"
    narx = isinstance(fitted, NARXModel)
    (_check_narx if narx else _check_state_space)(fitted, data, rng, name)
    short = _linear_system_data(rng, 4, lengths=[fitted.lag + 1] * 4 if narx else [2] * 4)
    sim, step = fitted.rmse_sim(short), fitted.rmse_step(short)
    for var in step:
        assert np.isclose(sim[var], step[var], rtol=1e-9, atol=1e-12), (
            f"{name}: RMSE_sim over one step ({sim[var]}) differs from the one-step RMSE "
            f"({step[var]}) for {var!r}")
    refit = clone(model).fit(data)
    _check_same_predictions(fitted, refit, data, name, "refitting with the same settings")
    if all(p.is_symbolic for p in fitted.predictors_.values()):
        with tempfile.TemporaryDirectory() as tmp:
            path = Path(tmp) / "model.json"
            fitted.save(path)
            loaded = symid.load(path)
        _check_same_predictions(fitted, loaded, data, name, "the JSON round trip")


def _check_state_space(model, data, rng, name) -> None:
    x0, U = np.array([0.3, -0.2]), rng.uniform(-1, 1, size=(12, 1))
    sim = model.simulate(x0, U)
    assert sim.shape == (13, 2) and np.array_equal(sim[0], x0), f"{name}.simulate shape/start"
    X, U1 = rng.uniform(-1, 1, size=(5, 2)), rng.uniform(-1, 1, size=(5, 1))
    A, B = model.jacobian(X, U1)
    assert A.shape == (5, 2, 2) and B.shape == (5, 2, 1), f"{name}.jacobian shapes"
    h = 1e-6
    for j in range(2):
        d = np.zeros(2)
        d[j] = h
        fd = (model.predict_step(X + d, U1) - model.predict_step(X - d, U1)) / (2 * h)
        assert np.allclose(A[:, :, j], fd, rtol=1e-4, atol=1e-6), f"{name}: A differs from FD"
    fd = (model.predict_step(X, U1 + h) - model.predict_step(X, U1 - h)) / (2 * h)
    assert np.allclose(B[:, :, 0], fd, rtol=1e-4, atol=1e-6), f"{name}: B differs from FD"
    assert set(model.rmse_sim(data)) == set(model.predictors_), f"{name}.rmse_sim keys"


def _check_narx(model, data, rng, name) -> None:
    Y0 = rng.uniform(-1, 1, size=(model.lag, len(model.outputs_)))
    U = rng.uniform(-1, 1, size=(10, len(model.inputs_)))
    sim = model.simulate(Y0, U)
    assert sim.shape == (11, len(model.outputs_)), f"{name}.simulate shape"
    assert np.array_equal(sim[:model.lag], Y0), f"{name}.simulate must start with Y0"
    Z = rng.uniform(-1, 1, size=(4, len(model.regressor_names_)))
    J = model.jacobian(Z)
    h = 1e-6
    for j in range(Z.shape[1]):
        d = np.zeros(Z.shape[1])
        d[j] = h
        fd = (model.predict_step(Z + d) - model.predict_step(Z - d)) / (2 * h)
        assert np.allclose(J[:, :, j], fd, rtol=1e-4, atol=1e-6), f"{name}: Jacobian vs FD"


def _check_same_predictions(a, b, data, name, what) -> None:
    if isinstance(a, NARXModel):
        Z = data.lagged(a.ny, a.nu, a.outputs_)[0].to_numpy()
        same = np.array_equal(a.predict_step(Z), b.predict_step(Z))
    else:
        X, _ = data.transitions()
        Z = X.to_numpy()
        n = len(a.states_)
        same = np.array_equal(a.predict_step(Z[:, :n], Z[:, n:]),
                              b.predict_step(Z[:, :n], Z[:, n:]))
    assert same, f"{name}: {what} changes predictions"


# ------------------------------------------------------------ domain safety by sampling
BAD_OPERAND = {
    "/": lambda lo, hi: not (lo >= DIV_EPS or hi <= -DIV_EPS),
    "log": lambda lo, hi: lo <= 0 <= hi,
    "sqrt": lambda lo, hi: lo < 0 < hi,
    "tan": lambda lo, hi: np.ceil((lo - np.pi / 2) / np.pi) * np.pi + np.pi / 2 <= hi,
    "exp": lambda lo, hi: hi > EXP_MAX,
}
"""For each protected or pole-bearing function: is an operand range ``[lo, hi]`` bad
(a pole, a protected operator's switch, an overflow)?"""


def box_grid(lower, upper, n: int = 41) -> np.ndarray:
    """The ``n``-per-axis grid of the box ``[lower, upper]``, one point a row."""
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(lower, upper, strict=True)]
    return np.stack([g.ravel() for g in np.meshgrid(*axes)], axis=1)


def _calls(tree) -> list:
    stack, out = [tree], []
    while stack:
        e = stack.pop()
        if isinstance(e, Call):
            out.append(e)
            stack.extend(e.args)
    return out


def sampled_violation(tree, variables, X) -> str | None:
    """What dense evaluation of the feature ``tree`` on the rows ``X`` finds wrong: a
    non-finite value, or an operand whose range over the rows crosses a pole or a
    protected operator's switch (:data:`BAD_OPERAND`); None when nothing.

    The sampling reference that symid's interval check (:func:`symid.expr.feature_safe`)
    is tested and benchmarked against.
    """
    with np.errstate(all="ignore"):
        if not np.all(np.isfinite(compile_trees([tree], variables).evaluate(X))):
            return "non-finite value"
        for call in _calls(tree):
            if call.function in BAD_OPERAND:
                arg = compile_trees([call.args[-1]], variables).evaluate(X)[0]
                if BAD_OPERAND[call.function](arg.min(), arg.max()):
                    return f"{call}: operand spans [{arg.min()}, {arg.max()}]"
    return None
