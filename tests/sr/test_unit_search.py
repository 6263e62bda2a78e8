"""The unit-aware fit (``fit(X, y, units=...)``, symid.sr.core._unit_search)."""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd
import pytest

from symid import MGGPRegressor, SNGPRegressor
from symid.metrics import symbolic_solution
from symid.sr import expression_dimension, parse_unit
from symid.sr.core._unit_search import plan_reduction

FAST = dict(population_size=80, epoch_length=300, n_epochs=60, random_state=0, n_jobs=1)


def _relativistic(n=300, seed=0, noise=0.0):
    rng = np.random.default_rng(seed)
    X = pd.DataFrame({"m0": rng.uniform(1, 5, n), "v": rng.uniform(1, 2, n),
                      "c": rng.uniform(3, 10, n)})
    y = X.m0 / np.sqrt(1 - (X.v / X.c) ** 2)
    y = y + noise * float(np.sqrt(np.mean(y ** 2))) * rng.standard_normal(n)
    return X, pd.Series(y, name="m")


UNITS = {"m0": "kg", "v": "m/s", "c": "m/s", "m": "kg"}


def test_the_reduction_has_the_targets_scale_and_dimensionless_groups():
    red = plan_reduction(UNITS, ["m0", "v", "c"], "m")
    dims = {"m0": "kg", "v": "m/s", "c": "m/s"}
    assert str(red.scale) == "m0"
    assert len(red.groups) == 1
    assert expression_dimension(red.groups[0].sympy() if hasattr(red.groups[0], "sympy")
                                else str(red.groups[0]), dims) == parse_unit("1")


def test_a_law_fixed_by_its_units_is_found_at_once():
    # F = G m1 m2 / r**2: the only dimensionless group is m1/m2, the scale G m1**2 / r**2
    rng = np.random.default_rng(4)
    X = pd.DataFrame({"G": rng.uniform(1, 2, 200), "m1": rng.uniform(1, 5, 200),
                      "m2": rng.uniform(1, 5, 200), "r": rng.uniform(1, 3, 200)})
    y = pd.Series(X.G * X.m1 * X.m2 / X.r ** 2, name="F")
    units = {"G": "m**3/(kg*s**2)", "m1": "kg", "m2": "kg", "r": "m", "F": "N"}
    est = SNGPRegressor(**FAST).fit(X, y, units=units)
    assert set(est.dimensional_analysis_["groups"].values()) == {"m1 / m2"}
    assert symbolic_solution(est.model_, "G*m1*m2/r**2", est.score(X, y))
    assert est.results_[0].stopped_by == "exact_fit"


def test_a_unit_aware_fit_is_in_the_original_variables_and_consistent():
    X, y = _relativistic()
    est = SNGPRegressor(functions="+,-,*,/,sqrt", **FAST).fit(X, y, units=UNITS)
    assert est.dimensional_analysis_["scale"] == "m0"
    assert set(est.model_.variables) == {"m0", "v", "c"}
    assert est.score(X, y) > 1 - 1e-8
    # the model's features are dimensionally consistent, each with the target's unit
    dims = {k: v for k, v in UNITS.items() if k != "m"}
    for feature in est.model_.features:
        assert expression_dimension(str(feature).replace("Abs", "abs"),
                                    dims) == parse_unit("kg")


def test_with_noise_the_model_is_refitted_on_the_target_itself():
    X, y = _relativistic(noise=0.01, seed=1)
    est = SNGPRegressor(functions="+,-,*,/,sqrt", **FAST).fit(X, y, units=UNITS)
    residual = y - est.predict(X)
    assert abs(float(residual.mean())) < 0.01 * float(np.std(y))
    assert est.rmse_ == pytest.approx(float(np.sqrt(np.mean(residual ** 2))), rel=1e-6)


def test_mggp_takes_units_too():
    X, y = _relativistic(seed=2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        est = MGGPRegressor(functions="+,-,*,/,sqrt", population_size=100, n_generations=60,
                            random_state=0, n_jobs=1).fit(X, y, units=UNITS)
    assert est.dimensional_analysis_["scale"] == "m0"
    assert est.score(X, y) > 0.999


def test_a_dimensionless_target_keeps_its_intercept():
    rng = np.random.default_rng(3)
    X = pd.DataFrame({"v": rng.uniform(1, 2, 200), "c": rng.uniform(3, 5, 200)})
    y = pd.Series(2.0 + X.v / X.c, name="beta")
    est = SNGPRegressor(**FAST).fit(X, y, units={"v": "m/s", "c": "m/s", "beta": "1"})
    assert est.dimensional_analysis_["scale"] == "1.0"
    assert est.score(X, y) > 1 - 1e-10


@pytest.mark.parametrize("units, message", [
    ({"m0": "kg", "v": "m/s", "m": "kg"}, "missing: \\['c'\\]"),
    ({**UNITS, "w": "m"}, "not a variable or the target: \\['w'\\]"),
    ({**UNITS, "v": "m/parsec"}, "units\\['v'\\]"),
    ({**UNITS, "m": "kg*m + s"}, "added"),
    ({**UNITS, "m": "mol"}, "no product of powers"),
    ({**UNITS, "m": "kg**(1/3)"}, "whole and half powers"),
])
def test_bad_units_are_named(units, message):
    X, y = _relativistic(n=40)
    with pytest.raises(ValueError, match=message):
        SNGPRegressor(**FAST).fit(X, y, units=units)


def test_units_need_a_mapping_and_no_prior_features():
    X, y = _relativistic(n=40)
    with pytest.raises(TypeError, match="mapping"):
        SNGPRegressor(**FAST).fit(X, y, units=["kg"])
    with pytest.raises(ValueError, match="prior_features"):
        SNGPRegressor(prior_features=["v/c"], **FAST).fit(X, y, units=UNITS)


def test_a_zero_scale_is_named_by_row():
    X, y = _relativistic(n=40)
    X.loc[7, "m0"] = 0.0
    with pytest.raises(ValueError, match="row 7"):
        SNGPRegressor(**FAST).fit(X, y, units=UNITS)


def test_without_units_there_is_no_dimensional_analysis():
    X, y = _relativistic(n=60)
    est = SNGPRegressor(**FAST).fit(X, y)
    assert est.dimensional_analysis_ is None
