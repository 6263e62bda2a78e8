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
from symid.sr import ESTIMATORS


def all_estimators() -> dict[str, type]:
    """The registered symbolic-regression estimators, by name."""
    return dict(ESTIMATORS)


def small_settings(name: str) -> dict:
    """Constructor arguments that make an estimator fast enough for a test."""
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
