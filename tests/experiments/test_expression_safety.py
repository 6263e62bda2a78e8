"""Expression text is parsed, never evaluated: every entry point refuses hostile text cleanly.

A hostile string (attribute access, dunder names, calls of unknown names, lambdas,
comprehensions, f-strings, very long or deep text, mixed with valid fragments) must
give a one-line ``ValueError`` from each entry point -- and nothing it asks for may
happen: no sentinel file appears, no global is set.
"""

import builtins
import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator

import symid
from symid.baselines import GrayBoxRegressor
from symid.experiments import load_spec
from symid.experiments._spec import experiment_from_dict
from symid.expr import MAX_DEPTH, Call, Const, LinearModel, Var, compile_trees, parse, parse_sympy
from symid.metrics import expression_size, symbolic_solution
from symid.prior import Inequality, PriorFeature, parse_prior
from symid.sr import SNGPRegressor

ROOT = Path(symid.__file__).resolve().parent
GLOBAL = "SYMID_PWNED"

# ------------------------------------------------------------------ (a) the source
FORBIDDEN = {
    "sympify": r"\bsympify\(",
    "parse_expr": r"\bparse_expr\(",
    "eval": r"(?<!\w)eval\(",           # also pandas' DataFrame.eval(
    "exec": r"(?<!\w)exec\(",
    "compile": r"(?<![\w.])compile\(",  # the builtin, not re.compile(
    "__import__": r"__import__\(",
    "lambdify": r"\blambdify\(",
}
# (module, call): why it is not user text
ALLOWED = {
    ("estimation/_compiled.py", "exec"): "runs the source symid generates from its own node "
                                         "programs (opcodes, indices, float literals)",
    ("estimation/_compiled.py", "compile"): "the same generated source",
    ("expr/_honest.py", "lambdify"): "a SymPy object parse_sympy built from the model's "
                                     "own printed equation, to check it against predict()",
    ("metrics/_solution.py", "lambdify"): "SymPy code of an expression the parser built "
                                          "(or a caller's SymPy object), not text",
    ("testing.py", "lambdify"): "the SymPy expression of a fitted symid model",
}


def _calls(text: str) -> set[str]:
    return {name for name, pattern in FORBIDDEN.items() if re.search(pattern, text)}


def _found() -> set[tuple[str, str]]:
    out = set()
    for path in sorted(ROOT.rglob("*.py")):
        if "__pycache__" not in path.parts:
            rel = path.relative_to(ROOT).as_posix()
            out |= {(rel, name) for name in _calls(path.read_text())}
    return out


def test_no_code_running_call_outside_the_allow_list():
    unexpected = sorted(_found() - set(ALLOWED))
    assert not unexpected, f"calls that may evaluate text: {unexpected}"


def test_the_allow_list_is_used_and_the_scan_finds_calls():
    assert set(ALLOWED) <= _found(), "stale allow-list entries"
    planted = "x = sympy.sympify(t)\ny = pd.eval(t)\nexec(c)\nre.compile('a')\nliteral_eval(s)"
    assert _calls(planted) == {"sympify", "eval", "exec"}


# ------------------------------------------------------------------ hostile strings
def _payloads(sentinel: Path) -> list[str]:
    s = str(sentinel)
    return [
        f"__import__('os').system('touch {s}')",
        f"open('{s}', 'w').write('x')",
        f"exec(\"open('{s}', 'w')\")",
        f"eval(\"open('{s}', 'w')\")",
        f"(lambda: open('{s}', 'w'))()",
        f"[open('{s}', 'w') for _ in 'a']",
        f"f\"{{open('{s}', 'w')}}\"",
        f"setattr(__import__('builtins'), '{GLOBAL}', 1)",
        "x.__class__.__bases__[0].__subclasses__()",
        "getattr(x, '__class__')", "__builtins__", "x.real", "x[0]", "x if x else 1",
        "(x := 1)", "not x", "x and 1", "x < 1", "sin(*x)", "sin(x=1)", "'text'", "b'x'",
        "1j", "1e999", "True", "None", "...", "{x}", "{1: x}", "[x]", "(x, 1)",
        "sympify('x')", "Symbol('x')", "S('x')", "gamma(x)", "x @ x", "x // 2", "x % 2",
        "x ^ 2", "~x", "x << 1", "yield x", "await x", "x\x00", "",
        "*".join(["x"] * 5000),
        "(" * 300 + "x" + ")" * 300,
        "sin(" * 250 + "x" + ")" * 250,
        "-" * 3000 + "x",
        "x**" * 3000 + "x",
        "1" * 5000,
        "x+" * 60_000 + "x",
    ]


