"""The function set: protected numpy versions, SymPy mappings, compiled evaluator, lookup."""

import sys

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from symid.expr import DEFAULT_FUNCTIONS, FUNCTIONS, get_function, resolve_functions
from symid.expr import opcodes as oc
from symid.expr._functions import _ALIASES, BY_OPCODE, DIV_EPS
from symid.expr.kernels import apply_op

NAMES = list(FUNCTIONS)
UNARY = [n for n in NAMES if FUNCTIONS[n].arity == 1]
BINARY = [n for n in NAMES if FUNCTIONS[n].arity == 2]

HUGE = sys.float_info.max
EDGE = np.array([
    0.0, -0.0, 1e-300, -1e-300, 5e-324, -5e-324, 1e-13, -1e-13, DIV_EPS, -DIV_EPS,
    1e-12 * (1 - 2**-52), 1.0, -1.0, 1e300, -1e300, 709.0, -709.0, 710.0, -710.0,
    np.pi / 2, -np.pi / 2, np.pi, 1e16, -1e16, HUGE, -HUGE,
])
FINITE = st.floats(allow_nan=False, allow_infinity=False)
FINITE_ARRAYS = arrays(np.float64, st.integers(1, 30), elements=FINITE)


def _operands(name):
    """Edge values: every value for unary functions, every pair for binary ones."""
    if FUNCTIONS[name].arity == 1:
        return (EDGE,)
    return np.repeat(EDGE, EDGE.size), np.tile(EDGE, EDGE.size)


def _numpy(name, *args):
    # Overflow to inf is allowed; a division by zero or an invalid operation is not.
    with np.errstate(over="ignore", under="ignore", divide="raise", invalid="raise"):
        return np.asarray(FUNCTIONS[name].numpy(*args), dtype=float)


def _compiled(name, a, b=None):
    a = np.ascontiguousarray(a, dtype=np.float64)
    b = a if b is None else np.ascontiguousarray(b, dtype=np.float64)
    out = np.full(a.shape, np.nan)
    apply_op(FUNCTIONS[name].opcode, a, b, out)
    return out


# ------------------------------------------------------------------ registry
def test_registry_is_consistent():
    opcodes = [f.opcode for f in FUNCTIONS.values()]
    assert len(set(opcodes)) == len(opcodes)
    assert sorted(opcodes) == list(range(oc.FIRST_FUNCTION, oc.N_OPCODES))
    for name, fn in FUNCTIONS.items():
        assert fn.name == name
        assert fn.arity == oc.arity(fn.opcode)
        assert BY_OPCODE[fn.opcode] is fn
        assert (fn.infix is not None) == (fn.arity == 2)
    assert oc.arity(oc.VAR) == 0 and oc.arity(oc.CONST) == 0
    assert set(DEFAULT_FUNCTIONS) <= set(FUNCTIONS)


# ------------------------------------------------------- protection (numpy)
@pytest.mark.parametrize("name", NAMES)
def test_numpy_version_is_nan_free_at_edge_values(name):
    args = _operands(name)
    out = _numpy(name, *args)
    assert out.shape == args[0].shape
    assert not np.isnan(out).any(), args[0][np.isnan(out)]


@pytest.mark.parametrize("name", UNARY)
@settings(max_examples=60, deadline=None)
@given(a=FINITE_ARRAYS)
def test_unary_numpy_version_is_nan_free(name, a):
    out = _numpy(name, a)
    assert out.shape == a.shape
    assert not np.isnan(out).any()


@pytest.mark.parametrize("name", BINARY)
@settings(max_examples=60, deadline=None)
@given(ab=st.integers(1, 30).flatmap(
    lambda n: st.tuples(arrays(np.float64, n, elements=FINITE),
                        arrays(np.float64, n, elements=FINITE))))
def test_binary_numpy_version_is_nan_free(name, ab):
    out = _numpy(name, *ab)
    assert out.shape == ab[0].shape
    assert not np.isnan(out).any()


def test_protection_rules():
    div, log, sqrt, exp = (FUNCTIONS[n].numpy for n in ("/", "log", "sqrt", "exp"))
    b = np.array([0.0, -0.0, 1e-13, -1e-13, DIV_EPS, -DIV_EPS, 2.0])
    np.testing.assert_array_equal(div(np.full(b.shape, 3.0), b),
                                  [1, 1, 1, 1, 3 / DIV_EPS, -3 / DIV_EPS, 1.5])
    np.testing.assert_array_equal(log(np.array([0.0, -0.0, -np.e, 1.0])),
                                  [0.0, 0.0, np.log(np.e), 0.0])
    np.testing.assert_array_equal(sqrt(np.array([-4.0, 4.0, -0.0])), [2.0, 2.0, 0.0])
    big = exp(np.array([709.0, 710.0, 1e300, HUGE]))
    assert np.all(np.isfinite(big)) and np.all(big == np.exp(709.0))


# ----------------------------------------------------- numpy versus sympy
def _safe_points(name, rng, n=200):
    a = rng.uniform(-5.0, 5.0, n)
    b = rng.uniform(-5.0, 5.0, n)
    if name == "/":
        b = np.where(np.abs(b) < 1e-3, 1.0, b)
    if name == "log":
        a = np.where(a == 0.0, 1.0, a)
    if name == "tan":
        a = rng.uniform(-1.5, 1.5, n)
    if name == "exp":
        a = rng.uniform(-700.0, 700.0, n)
    if name == "sign":
        a = np.concatenate([a, [0.0]])
        b = np.concatenate([b, [1.0]])
    return a, b


