"""SRBench's solution criteria (symid.metrics) and the SRBench entry (symid.srbench)."""

import os
import random
import re
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pandas as pd
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sympy.parsing.sympy_parser import parse_expr

from symid import srbench
from symid.expr import LinearModel
from symid.metrics import (
    accuracy_solution,
    expression_size,
    solution_metrics,
    symbolic_solution,
)
from symid.metrics._bounded import call_bounded

ROBOT = "x + 0.05*vf*cos(phi)"


# ------------------------------------------------------------------ the criterion
@pytest.mark.parametrize(("model", "truth"), [
    (ROBOT, ROBOT),
    ("x + 0.05*vf*cos(phi) + 3.2", ROBOT),                         # constant offset
    ("2.5*x + 0.125*vf*cos(phi)", ROBOT),                          # constant factor
    ("1.2345*x + 0.061725*vf*cos(phi)", ROBOT),                    # a factor that is not round
    ("1.0000000001*x + 0.05000000002*vf*cos(phi)", ROBOT),         # float noise
    ("1.0000000002*x + 0.0499999999*vf*cos(phi) + 3e-12", ROBOT),  # noise and debris
    ("x + 0.05*vf*cos(phi) + 1e-12*vf**2", ROBOT),                 # a debris term
    ("sin(x)**2", "1 - cos(x)**2"),                                # trig identities
    ("2*sin(x)*cos(x)", "sin(2*x)"),
    ("(x + 1)**2 - x**2", "2*x + 1"),
    ("3.14159*x + y", "pi*x + y"),                                 # constants are numbers
    ("0.398942*exp(-t**2/2)", "exp(-t**2/2)/sqrt(2*pi)"),
    ("0.333333*x + 0.5*y", "x/3 + y/2"),
    ("x + sin(y)**2 + cos(y)**2", "x"),                            # a variable that cancels
])
def test_accepts_a_solution(model, truth):
    assert symbolic_solution(model, truth, 0.99) is True


@pytest.mark.parametrize(("model", "truth"), [
    ("x + 0.05*vf*sin(phi)", ROBOT),                               # wrong structure
    ("x + 0.06*vf*cos(phi)", ROBOT),                               # wrong coefficient
    ("0", ROBOT),                                                  # zero ratio
    ("0*x", "x"),
    ("x + 0.05*vf*cos(phi) + 0.01*x**2", ROBOT),                   # extra term
    ("x + 0.05*vf*cos(phi) + 0.001*va", ROBOT),                    # extra variable
    ("2*x + 0.1*vf*cos(phi) + 1", ROBOT),                          # factor *and* offset
    ("sqrt(Abs(x))", "sqrt(x)"),                                   # differ for x < 0
    ("1/(x - x)", "x"),                                            # not finite
])
def test_rejects_a_non_solution(model, truth):
    assert symbolic_solution(model, truth, 0.99) is False


@pytest.mark.parametrize("r2", [0.5, 0.2, -3.0, float("nan")])
def test_a_low_r2_is_not_a_solution_whatever_the_structure(r2):
    assert symbolic_solution(ROBOT, ROBOT, r2) is False
    assert symbolic_solution(ROBOT, ROBOT, 0.5000001) is True


def test_models_as_sympy_and_linear_model():
    fitted = LinearModel(3e-13, [1.0000000001, 0.0500000002], ["x", "vf * cos(phi)"],
                         ["x", "vf", "phi"], target="x_next")
    assert symbolic_solution(fitted, ROBOT, 0.99)
    x, vf, phi = sympy.symbols("x vf phi", positive=True)          # matched by name
    assert symbolic_solution(fitted, x + sympy.Rational(1, 20) * vf * sympy.cos(phi), 0.99)
    assert symbolic_solution(fitted.sympy(), ROBOT, 0.99)


def test_digits_decide_how_close_a_coefficient_must_be():
    assert symbolic_solution("x + 0.0502*vf*cos(phi)", ROBOT, 0.99, digits=2)
    assert not symbolic_solution("x + 0.0502*vf*cos(phi)", ROBOT, 0.99, digits=3)


