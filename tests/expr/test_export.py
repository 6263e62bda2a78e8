"""Models exported as a NumPy callable, Python source and C source compute ``predict``
(state-space models: ``predict_step``)."""

import ast
import ctypes
import importlib.util
import itertools
import re
import shutil
import subprocess

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LinearRegression

from symid.dynamics import StateSpaceModel, state_space_source
from symid.expr import FUNCTIONS, Call, Const, LinearModel, Var, identifier, model_source
from symid.sr import SNGPRegressor
from symid.systems import MobileRobot, Pendulum

VARIABLES = ["x", "y", "z"]
# tan is left out of the random trees: near its poles one ulp of difference between
# symid's and the C library's sine grows without bound
SAFE = sorted(n for n in FUNCTIONS if n != "tan")
CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler on this machine")


def trees(max_leaves=10):
    leaves = st.one_of(st.sampled_from(VARIABLES).map(Var),
                       st.floats(-3, 3, allow_nan=False).map(Const))
    binary = sorted(n for n in SAFE if FUNCTIONS[n].arity == 2)
    unary = sorted(n for n in SAFE if FUNCTIONS[n].arity == 1)

    def extend(children):
        return st.one_of(
            st.builds(lambda f, a, b: Call(f, (a, b)), st.sampled_from(binary), children,
                      children),
            st.builds(lambda f, a: Call(f, (a,)), st.sampled_from(unary), children))

    return st.recursive(leaves, extend, max_leaves=max_leaves)


def models():
    return st.builds(
        lambda b0, feats, coefs: LinearModel(b0, coefs[:len(feats)], feats, VARIABLES,
                                             target="y_next"),
        st.floats(-5, 5), st.lists(trees(), min_size=0, max_size=4),
        st.lists(st.floats(-5, 5), min_size=4, max_size=4))


def rows(n=16, seed=0):
    X = np.random.default_rng(seed).uniform(-2, 2, (n, len(VARIABLES)))
    X[0] = 0.0                                   # protected division and log(0)
    X[1] = [1.0, 1.0, -1.0]
    return X


_BUILDS = itertools.count()


def python_module(source, tmp_path):
    """The exported Python source, imported as a module."""
    stem = f"exported_{next(_BUILDS)}"
    path = tmp_path / f"{stem}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def python_function(source, name, tmp_path):
    return getattr(python_module(source, tmp_path), name)