VALID = ["x", "sin(x)", "2.5*x", "x**2", "cos(x) + 1", "abs(x)", "pi*x"]
WRAPS = ["{p}", "{v} + {p}", "{p} * {v}", "sin({p})", "({v}) / ({p})", "-({p})",
         "{v} - exp({p})"]


def hostile(sentinel: Path):
    """Strategy: a hostile payload, alone or inside valid expression fragments."""
    return st.builds(lambda wrap, valid, payload: wrap.format(v=valid, p=payload),
                     st.sampled_from(WRAPS), st.sampled_from(VALID),
                     st.sampled_from(_payloads(sentinel)))


def _toml_string(text: str) -> str:
    out = []
    for c in text:
        if c in '"\\':
            out.append("\\" + c)
        elif ord(c) < 0x20 or ord(c) == 0x7F:
            out.append(f"\\u{ord(c):04x}")
        else:
            out.append(c)
    return '"' + "".join(out) + '"'


def _feature_toml(text: str) -> str:
    return f"# prior\n[[feature]]\ndecompose = false\nexpression = {_toml_string(text)}\n"


def _bound_toml(text: str) -> str:
    return (f'[[constraint]]\ntype = "invariant"\nvariable = "x"\n\n[[constraint]]\n'
            f'type = "inequality"\nop = "<"\nn_samples = 5\nbound = {_toml_string(text)}\n')


def _study(text: str) -> dict:
    return {"name": "hostile", "problems": [
        {"name": "robot", "system": "mobile-robot", "protocol": "uniform",
         "options": {"n_samples": 12}, "variables": ["x"]}],
        "methods": [{"name": "sngp", "params": {"n_epochs": 1},
                     "per_variable": {"x": {"prior_features": ["vf", text]}}}]}


X = np.random.default_rng(0).uniform(-1.0, 1.0, size=(12, 1))
Y = 2.0 * X[:, 0]
TINY = {"population_size": 20, "n_epochs": 1, "epoch_length": 20, "n_restarts": 1}

ENTRY_POINTS = {
    "parse": lambda t: parse(t, ["x"]),
    "parse_sympy": lambda t: parse_sympy(t),
    "PriorFeature": lambda t: PriorFeature(t).trees(["x"]),
    "Inequality": lambda t: Inequality("<", t),
    "SNGPRegressor.fit": lambda t: SNGPRegressor(prior_features=[t], **TINY).fit(X, Y),
    "GrayBoxRegressor.fit": lambda t: GrayBoxRegressor([t]).fit(X, Y),
    "TOML feature": lambda t: parse_prior(_feature_toml(t), "hostile.toml"),
    "TOML bound": lambda t: parse_prior(_bound_toml(t), "hostile.toml"),
    "study prior_features": lambda t: experiment_from_dict(_study(t), "study.toml"),
    "symbolic_solution truth": lambda t: symbolic_solution("x", t, 0.9),
    "symbolic_solution model": lambda t: symbolic_solution(t, "x", 0.9),
    "expression_size": expression_size,
    "LinearModel": lambda t: LinearModel(0.0, [1.0], [t], ["x"]),
}


@pytest.fixture(scope="module")
def sentinel(tmp_path_factory):
    return tmp_path_factory.mktemp("hostile") / "SENTINEL"


def _assert_refused(entry, text, sentinel) -> str:
    with pytest.raises(ValueError) as info:
        ENTRY_POINTS[entry](text)
    message = str(info.value)
    assert "\n" not in message and len(message) < 2000, message
    assert not sentinel.exists(), f"{entry} ran {text!r}"
    assert not hasattr(builtins, GLOBAL), f"{entry} ran {text!r}"
    return message


@pytest.mark.parametrize("entry", sorted(ENTRY_POINTS))
def test_hostile_text_is_a_clean_error_and_runs_nothing(entry, sentinel):
    @settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow],
              database=None)
    @given(text=hostile(sentinel))
    def check(text):
        _assert_refused(entry, text, sentinel)

    check()


@pytest.mark.parametrize("entry", sorted(ENTRY_POINTS))
def test_every_payload_alone_is_refused(entry, sentinel):
    for text in _payloads(sentinel):
        _assert_refused(entry, text, sentinel)


