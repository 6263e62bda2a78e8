"""Expression trees, LinearModel and JSON persistence."""

import json

import numpy as np
import pandas as pd
import pytest
import sympy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import symid
from symid.expr import (
    FUNCTIONS,
    Call,
    Const,
    LinearModel,
    Var,
    compile_trees,
    parse,
    substitute,
    tree_from_nodes,
)
from symid.expr.kernels import apply_op, run_program_point

VARIABLES = ["x", "y", "phi", "vf", "va"]
BINARY = sorted(n for n, f in FUNCTIONS.items() if f.arity == 2)
UNARY = sorted(n for n, f in FUNCTIONS.items() if f.arity == 1)


def trees(binary=BINARY, unary=UNARY, constants=None, max_leaves=12):
    """Hypothesis strategy of random expression trees over VARIABLES."""
    if constants is None:
        constants = st.floats(allow_nan=False, allow_infinity=False)
    leaves = st.one_of(st.sampled_from(VARIABLES).map(Var), constants.map(Const))

    def extend(children):
        options = []
        if binary:
            options.append(st.builds(lambda f, a, b: Call(f, (a, b)),
                                     st.sampled_from(binary), children, children))
        if unary:
            options.append(st.builds(lambda f, a: Call(f, (a,)), st.sampled_from(unary), children))
        return st.one_of(options)

    return st.recursive(leaves, extend, max_leaves=max_leaves)


def _reference_eval(e, data):
    """Straightforward recursive evaluation, one compiled operation per tree node."""
    if isinstance(e, Var):
        return data[e.name]
    if isinstance(e, Const):
        return np.full(len(data["x"]), e.value)
    args = [_reference_eval(a, data) for a in e.args]
    out = np.empty_like(args[0])
    apply_op(FUNCTIONS[e.function].opcode, args[0], args[-1], out)
    return out


def _data(rng, n=40, low=-1.0, high=1.0):
    return {v: rng.uniform(low, high, n) for v in VARIABLES}


# ------------------------------------------------------------ trees & text
@settings(max_examples=300, deadline=None)
@given(e=trees())
def test_parse_print_round_trip(e):
    text = str(e)
    back = parse(text)
    assert back == e, text
    assert hash(back) == hash(e)
    assert parse(text, variables=VARIABLES) == e
    assert back.depth == e.depth and back.size == e.size
    assert back.variables() == e.variables() <= set(VARIABLES)


@settings(max_examples=100, deadline=None)
@given(e=trees())
def test_to_string_with_precision_parses_to_same_shape(e):
    back = parse(e.to_string(precision=3))
    assert back.depth == e.depth and back.size == e.size
    assert back.variables() == e.variables()


@pytest.mark.parametrize(("text", "tree"), [
    ("x - (y - phi)", Call("-", (Var("x"), Call("-", (Var("y"), Var("phi")))))),
    ("x - y - phi", Call("-", (Call("-", (Var("x"), Var("y"))), Var("phi")))),
    ("x / (y * phi)", Call("/", (Var("x"), Call("*", (Var("y"), Var("phi")))))),
    ("(x + y) * phi", Call("*", (Call("+", (Var("x"), Var("y"))), Var("phi")))),
    ("vf * cos(phi)", Call("*", (Var("vf"), Call("cos", (Var("phi"),))))),
    ("-x", Call("*", (Const(-1.0), Var("x")))),
    ("-2.5", Const(-2.5)),
    ("mul(x, 2)", Call("*", (Var("x"), Const(2.0)))),
    ("sq(x)", Call("square", (Var("x"),))),
])
def test_parse_examples(text, tree):
    assert parse(text) == tree
    assert parse(str(tree)) == tree


@pytest.mark.parametrize(("text", "match"), [
    ("x +", "cannot parse"),
    ("", "cannot parse"),
    ("foo(x)", "unknown function 'foo'"),
    ("sin(x, y)", "takes 1 operand"),
    ("x ** 4", "unsupported.*other than \\*\\* 2 and \\*\\* 3"),
    ("x ** 0.5", "unsupported"),
    ("x ** y", "unsupported"),
    ("x.y", "unsupported"),
    ("sin(x=1)", "unsupported"),
    ("1j", "unsupported"),
    ("z + x", "unknown variable 'z'"),
])
def test_parse_errors(text, match):
    with pytest.raises(ValueError, match=match):
        parse(text, variables=VARIABLES)


