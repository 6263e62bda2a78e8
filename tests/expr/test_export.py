"""Models exported as a NumPy callable, Python source and C source compute ``predict``."""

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

from symid.expr import FUNCTIONS, Call, Const, LinearModel, Var, identifier, model_source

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


def python_function(source, name, tmp_path):
    stem = f"exported_{next(_BUILDS)}"
    path = tmp_path / f"{stem}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return getattr(module, name)


def c_function(source, name, tmp_path):
    # a fresh path per library: the loader hands back an already loaded one by its path
    stem = f"{name}_{next(_BUILDS)}"
    src, lib = tmp_path / f"{stem}.c", tmp_path / f"lib{stem}.so"
    src.write_text(source)
    subprocess.run([CC, "-std=c99", "-Wall", "-Werror", "-Wno-unused-function", "-O1",
                    "-shared", "-fPIC", str(src), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    fn = getattr(ctypes.CDLL(str(lib)), name)
    fn.restype = ctypes.c_double
    fn.argtypes = [ctypes.POINTER(ctypes.c_double)]

    def call(X):
        X = np.ascontiguousarray(X, dtype=float)
        return np.array([fn(row.ctypes.data_as(ctypes.POINTER(ctypes.c_double))) for row in X])

    return call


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
    from symid.sr import SNGPRegressor

    rng = np.random.default_rng(1)
    X = rng.uniform(-2, 2, (80, 3))
    y = X[:, 0] * np.cos(X[:, 2]) + 0.5 * X[:, 1] ** 2
    est = SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100,
                        random_state=0).fit(X, y)
    close(est.to_numpy()(X), est.predict(X))
    close(python_function(est.to_source("python", name="f"), "f", tmp_path)(X), est.predict(X))
    if CC is not None:
        close(c_function(est.to_source("c", name="f"), "f", tmp_path)(X), est.predict(X))