def test_accuracy_solution():
    assert accuracy_solution(0.9995) is True
    assert accuracy_solution(0.999) is False
    assert accuracy_solution(float("nan")) is False


def test_expression_size_counts_nodes():
    assert expression_size(ROBOT) == 7
    assert expression_size(sympy.Symbol("x")) == 1


# ------------------------------------------------------------------ property
TRUTHS = [ROBOT, "sin(x)*y**2", "exp(-x)*sqrt(Abs(y)) + 1.5", "x/(1 + y**2)",
          "x*y - 2*cos(y)"]
NONZERO = st.floats(0.1, 10.0) | st.floats(-10.0, -0.1)


@settings(max_examples=25, deadline=None)
@given(truth=st.sampled_from(TRUTHS), a=NONZERO)
def test_a_scaled_truth_is_a_solution(truth, a):
    assert symbolic_solution(sympy.Float(a) * parse_expr(truth), truth, 0.9)


@settings(max_examples=25, deadline=None)
@given(truth=st.sampled_from(TRUTHS), b=NONZERO)
def test_an_offset_truth_is_a_solution(truth, b):
    assert symbolic_solution(parse_expr(truth) + sympy.Float(b), truth, 0.9)


@settings(max_examples=15, deadline=None)
@given(truth=st.sampled_from(TRUTHS), a=NONZERO.filter(lambda a: abs(a - 1) > 0.05), b=NONZERO)
def test_a_scaled_and_offset_truth_is_not(truth, a, b):
    # SRBench's criterion: a constant difference *or* a constant ratio, not both at once
    model = sympy.Float(a) * parse_expr(truth) + sympy.Float(b)
    assert not symbolic_solution(model, truth, 0.9)


# ------------------------------------------------------------------ bounded run time
def _random_expr(rng, depth, symbols):
    if depth == 0 or rng.random() < 0.1:
        return rng.choice(symbols) if rng.random() < 0.7 else sympy.Float(rng.uniform(-3, 3))
    op = rng.choice(["+", "*", "-", "/", "sin", "cos", "exp"])
    if op in ("sin", "cos", "exp"):
        return getattr(sympy, op)(_random_expr(rng, depth - 1, symbols))
    a, b = _random_expr(rng, depth - 1, symbols), _random_expr(rng, depth - 1, symbols)
    return {"+": a + b, "*": a * b, "-": a - b, "/": a / (1 + b**2)}[op]


def _big_identity():
    """A big model equal to a big truth only through a trig identity: hard for SymPy."""
    x, y = sympy.symbols("x y")
    rng = random.Random(11)
    truth = _random_expr(rng, 9, [x, y])
    inner = _random_expr(rng, 9, [x, y])
    model = truth + (sympy.sin(x * y + inner)**2 + sympy.cos(x * y + inner)**2 - 1) * (inner + x)
    return model, truth


@pytest.mark.parametrize("max_size", [50, 100_000])
def test_a_big_expression_returns(max_size):
    model, truth = _big_identity()
    assert expression_size(model) > 100
    before = signal.getsignal(signal.SIGALRM)
    out = symbolic_solution(model, truth, 0.9, max_size=max_size, timeout=1.0)
    assert isinstance(out, bool)
    # the caller's process is never interrupted: no signal handler, no timer
    assert signal.getsignal(signal.SIGALRM) is before
    assert signal.getitimer(signal.ITIMER_REAL) == (0.0, 0.0)


@pytest.mark.parametrize("timeout", [None, 60.0])
def test_a_solution_that_needs_expanding_is_found(timeout):
    # numerically equal, not equal by SymPy's automatic evaluation: stage 5 decides,
    # in the bounded child process (60 s) or in this process (None)
    assert symbolic_solution("x*(1 + y) + 2", "x + x*y", 0.9, timeout=timeout)
    assert symbolic_solution("(x + y)*(x - y)", "x**2 - y**2", 0.9, timeout=timeout)


def test_a_big_non_solution_is_rejected_without_simplifying():
    x, y = sympy.symbols("x y")
    model = _random_expr(random.Random(3), 9, [x, y])
    assert symbolic_solution(model, model * sympy.sin(x) + y, 0.9, timeout=None) is False