def test_messages_name_the_construct_and_the_place(sentinel):
    message = _assert_refused("PriorFeature", f"x + __import__('os').system('touch "
                                              f"{sentinel}')", sentinel)
    assert message.startswith("prior feature") and "column 5" in message
    assert "__import__('os').system" in message
    assert "attribute access" in _assert_refused("parse", "x.__class__", sentinel)
    assert "lambda" in _assert_refused("parse_sympy", "lambda: 1", sentinel)
    assert "f-string" in _assert_refused("parse_sympy", "f'{x}'", sentinel)
    assert "comprehension" in _assert_refused("parse_sympy", "[x for x in y]", sentinel)
    assert "unknown function 'open'" in _assert_refused("parse_sympy", "open('f')", sentinel)
    assert "reserved" in _assert_refused("parse_sympy", "__builtins__", sentinel)
    assert "too long" in _assert_refused("parse_sympy", "x+" * 60_000 + "x", sentinel)
    # TOML: the file and the line of the key
    text = "x.__class__"
    assert _assert_refused("TOML feature", text, sentinel).startswith(
        "hostile.toml line 4 (feature 1): expression 'x.__class__'")
    assert _assert_refused("TOML bound", text, sentinel).startswith(
        "hostile.toml line 9 (constraint 2): bound 'x.__class__'")
    assert "study.toml: method 'sngp' prior_features" in _assert_refused(
        "study prior_features", text, sentinel)


def test_a_study_file_names_the_line_of_a_bad_prior_feature(tmp_path, sentinel):
    spec = tmp_path / "study.toml"
    spec.write_text('name = "s"\n[[problems]]\nname = "robot"\nsystem = "mobile-robot"\n'
                    'protocol = "uniform"\nvariables = ["x"]\n[[methods]]\nname = "pf"\n'
                    f'params = {{prior_features = ["vf*cos(phi)", '
                    f'"open(\'{sentinel}\', \'w\')"]}}\n')
    with pytest.raises(ValueError, match=r"study.toml line 9: method 'pf' prior_features"
                                         r".*unknown function 'open'"):
        load_spec(spec)
    assert not sentinel.exists()


@pytest.mark.parametrize("estimator", ["MGGPRegressor", "BOSNGPRegressor"])
def test_other_estimators_refuse_hostile_prior_features(estimator, sentinel):
    cls = getattr(symid, estimator)
    payload = f"__import__('os').system('touch {sentinel}')"
    with pytest.raises(ValueError, match="prior feature"):
        cls(prior_features=["x", payload], population_size=20, random_state=0).fit(X, Y)
    assert not sentinel.exists()


def test_valid_text_keeps_working():
    assert [str(t) for t in PriorFeature("vf*cos(phi)").trees(["phi", "vf"])] == [
        "vf * cos(phi)"]
    assert str(parse_sympy("x**2/2 + E*cos(y) - pi")) == "x**2/2 + E*cos(y) - pi"
    assert {s.name for s in parse_sympy("E*x", ["E", "x"]).free_symbols} == {"E", "x"}
    assert symbolic_solution("0.398942*exp(-t**2/2)", "exp(-t**2/2)/sqrt(2*pi)", 0.9)
    pk, features = parse_prior(_bound_toml("0.5*x + 1"), "ok.toml", variables=["x"])
    assert len(pk) == 2 and features == []


class _Fitted(BaseEstimator):
    """A stand-in for a fitted estimator (srbench.model needs an estimator with ``model_``)."""

    def __init__(self):
        self.model_ = LinearModel(0.0, [2.0], ["x0"], ["x0"])

    def fit(self, X, y):
        return self


@pytest.mark.parametrize("column", ["__import__('os').system('x')", "x-1", "lambda", "__x"])
def test_srbench_refuses_column_names_its_parser_would_run_or_misread(column):
    import pandas as pd

    from symid import srbench

    assert srbench.model(_Fitted(), pd.DataFrame({"a": [1.0]})) == "2.0*a"
    with pytest.raises(ValueError, match="not a plain identifier"):
        srbench.model(_Fitted(), pd.DataFrame({column: [1.0]}))


# ------------------------------------------------------------------ (c) depth and size
PRODUCT = "*".join(["x"] * 5000)


@pytest.mark.parametrize("entry", sorted(ENTRY_POINTS))
def test_a_product_of_5000_factors_is_a_clean_error(entry, sentinel):
    assert "nested too deeply" in _assert_refused(entry, PRODUCT, sentinel)


def test_a_model_file_with_a_5000_factor_feature_is_a_clean_error(tmp_path):
    path = tmp_path / "deep.json"
    LinearModel(0.5, [1.0], ["x"], ["x"]).save(path)
    doc = json.loads(path.read_text())
    doc["features"] = [PRODUCT]
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="deep.json.*nested too deeply") as info:
        symid.load(path)
    assert "\n" not in str(info.value)