def test_squares_and_cubes_are_their_functions():
    assert parse("x ** 2") == Call("square", (Var("x"),))
    assert parse("(x + y) ** 3") == Call("cube", (Call("+", (Var("x"), Var("y"))),))


def test_call_checks_arity_and_normalises_aliases():
    with pytest.raises(ValueError, match="takes 2 operand"):
        Call("+", (Var("x"),))
    with pytest.raises(ValueError, match="unknown function"):
        Call("nope", (Var("x"),))
    assert Call("times", (Var("x"), Var("y"))).function == "*"


def test_depth_size_variables():
    e = parse("vf * cos(phi) + 0.5")
    assert e.depth == 4 and e.size == 6
    assert e.variables() == {"vf", "phi"}
    assert Var("x").depth == 1 and Const(1.0).size == 1


# ---------------------------------------------------------------- compiling
@settings(max_examples=100, deadline=None)
@given(es=st.lists(trees(), min_size=1, max_size=4))
def test_compiled_program_matches_reference_and_rebuilds_trees(es):
    data = _data(np.random.default_rng(0), n=17, low=-3.0, high=3.0)
    X = np.column_stack([data[v] for v in VARIABLES])
    prog = compile_trees(es, VARIABLES)
    assert prog.roots.shape == (len(es),)
    for k in range(prog.ops.shape[0]):        # feed-forward: operands lie to the left
        if prog.ops[k] >= 2:
            assert prog.arg0[k] < k and prog.arg1[k] < k
    values = prog.evaluate(X)
    for i, e in enumerate(es):
        np.testing.assert_array_equal(values[i], _reference_eval(e, data))
        rebuilt = tree_from_nodes(prog.ops, prog.arg0, prog.arg1, prog.constants, VARIABLES,
                                  prog.roots[i])
        assert rebuilt == e


@settings(max_examples=100, deadline=None)
@given(es=st.lists(trees(), min_size=1, max_size=4),
       coef=st.lists(st.floats(-3, 3), min_size=4, max_size=4))
def test_substituted_model_is_the_model_of_the_substituted_values(es, coef):
    """``sin_q`` and ``cos_q`` (here ``x`` and ``y``) replaced by ``sin(q)``, ``cos(q)``:
    the new model at ``q`` is the old one at ``(sin q, cos q)``, bit for bit."""
    model = LinearModel(0.5, coef[:len(es)], es, VARIABLES)
    mapping = {"x": Call("sin", (Var("q"),)), "y": Call("cos", (Var("q"),))}
    new = model.substituted(["q", "phi", "vf", "va"], mapping)
    assert new.variables == ("q", "phi", "vf", "va")
    assert all(f.variables() <= set(new.variables) for f in new.features)
    q = np.random.default_rng(1).uniform(-4, 4, 23)
    rest = _data(np.random.default_rng(2), n=23, low=-3.0, high=3.0)
    sin_q, cos_q = compile_trees([mapping["x"], mapping["y"]], ["q"]).evaluate(q[:, None])
    old_rows = np.column_stack([sin_q, cos_q, rest["phi"], rest["vf"], rest["va"]])
    new_rows = np.column_stack([q, rest["phi"], rest["vf"], rest["va"]])
    with np.errstate(all="ignore"):
        np.testing.assert_array_equal(new.predict(new_rows), model.predict(old_rows))
    assert substitute(Var("phi"), mapping) == Var("phi")


@settings(deadline=None)
@given(es=st.lists(trees(), min_size=1, max_size=4))
def test_one_point_evaluation_equals_the_vectorised_one(es):
    # the compiled one-state evaluator (trajectories, filtering) computes exactly what
    # the sample-vectorised evaluator does, protections included
    data = _data(np.random.default_rng(3), n=9, low=-3.0, high=3.0)
    X = np.column_stack([data[v] for v in VARIABLES])
    X[0] = [0.0, 1e6, -1e-13, 800.0, -0.0]      # protection bands, far trig arguments
    prog = compile_trees(es, VARIABLES)
    expected = prog.evaluate(X)
    values = np.empty(prog.ops.shape[0])
    for s, x in enumerate(X):
        run_program_point(prog.ops, prog.arg0, prog.arg1, prog.constants, x.copy(), values)
        np.testing.assert_array_equal(values[prog.roots], expected[:, s])