def test_outside_the_main_thread_the_timeout_bounds_the_work_too():
    out = []
    model, truth = _big_identity()

    def judge():
        out.append(symbolic_solution(model, truth, 0.9, max_size=100_000, timeout=1.0))
        out.append(symbolic_solution("x*(1 + y)", "x + x*y", 0.9, timeout=60.0))

    worker = threading.Thread(target=judge)
    worker.start()
    worker.join(120.0)
    assert not worker.is_alive()
    assert isinstance(out[0], bool) and out[1] is True


def test_bounded_call_kills_a_child_out_of_time_or_memory():
    start = time.monotonic()
    assert call_bounded(time.sleep, (600.0,), timeout=0.5).status == "timeout"
    assert time.monotonic() - start < 300.0      # returned long before the sleep ends
    out = call_bounded(bytearray, (2**33,), timeout=60.0, memory=2**30)
    assert out.status == "raised" and out.value.startswith("MemoryError")
    assert call_bounded(int, ("12",), timeout=60.0) == ("done", 12, None)
    out = call_bounded(int, ("x",), timeout=60.0)
    assert not out.done and out.status == "raised" and "invalid literal" in out.value
    out = call_bounded(os._exit, (3,), timeout=60.0)
    assert out.status == "died" and out.exitcode == 3


def test_an_unguarded_script_is_not_run_again_by_the_child(tmp_path):
    # a script without ``if __name__ == "__main__"`` whose check needs the child process
    script = tmp_path / "judge.py"
    script.write_text("from symid.metrics import symbolic_solution\n"
                      "print('judged', symbolic_solution('x*(1 + y)', 'x + x*y', 0.9))\n")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=600, check=True).stdout
    assert out.splitlines() == ["judged True"]


def test_a_bad_timeout_is_named():
    with pytest.raises(ValueError, match="timeout"):
        symbolic_solution("x", "x", 0.9, timeout=0.0)


# ------------------------------------------------------------------ errors
@pytest.mark.parametrize("truth", ["x +* vf", "x, vf", "", "x = 1"])
def test_a_truth_that_does_not_parse_is_named(truth):
    with pytest.raises(ValueError, match=re.escape(f"truth {truth!r}")):
        symbolic_solution("x", truth, 0.9)


def test_unknown_functions_and_reserved_names():
    with pytest.raises(ValueError, match=r"'foo\(x\)'.*unknown function 'foo'"):
        symbolic_solution("x", "foo(x)", 0.9)
    with pytest.raises(ValueError, match=r"unknown function 'gamma'"):
        symbolic_solution("x", "gamma(x)", 0.9)
    # a name that is not called is a variable: gamma, beta, I need no declaration
    assert symbolic_solution("2*gamma*x", "gamma*x", 0.9)
    assert symbolic_solution("2*gamma*x", "gamma*x", 0.9, variables=["gamma"])
    assert symbolic_solution("I*beta + 1", "beta*I", 0.9)
    # the numpy names of the Feynman truths (arcsin, ln) are SymPy's asin and log
    assert symbolic_solution("asin(x) + log(y)", "arcsin(x) + ln(y)", 0.9)
    # E is Euler's number unless it is a variable of the model or declared
    assert symbolic_solution("2.71828*x", "E*x", 0.9)
    assert symbolic_solution(sympy.Symbol("E") * 2, "E", 0.9)      # named like the model's
    assert not symbolic_solution("2.71828*x", "E*x", 0.9, variables=["E", "x"])


def test_piecewise_models_are_judged_not_raised():
    # a protected division written out (e.g. gplearn's) is not the plain quotient
    model = "Piecewise((x/y, Abs(y) > 0.001), (1, True)) + 2*x"
    assert symbolic_solution(model, "x/y + 2*x", 0.99) is False
    assert symbolic_solution("Piecewise((x, y > 0), (x, True))", "x", 0.99) in (True, False)