def test_trees_built_in_python_deeper_than_any_limit_fail_cleanly():
    tree = Var("x")
    for _ in range(4999):
        tree = Call("*", (tree, Var("x")))
    assert tree.depth == 5000 and tree.size == 9999
    assert tree.variables() == {"x"}
    for action in (lambda: str(tree), lambda: tree.sympy(),
                   lambda: compile_trees([tree], ["x"])):
        with pytest.raises(ValueError, match="5000 levels"):
            action()
    with pytest.raises(ValueError, match=f"feature 1 is nested 5000 levels deep; at most "
                                         f"{MAX_DEPTH}"):
        LinearModel(0.0, [1.0], [tree], ["x"])


@settings(max_examples=15, deadline=None)
@given(spine=st.lists(st.sampled_from(["sin", "cos", "exp", "square", "+", "*", "/", "-"]),
                      min_size=MAX_DEPTH - 1, max_size=MAX_DEPTH - 1),
       left=st.lists(st.booleans(), min_size=MAX_DEPTH - 1, max_size=MAX_DEPTH - 1))
def test_the_deepest_accepted_model_prints_parses_predicts_and_round_trips(spine, left):
    tree = Var("x")
    for name, first in zip(spine, left, strict=True):
        if name in "+*/-":
            tree = Call(name, (tree, Const(-0.5)) if first else (Var("y"), tree))
        else:
            tree = Call(name, (tree,))
    assert tree.depth == MAX_DEPTH
    model = LinearModel(0.0, [1.0], [tree], ["x", "y"])
    assert parse(str(tree), ["x", "y"]) == tree
    # the file's text (not its SymPy "equation", which SymPy is slow to make this deep)
    doc = {"intercept": 0.0, "coefficients": [1.0], "features": [str(tree)],
           "variables": ["x", "y"]}
    again = LinearModel.from_dict(json.loads(json.dumps(doc)))
    assert again.features == model.features
    data = np.random.default_rng(0).uniform(-1.0, 1.0, size=(5, 2))
    assert np.array_equal(again.predict(data), model.predict(data), equal_nan=True)
    deeper = Call("sin", (tree,))
    with pytest.raises(ValueError, match="nested too deeply"):
        parse(str(deeper), ["x", "y"])


# ------------------------------------------------------------------ the real CLI
def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "symid", *map(str, args)], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def _assert_one_line_error(result, sentinel, *needles):
    out = result.stdout + result.stderr
    assert result.returncode != 0, out
    assert "Traceback" not in out, out
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), out
    for needle in needles:
        assert needle in lines[0], out
    assert not sentinel.exists()


@pytest.fixture(scope="module")
def data_csv(tmp_path_factory):
    path = tmp_path_factory.mktemp("cli") / "data.csv"
    path.write_text("x,y\n" + "".join(f"{v},{2 * v}\n" for v in np.linspace(-1, 1, 12)))
    return path


@pytest.mark.parametrize(("kind", "needle"), [
    ("feature", "hostile.toml line 4 (feature 1): expression"),
    ("bound", "hostile.toml line 9 (constraint 2): bound"),
])
def test_cli_fit_refuses_a_hostile_prior_file(kind, needle, data_csv, sentinel):
    payload = f"x + __import__('os').system('touch {sentinel}')"
    prior = data_csv.parent / "hostile.toml"
    prior.write_text(_feature_toml(payload) if kind == "feature" else _bound_toml(payload))
    method = ["--method", "bosngp"] if kind == "bound" else []
    result = _cli("fit", data_csv, "--target", "y", "--prior", prior, *method,
                  cwd=data_csv.parent)
    _assert_one_line_error(result, sentinel, needle, "__import__")


def test_cli_show_refuses_a_model_with_a_5000_factor_feature(data_csv, sentinel):
    path = data_csv.parent / "deep.json"
    LinearModel(0.5, [1.0], ["x"], ["x"]).save(path)
    doc = json.loads(path.read_text())
    doc["features"] = [PRODUCT]
    path.write_text(json.dumps(doc))
    _assert_one_line_error(_cli("show", path, cwd=data_csv.parent), sentinel,
                           "nested too deeply")


def test_cli_reproduce_refuses_a_hostile_study(data_csv, sentinel):
    spec = data_csv.parent / "study.toml"
    spec.write_text('name = "s"\n[[problems]]\nname = "robot"\nsystem = "mobile-robot"\n'
                    'protocol = "uniform"\noptions = {n_samples = 12}\nvariables = ["x"]\n'
                    '[[methods]]\nname = "pf"\n'
                    f'params = {{n_epochs = 1, prior_features = '
                    f'["__import__(\'os\').system(\'touch {sentinel}\')"]}}\n')
    result = _cli("reproduce", spec, "--db", data_csv.parent / "runs.db", "-q",
                  cwd=data_csv.parent)
    _assert_one_line_error(result, sentinel, "study.toml line 10: method 'pf'")