def c_library(source, tmp_path):
    """The exported C source, compiled by the system compiler and loaded."""
    # a fresh path per library: the loader hands back an already loaded one by its path
    stem = f"exported_{next(_BUILDS)}"
    src, lib = tmp_path / f"{stem}.c", tmp_path / f"lib{stem}.so"
    src.write_text(source)
    subprocess.run([CC, "-std=c99", "-Wall", "-Werror", "-Wno-unused-function", "-O1",
                    "-shared", "-fPIC", str(src), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    return ctypes.CDLL(str(lib))


DOUBLES = ctypes.POINTER(ctypes.c_double)


def c_function(source, name, tmp_path):
    """A single model's ``double NAME(const double *x)``, on the rows of ``X``."""
    fn = getattr(c_library(source, tmp_path), name)
    fn.restype = ctypes.c_double
    fn.argtypes = [DOUBLES]

    def call(X):
        X = np.ascontiguousarray(X, dtype=float)
        return np.array([fn(row.ctypes.data_as(DOUBLES)) for row in X])

    return call


def c_step(source, tmp_path, n):
    """A state-space model's ``void model_step(x, u, x_next)``, on the rows of ``X, U``."""
    fn = c_library(source, tmp_path).model_step
    fn.restype = None
    fn.argtypes = [DOUBLES, DOUBLES, DOUBLES]

    def step(X, U):
        out = np.empty((len(X), n))
        for k in range(len(X)):
            x, u, o = np.ascontiguousarray(X[k]), np.ascontiguousarray(U[k]), np.empty(n)
            fn(x.ctypes.data_as(DOUBLES), u.ctypes.data_as(DOUBLES), o.ctypes.data_as(DOUBLES))
            out[k] = o
        return out

    return step


def close(a, b):
    """Equal to rounding (symid's own sine and cosine differ from the C library's by an
    ulp, which a following operation may grow)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    both = np.isfinite(a) & np.isfinite(b)
    assert np.array_equal(np.isnan(a), np.isnan(b)) and np.array_equal(a[~both & ~np.isnan(a)],
                                                                       b[~both & ~np.isnan(b)])
    np.testing.assert_allclose(a[both], b[both], rtol=1e-7, atol=1e-7)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(models())
def test_the_numpy_callable_computes_predict(model):
    X = rows()
    with np.errstate(all="ignore"):
        close(model.to_numpy()(X), model.predict(X))


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(models())
def test_python_source_computes_predict(tmp_path, model):
    fn = python_function(model.to_source("python"), "y_next", tmp_path)
    X = rows()
    with np.errstate(all="ignore"):
        close(fn(X), model.predict(X))


@needs_cc
@settings(max_examples=15, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(models())
def test_c_source_compiles_and_computes_predict(tmp_path, model):
    fn = c_function(model.to_source("c"), "y_next", tmp_path)
    X = rows()
    with np.errstate(all="ignore"):
        close(fn(X), model.predict(X))


PROTECTED = LinearModel(0.25, [1.0, 2.0, -1.0, 0.5, 1.0],
                        ["x / (y - y)", "log(x - x)", "exp(1000 * z)", "sqrt(y)", "sign(z)"],
                        VARIABLES, target="v")


@pytest.mark.parametrize("language", ["numpy", "python", pytest.param("c", marks=needs_cc)])
def test_the_protections_are_the_fitted_ones(tmp_path, language):
    """Division by zero is 1, log(0) is 0, exp saturates, sqrt takes |y|: what predict
    computes, not what the SymPy form (plain division, exp, log) would."""
    X = np.array([[1.5, -4.0, 1.0], [0.0, 9.0, -1.0], [2.0, 0.0, 0.0]])
    fn = (PROTECTED.to_numpy() if language == "numpy" else
          python_function(PROTECTED.to_source("python"), "v", tmp_path) if language == "python"
          else c_function(PROTECTED.to_source("c"), "v", tmp_path))
    with np.errstate(all="ignore"):
        expected = PROTECTED.predict(X)
        close(fn(X), expected)
    assert np.all(np.isfinite(expected[1:]))


HOSTILE = 'x"); import os  # */ \n int main'


@pytest.mark.parametrize("language", ["python", pytest.param("c", marks=needs_cc)])
def test_names_from_users_never_become_code(tmp_path, language):
    model = LinearModel(1.0, [2.0], [f"{VARIABLES[0]} * z"], VARIABLES, target=HOSTILE)
    source = model.to_source(language)
    if language == "python":
        imports = [n for n in ast.walk(ast.parse(source))
                   if isinstance(n, (ast.Import, ast.ImportFrom))]
        assert [a.name for n in imports for a in n.names] == ["numpy"]
    else:
        code = re.sub(r"/\*.*?\*/", "", source, flags=re.S)        # comments removed
        code = code.replace(identifier(HOSTILE, language), "f")
        assert "main" not in code and "import" not in code
    name = identifier(HOSTILE, language)
    assert name.isidentifier() and name in source
    fn = (python_function(source, name, tmp_path) if language == "python"
          else c_function(source, name, tmp_path))
    close(fn(rows()), model.predict(rows()))


def test_identifiers_avoid_keywords_and_leading_digits():
    assert identifier("for", "python") != "for" and identifier("double", "c") != "double"
    assert identifier("2x").isidentifier() and identifier("theta.dot") == "theta_dot"
    assert identifier("").isidentifier()


@pytest.mark.parametrize("language, target", [("python", "np"), ("python", "_div"),
                                              pytest.param("c", "log", marks=needs_cc),
                                              pytest.param("c", "exp", marks=needs_cc)])
def test_a_target_named_like_the_codes_own_names_still_works(tmp_path, language, target):
    model = LinearModel(0.5, [1.0], ["exp(log(x) / y)"], VARIABLES, target=target)
    name = identifier(target, language)
    assert name != target
    fn = (python_function(model.to_source(language), name, tmp_path) if language == "python"
          else c_function(model.to_source(language), name, tmp_path))
    with np.errstate(all="ignore"):
        close(fn(rows()), model.predict(rows()))


def test_an_unknown_language_is_named():
    with pytest.raises(ValueError, match="language must be one of"):
        model_source(PROTECTED, "fortran")


def test_several_c_models_share_one_file(tmp_path):
    if CC is None:
        pytest.skip("no C compiler on this machine")
    a = LinearModel(0.0, [1.0], ["x / y"], VARIABLES, target="a")
    b = LinearModel(1.0, [1.0], ["log(z)"], VARIABLES, target="b")
    source = model_source(a, "c") + "\n" + model_source(b, "c")
    fa = c_function(source, "a", tmp_path)
    X = rows()
    with np.errstate(all="ignore"):
        close(fa(X), a.predict(X))


def test_a_fitted_estimator_exports_what_it_predicts(tmp_path):
    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, (80, 3))
    y = X[:, 0] * np.cos(X[:, 2]) + 0.5 * X[:, 1] ** 2
    est = SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100,
                        random_state=0).fit(X, y)
    close(est.to_numpy()(X), est.predict(X))
    close(python_function(est.to_source("python", name="f"), "f", tmp_path)(X), est.predict(X))
    if CC is not None:
        close(c_function(est.to_source("c", name="f"), "f", tmp_path)(X), est.predict(X))


# ---------------------------------------------------------------- state-space models
def tiny():
    return SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100, random_state=0)


@pytest.fixture(scope="module")
def robot_data():
    return MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)


def exported_steps(model, tmp_path):
    """The model's step from its Python source, and from its C source where a compiler is."""
    n = len(model.states_)
    steps = {"python": python_module(model.to_source("python"), tmp_path).model_step}
    if CC is not None:
        steps["c"] = c_step(model.to_source("c"), tmp_path, n)
    return steps


@pytest.mark.parametrize("target, integrator, substeps", [
    ("next", "euler", 1), ("delta", "euler", 1), ("derivative", "euler", 2),
    ("derivative", "rk4", 3)])
def test_the_exported_step_is_predict_step(robot_data, tmp_path, target, integrator,
                                           substeps):
    model = StateSpaceModel(tiny(), target=target, integrator=integrator,
                            substeps=substeps).fit(robot_data)
    n, m = len(model.states_), len(model.inputs_)
    rng = np.random.default_rng(0)
    X = np.concatenate(robot_data.arrays(model.states_))[:20] + rng.normal(0, 0.1, (20, n))
    U = rng.uniform(-1, 1, (20, m))
    for language, step in exported_steps(model, tmp_path).items():
        np.testing.assert_allclose(step(X, U), model.predict_step(X, U), rtol=1e-9,
                                   atol=1e-9, err_msg=language)


def test_angles_are_wrapped_as_predict_step_does(tmp_path):
    data = Pendulum().collect("random-5s", seed=0)
    model = StateSpaceModel(tiny(), target="derivative", integrator="rk4").fit(data)
    assert model.angles_
    X = np.array([[3.1, 8.0], [-3.1, -8.0], [0.5, 0.0]])
    U = np.full((3, 1), 2.0)
    for language, step in exported_steps(model, tmp_path).items():
        out = step(X, U)
        np.testing.assert_allclose(out, model.predict_step(X, U), rtol=1e-9, atol=1e-9,
                                   err_msg=language)
        assert np.all((out[:, 0] >= -np.pi) & (out[:, 0] < np.pi))


def test_models_that_are_not_symbolic_are_named(robot_data):
    model = StateSpaceModel(LinearRegression()).fit(robot_data)
    with pytest.raises(ValueError, match="is not modelled by a symbolic model"):
        state_space_source(model, "c")
    with pytest.raises(ValueError, match="language must be one of"):
        state_space_source(model, "rust")