def test_gradient_is_the_exact_derivative():
    m = LinearModel(0.5, [1.0, 0.05, -2.0], ["x", "vf * cos(phi)", "square(va)"],
                    ["x", "vf", "phi", "va"])
    Z = np.array([[1.0, 2.0, 0.3, -0.4], [0.0, -1.0, 2.0, 0.7]])
    expected = np.column_stack([np.ones(2), 0.05 * np.cos(Z[:, 2]),
                                -0.05 * Z[:, 1] * np.sin(Z[:, 2]), -4.0 * Z[:, 3]])
    np.testing.assert_allclose(m.gradient(Z), expected, rtol=1e-13, atol=1e-15)
    assert LinearModel(1.0, [], [], ["x"]).gradient([[3.0]]).tolist() == [[0.0]]


def test_compile_shares_subtrees():
    e = parse("sin(x) * sin(x) + sin(x)")
    prog = compile_trees([e, parse("sin(x)")], VARIABLES)
    assert prog.ops.shape[0] == 4          # x, sin(x), sin(x) * sin(x), +
    assert prog.roots[1] == 1


def test_compile_unknown_variable():
    with pytest.raises(ValueError, match="'q'"):
        compile_trees([Var("q")], VARIABLES)


# ----------------------------------------------------------- LinearModel
SMOOTH_CONSTANTS = st.sampled_from([0.25, 0.5, 1.0, 1.5, 2.0, -0.5, -1.0, -2.0])


@settings(max_examples=80, deadline=None)
@given(
    features=st.lists(
        trees(binary=["+", "-", "*"], unary=["sin", "cos", "tanh", "square", "cube"],
              constants=SMOOTH_CONSTANTS, max_leaves=6),
        min_size=0, max_size=4),
    coefs=st.lists(st.floats(-3, 3), min_size=4, max_size=4),
    intercept=st.floats(-3, 3),
)
def test_predict_equals_lambdified_sympy(features, coefs, intercept):
    m = LinearModel(intercept, coefs[: len(features)], features, VARIABLES)
    X = np.random.default_rng(1).uniform(-1, 1, (30, len(VARIABLES)))
    lam = sympy.lambdify([sympy.Symbol(v, real=True) for v in VARIABLES], m.sympy(), "numpy")
    expected = np.broadcast_to(np.asarray(lam(*X.T), dtype=float), (30,))
    scale = np.abs(m.feature_values(X)) @ np.abs(m.coefficients) + abs(m.intercept) + 1.0
    np.testing.assert_array_less(np.abs(m.predict(X) - expected), 1e-9 * scale)


def test_predict_equals_lambdified_sympy_with_protected_functions_on_safe_domain():
    feats = ["x / (y + 3.0)", "log(vf + 2.0)", "sqrt(phi * phi + 1.0)", "exp(va) * sign(x)",
             "tan(0.5 * phi)"]
    m = LinearModel(0.3, [1.0, -2.0, 0.5, 0.25, 1.5], feats, VARIABLES)
    X = np.random.default_rng(2).uniform(-1, 1, (50, len(VARIABLES)))
    lam = sympy.lambdify([sympy.Symbol(v, real=True) for v in VARIABLES], m.sympy(), "numpy")
    np.testing.assert_allclose(m.predict(X), lam(*X.T), rtol=1e-12, atol=1e-12)


def test_linear_model_basics():
    m = LinearModel(0.0, [1.0, 0.05], ["x", "vf * cos(phi)"], ["x", "vf", "phi"],
                    target="x_next")
    assert m.n_features == 2 and m.complexity == 5
    np.testing.assert_allclose(m.predict([[1.0, 2.0, 0.0]]), [1.1])
    np.testing.assert_allclose(m.predict([1.0, 2.0, 0.0]), [1.1])       # one sample
    np.testing.assert_allclose(m.feature_values([[1.0, 2.0, 0.0]]), [[1.0, 2.0]])
    text = m.to_string(precision=3)
    assert text.startswith("x_next = ")
    assert parse(m.to_string(lhs=False)).variables() == {"x", "vf", "phi"}
    assert "LinearModel(" in repr(m)