def test_bad_model_and_settings():
    with pytest.raises(ValueError, match="model 'x -'"):
        symbolic_solution("x -", "x", 0.9)
    with pytest.raises(TypeError, match="model"):
        symbolic_solution(object(), "x", 0.9)
    with pytest.raises(ValueError, match="digits"):
        symbolic_solution("x", "x", 0.9, digits=0)
    with pytest.raises(ValueError, match="zero_tol"):
        symbolic_solution("x", "x", 0.9, zero_tol=1.5)


# ------------------------------------------------------------------ solution_metrics
@pytest.fixture(scope="module")
def robot_data():
    rng = np.random.default_rng(0)
    X = pd.DataFrame({"x": rng.uniform(-2, 2, 80), "vf": rng.uniform(-1, 1, 80),
                      "phi": rng.uniform(-np.pi, np.pi, 80)})
    y = X["x"] + 0.05 * X["vf"] * np.cos(X["phi"])
    return X, y.to_numpy()


def test_solution_metrics_of_expressions(robot_data):
    X, y = robot_data
    out = solution_metrics("1.0000001*x + 0.05*vf*cos(phi)", ROBOT, X, y)
    assert out == {"r2": pytest.approx(1.0), "symbolic": True, "accuracy": True, "size": 9}
    noisy = solution_metrics("0.5*x", ROBOT, X.to_numpy(), y, variables=["x", "vf", "phi"])
    assert 0.5 < noisy["r2"] < 0.999 and not noisy["symbolic"] and not noisy["accuracy"]
    fitted = LinearModel(0.0, [1.0, 0.05], ["x", "vf * cos(phi)"], ["x", "vf", "phi"])
    assert solution_metrics(fitted, ROBOT, X, y)["size"] == fitted.complexity


def test_solution_metrics_errors_and_non_finite_predictions(robot_data):
    X, y = robot_data
    with pytest.raises(ValueError, match="variables="):
        solution_metrics("x", ROBOT, X.to_numpy(), y)
    with pytest.raises(ValueError, match=r"\['va'\]"):
        solution_metrics("x + va", ROBOT, X, y)
    out = solution_metrics("x/(vf - vf)", ROBOT, X, y)
    assert out["r2"] == float("-inf") and not out["symbolic"] and not out["accuracy"]


# ------------------------------------------------------------------ the SRBench entry
@pytest.fixture(scope="module")
def fitted(robot_data):
    X, y = robot_data
    est = clone(srbench.est).set_params(population_size=60, n_epochs=3, epoch_length=300,
                                        n_restarts=1, time_limit=None, random_state=0)
    return est.fit(X, y)


def _evaluate(text, frame):
    """What SRBench does with the string: parse it over the columns, then evaluate."""
    symbols = {str(c): sympy.Symbol(str(c)) for c in frame.columns}
    expr = parse_expr(text, local_dict=symbols)
    fn = sympy.lambdify(list(symbols.values()), expr, modules="numpy")
    return np.broadcast_to(fn(*[frame[c].to_numpy() for c in frame.columns]), len(frame))


def test_the_entry_is_an_srbench_submission():
    est = srbench.est
    assert clone(est).get_params() == est.get_params()
    assert {"/", "log", "sqrt", "exp"} <= set(est.functions)
    assert est.time_limit is not None and est.n_restarts > 1
    for grid in srbench.hyper_params:
        clone(est).set_params(**{k: v[0] for k, v in grid.items()})
    assert isinstance(srbench.eval_kwargs, dict)


def test_model_string_evaluates_to_the_predictions(fitted, robot_data):
    X, y = robot_data
    text = srbench.model(fitted, X)
    assert isinstance(text, str)
    assert np.allclose(_evaluate(text, X), fitted.predict(X))
    assert srbench.model(fitted) == text == srbench.model(fitted, X.to_numpy())
    size = srbench.complexity(fitted)
    assert type(size) is int and size > 0 and size == fitted.complexity_
    out = solution_metrics(fitted, ROBOT, X, y)
    assert out["r2"] > 0.999 and out["accuracy"] and isinstance(out["symbolic"], bool)
    assert out["size"] == size