@pytest.mark.parametrize("name", NAMES)
def test_numpy_version_equals_sympy_mapping(name):
    fn = FUNCTIONS[name]
    syms = sympy.symbols("p q", real=True)[: fn.arity]
    lam = sympy.lambdify(syms, fn.sympy(*syms), modules="numpy")
    a, b = _safe_points(name, np.random.default_rng(sum(map(ord, name))))
    args = (a, b)[: fn.arity]
    expected = np.broadcast_to(np.asarray(lam(*args), dtype=float), a.shape)
    np.testing.assert_allclose(_numpy(name, *args), expected, rtol=1e-12, atol=1e-300)


# ----------------------------------------------- compiled versus numpy
@pytest.mark.parametrize("name", NAMES)
def test_compiled_equals_numpy_at_edge_values(name):
    args = _operands(name)
    out = _compiled(name, *args)
    assert not np.isnan(out).any()
    np.testing.assert_allclose(out, _numpy(name, *args), rtol=1e-14, atol=1e-300)


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=60, deadline=None)
@given(ab=st.integers(1, 30).flatmap(
    lambda n: st.tuples(arrays(np.float64, n, elements=FINITE),
                        arrays(np.float64, n, elements=FINITE))))
def test_compiled_equals_numpy(name, ab):
    args = ab[: FUNCTIONS[name].arity]
    out = _compiled(name, *args)
    assert not np.isnan(out).any()
    np.testing.assert_allclose(out, _numpy(name, *args), rtol=1e-14, atol=1e-300)


def test_compiled_unary_ignores_second_operand():
    rng = np.random.default_rng(1)
    a = rng.uniform(-3, 3, 50)
    for name in UNARY:
        junk = rng.uniform(-1e300, 1e300, 50)
        np.testing.assert_array_equal(_compiled(name, a, junk), _compiled(name, a))


# ----------------------------------------------------------- derivatives
def _smooth_points(name, rng, n=25):
    a = rng.uniform(0.2, 2.0, n) * rng.choice([-1.0, 1.0], n)
    b = rng.uniform(0.2, 2.0, n) * rng.choice([-1.0, 1.0], n)
    if name == "tan":
        a = rng.uniform(-1.2, 1.2, n)
    return a, b


# sign' = 2*DiracDelta: zero at the smooth points used here.
_DIRAC = {"DiracDelta": lambda v: np.where(np.asarray(v) == 0, np.inf, 0.0)}

@pytest.mark.parametrize("name", NAMES)
def test_derivative_matches_finite_differences(name):
    fn = FUNCTIONS[name]
    syms = sympy.symbols("p q", real=True)[: fn.arity]
    partials = fn.derivative(*syms)
    assert len(partials) == fn.arity
    a, b = _smooth_points(name, np.random.default_rng(7 + fn.opcode))
    point = [a, b][: fn.arity]
    for i, d in enumerate(partials):
        assert not d.has(sympy.Derivative), d
        lam = sympy.lambdify(syms, d, modules=[_DIRAC, "numpy"])
        value = np.broadcast_to(np.asarray(lam(*point), dtype=float), a.shape)
        h = 1e-6 * np.maximum(1.0, np.abs(point[i]))
        up = [p + h if j == i else p for j, p in enumerate(point)]
        down = [p - h if j == i else p for j, p in enumerate(point)]
        fd = (_numpy(name, *up) - _numpy(name, *down)) / (2 * h)
        np.testing.assert_allclose(value, fd, rtol=1e-5, atol=1e-6)


def test_derivative_of_known_functions():
    x, y = sympy.symbols("x y", real=True)
    assert FUNCTIONS["*"].derivative(x, y) == (y, x)
    assert FUNCTIONS["sin"].derivative(x) == (sympy.cos(x),)
    assert sympy.simplify(FUNCTIONS["/"].derivative(x, y)[1] + x / y**2) == 0


# ---------------------------------------------------------------- lookup
def test_unknown_function_lists_known_names():
    with pytest.raises(ValueError, match="nope") as info:
        get_function("nope")
    for name in NAMES:
        assert name in str(info.value)


@pytest.mark.parametrize("bad", [None, 3, ("+",)])
def test_non_string_name_raises_value_error(bad):
    with pytest.raises(ValueError, match="unknown function"):
        get_function(bad)


@pytest.mark.parametrize("alias", sorted(_ALIASES))
def test_aliases(alias):
    assert get_function(alias) is FUNCTIONS[_ALIASES[alias]]


def test_common_aliases():
    assert get_function("mul") is FUNCTIONS["*"]
    assert get_function("div") is FUNCTIONS["/"]
    assert get_function("add").name == "+"
    assert get_function("sin") is FUNCTIONS["sin"]


def test_resolve_functions_from_string():
    fns = resolve_functions("+,*,sin")
    assert [f.name for f in fns] == ["+", "*", "sin"]
    assert [f.name for f in resolve_functions(" + , mul ,sin,,")] == ["+", "*", "sin"]


def test_resolve_functions_deduplicates_keeping_order():
    assert [f.name for f in resolve_functions(["cos", "+", "add", "cos", "times"])] == [
        "cos", "+", "*"]
    assert resolve_functions(DEFAULT_FUNCTIONS) == tuple(FUNCTIONS[n] for n in DEFAULT_FUNCTIONS)


@pytest.mark.parametrize("empty", ["", " , ", []])
def test_resolve_functions_rejects_empty_set(empty):
    with pytest.raises(ValueError, match="empty"):
        resolve_functions(empty)


def test_resolve_functions_rejects_unknown_name():
    with pytest.raises(ValueError, match="'bogus'.*known functions"):
        resolve_functions("+,bogus")