def test_constant_model():
    m = LinearModel(2.5, [], [], ["a", "b"])
    np.testing.assert_array_equal(m.predict(np.zeros((4, 2))), np.full(4, 2.5))
    assert m.complexity == 0 and m.feature_values(np.zeros((3, 2))).shape == (3, 0)


def test_linear_model_validation():
    with pytest.raises(ValueError, match="2 features but 1 coefficients"):
        LinearModel(0.0, [1.0], ["x", "y"], ["x", "y"])
    with pytest.raises(ValueError, match="unknown variable 'z'"):
        LinearModel(0.0, [1.0], ["z"], ["x", "y"])
    m = LinearModel(0.0, [1.0], ["x"], ["x", "y"])
    with pytest.raises(ValueError, match="shape"):
        m.predict(np.zeros((3, 3)))


def test_to_string_uses_variable_names_and_latex_is_text():
    names = ["pos_x", "theta", "omega"]
    m = LinearModel(0.1, [2.0, -0.5], ["pos_x * cos(theta)", "square(omega)"], names,
                    target="pos_x_next")
    text = m.to_string()
    for name in names:
        assert name in text
    assert text.startswith("pos_x_next = ")
    assert str(m) == text
    tex = m.latex()
    assert isinstance(tex, str) and "\\cos" in tex and "\\theta" in tex and "omega" in tex
    assert isinstance(m.latex(precision=None), str)
    assert m.sympy().free_symbols == {sympy.Symbol(n, real=True) for n in names}


def test_dataframe_input_is_matched_by_column_name():
    m = LinearModel(0.5, [1.0, 2.0], ["a * sin(b)", "c"], ["a", "b", "c"])
    X = np.random.default_rng(3).normal(size=(20, 3))
    df = pd.DataFrame(X, columns=["a", "b", "c"])
    shuffled = df[["c", "a", "b"]].assign(extra=np.arange(20.0))
    expected = m.predict(X)
    np.testing.assert_array_equal(m.predict(df), expected)
    np.testing.assert_array_equal(m.predict(shuffled), expected)
    np.testing.assert_array_equal(m.feature_values(shuffled), m.feature_values(X))
    with pytest.raises(ValueError, match="'b'"):
        m.predict(df[["a", "c"]])


# ------------------------------------------------------------------ JSON
@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    features=st.lists(trees(), min_size=0, max_size=4),
    coefs=st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=4, max_size=4),
    intercept=st.floats(allow_nan=False, allow_infinity=False),
)
def test_json_round_trip_is_exact(tmp_path_factory, features, coefs, intercept):
    m = LinearModel(intercept, coefs[: len(features)], features, VARIABLES, target="out",
                    units={"x": "m", "out": "m"},
                    metadata={"n": np.int64(3), "err": np.float64(0.5), "bad": float("inf"),
                              "list": (1, 2.5)})
    path = tmp_path_factory.mktemp("json") / "model.json"
    m.save(path)
    back = symid.load(path)
    assert isinstance(back, LinearModel)
    assert back.features == m.features
    assert back.variables == m.variables and back.target == "out"
    assert back.intercept == m.intercept
    np.testing.assert_array_equal(back.coefficients, m.coefficients)
    assert back.to_string() == m.to_string()
    assert back.to_string(precision=None) == m.to_string(precision=None)
    assert back.units == m.units
    assert back.metadata == {"n": 3, "err": 0.5, "bad": "inf", "list": [1, 2.5]}
    X = np.random.default_rng(4).uniform(-2, 2, (25, len(VARIABLES)))
    with np.errstate(all="ignore"):
        np.testing.assert_array_equal(back.predict(X), m.predict(X))
    doc = json.loads(path.read_text())
    assert doc["format"] == "symid" and doc["kind"] == "LinearModel"


def _write(path, text):
    path.write_text(text)
    return path