def test_model_takes_the_names_of_the_columns_by_position(fitted, robot_data):
    X, _ = robot_data
    renamed = X.set_axis(["a", "b", "c"], axis=1)
    text = srbench.model(fitted, renamed)
    assert {s.name for s in parse_expr(text).free_symbols} <= {"a", "b", "c"}
    assert np.allclose(_evaluate(text, renamed), fitted.predict(X))
    with pytest.raises(ValueError, match="2 columns"):
        srbench.model(fitted, X[["x", "vf"]])


def test_protected_functions_print_as_their_sympy_forms(robot_data):
    X, _ = robot_data
    est = clone(srbench.est)
    est.model_ = LinearModel(0.5, [1.0, 2.0, 3.0, 0.1],
                             ["log(x)", "sqrt(vf)", "x / phi", "exp(phi)"], ["x", "vf", "phi"])
    est.complexity_ = est.model_.complexity
    text = srbench.model(est, X)
    assert "Abs" in text
    assert np.allclose(_evaluate(text, X), est.model_.predict(X))


def test_nonnegative_variables_make_protected_roots_equal_to_plain_ones():
    model = "1.0*I1 + 1.0*I2 + 2.0*cos(delta)*sqrt(Abs(I1))*sqrt(Abs(I2))"
    truth = "I1 + I2 + 2*sqrt(I1*I2)*cos(delta)"
    assert not symbolic_solution(model, truth, 1.0)          # real symbols: SRBench's rule
    assert symbolic_solution(model, truth, 1.0, nonnegative=["I1", "I2"])
    # nonnegativity does not make a wrong model right
    assert not symbolic_solution("I1 - I2 + 2*sqrt(Abs(I1))", truth, 1.0,
                                 nonnegative=["I1", "I2"])
    assert symbolic_solution("3*sqrt(Abs(x))*sqrt(Abs(y))", "sqrt(x*y)", 1.0,
                             nonnegative=["x", "y"])


def test_positive_variables_let_roots_of_quotients_split():
    model = "1.0/sqrt(1.0/m**2 - 1.0*v**2/(c**2*m**2))"
    truth = "m/sqrt(1 - v**2/c**2)"
    assert not symbolic_solution(model, truth, 1.0, nonnegative=["m", "v", "c"])
    assert symbolic_solution(model, truth, 1.0, positive=["m", "v", "c"])
    assert not symbolic_solution("1.0/sqrt(1.0/m**2 - 2.0*v**2/(c**2*m**2))", truth, 1.0,
                                 positive=["m", "v", "c"])


def test_the_srbench_model_drops_an_abs_whose_argument_keeps_its_sign_on_the_rows():
    rng = np.random.default_rng(0)
    X = pd.DataFrame({"a": rng.uniform(1, 2, 50), "b": rng.uniform(-1, 1, 50)})
    est = clone(srbench.est)
    est.model_ = LinearModel(0.0, [1.0, 1.0], ["sqrt(a - 0.5)", "log(b)"], ["a", "b"])
    est.complexity_ = est.model_.complexity
    text = srbench.model(est, X)
    assert "sqrt(a - 0.5)" in text.replace(" ", "") or "sqrt(a-0.5)" in text.replace(" ", "")
    assert "log(Abs(b))" in text.replace(" ", "")           # b changes sign: kept
    assert np.allclose(_evaluate(text, X), est.model_.predict(X))
    with pytest.raises(ValueError, match="variables"):
        srbench.model(est, X.to_numpy()[:, :1])


def test_a_rounded_model_may_match_the_truths_exact_rationals():
    truth = "1 + n*alpha/(1 - n*alpha/3)"
    assert symbolic_solution("1.0/(-0.5 + 2.25/(alpha*n + 1.5))", truth, 1.0)
    # a model with the rounded 1/3 matches the rounded truth, as before
    assert symbolic_solution("1 + n*alpha/(1 - 0.333333333*n*alpha)", truth, 1.0)
    # and a wrong constant is no match either way
    assert not symbolic_solution("1.0/(-0.5 + 2.3/(alpha*n + 1.5))", truth, 1.0)