@pytest.mark.parametrize(("content", "match"), [
    ("this is not json {", "not valid JSON"),
    ("[1, 2, 3]", "not a symid file"),
    ('{"format": "other", "kind": "LinearModel"}', "not a symid file"),
    ('{"kind": "LinearModel"}', "not a symid file"),
    ('{"format": "symid", "format_version": 1, "kind": "Spaceship"}', "unknown kind 'Spaceship'"),
    ('{"format": "symid", "format_version": 1}', "unknown kind None"),
    ('{"format": "symid", "format_version": 99, "kind": "LinearModel"}', "newer"),
    ('{"format": "symid", "format_version": 1, "kind": "LinearModel"}', "invalid LinearModel"),
    ('{"format": "symid", "format_version": 1, "kind": "LinearModel", "intercept": 0,'
     ' "coefficients": [1], "features": ["nope(x)"], "variables": ["x"]}', "invalid LinearModel"),
])
def test_bad_files_raise_value_error_naming_the_path(tmp_path, content, match):
    path = _write(tmp_path / "bad_model.json", content)
    with pytest.raises(ValueError, match=match) as info:
        symid.load(path)
    assert str(path) in str(info.value)
    with pytest.raises(ValueError):
        symid.load(str(path))


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.json"):
        symid.load(tmp_path / "missing.json")


def test_non_finite_numbers_are_neither_saved_nor_loaded(tmp_path):
    m = LinearModel(np.inf, [np.nan, -np.inf, 1.0], ["x", "sin(y)", "x * y"], ["x", "y"])
    with pytest.raises(ValueError, match="cannot save the LinearModel: intercept is not"):
        m.save(tmp_path / "m.json")
    assert not (tmp_path / "m.json").exists()
    # a model file is validated, not trusted: a non-finite coefficient is no model
    good = LinearModel(1.0, [2.0, 3.0, 1.0], ["x", "sin(y)", "x * y"], ["x", "y"])
    good.save(tmp_path / "g.json")
    text = (tmp_path / "g.json").read_text().replace('"intercept": 1.0', '"intercept": NaN')
    (tmp_path / "g.json").write_text(text)
    with pytest.raises(ValueError, match="intercept is not a finite number"):
        symid.load(tmp_path / "g.json")


# ------------------------------------------------------------ derivatives
SMOOTH_UNARY = ["square", "cube", "sin", "cos", "tanh", "exp"]


@settings(max_examples=150, deadline=None)
@given(e=trees(binary=["+", "-", "*"], unary=SMOOTH_UNARY,
               constants=st.floats(-2.0, 2.0), max_leaves=8),
       var=st.sampled_from(VARIABLES))
def test_derivative_tree_matches_central_differences(e, var):
    from symid.expr import derivative

    rng = np.random.default_rng(0)
    data = _data(rng, n=20, low=-0.8, high=0.8)
    X = np.column_stack([data[v] for v in VARIABLES])
    d = compile_trees([derivative(e, var)], VARIABLES).evaluate(X)[0]
    f = compile_trees([e], VARIABLES)
    j = VARIABLES.index(var)
    h = 1e-5
    plus, minus = X.copy(), X.copy()
    plus[:, j] += h
    minus[:, j] -= h
    fd = (f.evaluate(plus)[0] - f.evaluate(minus)[0]) / (2 * h)
    scale = 1.0 + np.abs(f.evaluate(X)[0]) + np.abs(fd)
    assert np.all(np.abs(d - fd) <= 1e-5 * scale), str(e)


def test_derivative_of_protected_and_piecewise_functions():
    from symid.expr import derivative

    x = np.array([[-2.0], [-0.5], [0.7], [3.0]])
    for text, expected in (("sign(x)", 0 * x[:, 0]), ("log(x)", 1 / x[:, 0]),
                           ("sqrt(x)", np.sign(x[:, 0]) / (2 * np.sqrt(np.abs(x[:, 0])))),
                           ("tan(x)", 1 / np.cos(x[:, 0]) ** 2),
                           ("x / square(x)", -1 / x[:, 0] ** 2)):
        d = compile_trees([derivative(parse(text, ["x"]), "x")], ["x"]).evaluate(x)[0]
        np.testing.assert_allclose(d, expected, rtol=1e-12, err_msg=text)


def test_printing_keeps_ordinary_terms_beside_huge_coefficients():
    # an ill-conditioned fit: a 1e15 coefficient on a tiny feature, ordinary terms beside it
    m = LinearModel(0.3, [-4.8e15, 0.87, 0.019], ["cube(cube(x))", "x", "v"], ["x", "v"])
    text = m.to_string(precision=6)
    assert "0.87*x" in text and "0.019*v" in text and "0.3" in text
    debris = LinearModel(2.8e-17, [1.0, 0.05], ["x", "v"], ["x", "v"])
    assert debris.to_string(precision=6) == "y = 0.05*v + x"
