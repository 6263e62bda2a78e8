"""Prior knowledge: constraint samples, C_c, prior features, TOML specs, the papers' specs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.expr import compile_trees
from symid.prior import (
    Equality,
    Inequality,
    Invariant,
    Monotonic,
    PriorFeature,
    PriorKnowledge,
    Symmetric,
    drone_prior,
    load_target_priors,
    magman_prior,
    parse_prior,
    parse_target_priors,
    turtlebot_prior,
)

ROBOT = ("x", "y", "phi", "vf", "va")
ROBOT_BOUNDS = {"x": (-1, 1), "y": (-1, 1), "phi": (-np.pi, np.pi), "vf": (0, 0.3),
                "va": (-1, 1)}


def robot_model(name, bias=0.0, scale=1.0):
    j = ROBOT.index(name)

    def f(X):
        x, y, phi, vf, va = X.T
        step = {"x": 0.05 * vf * np.cos(phi), "y": 0.05 * vf * np.sin(phi), "phi": 0.05 * va}
        return scale * X[:, j] + step[name] + bias
    return f


@pytest.mark.parametrize("variable", ["x", "y", "phi"])
def test_true_turtlebot_models_satisfy_the_papers_prior(variable):
    cs = turtlebot_prior(variable).samples(ROBOT, ROBOT_BOUNDS, seed=0)
    assert cs.violation(robot_model(variable)) < 1e-15
    assert np.isclose(cs.violation(robot_model(variable, bias=0.01)), 0.01)
    assert cs.n_samples == (150 if variable != "phi" else 50)  # types a-c or d, 50 each


def test_samples_are_pinned_bounded_and_seeded():
    pk = PriorKnowledge([Invariant("x", pinned={"vf": 0.0, "va": 0.0}, n_samples=40),
                         Monotonic("x", domain={"x": (0.0, 0.5)}, n_samples=30)],
                        domain={"phi": (0.0, 1.0)})
    a = pk.samples(ROBOT, ROBOT_BOUNDS, seed=3)
    b = pk.samples(ROBOT, ROBOT_BOUNDS, seed=3)
    X = a.samples[0]["X"]
    assert np.all(X[:, 3] == 0) and np.all(X[:, 4] == 0) and X.shape == (40, 5)
    assert np.all((X[:, 2] >= 0) & (X[:, 2] <= 1))
    assert np.all((a.samples[1]["X"][:, 0] >= 0) & (a.samples[1]["X"][:, 0] <= 0.5))
    assert all(np.array_equal(p["X"], q["X"]) for p, q in zip(a.samples, b.samples,
                                                            strict=True))
    assert a.n_samples == 70


def test_each_constraint_type_measures_its_violation():
    xs = ("d",)
    bounds = {"d": (0.01, 1.0)}

    def cc(constraint, f):
        return PriorKnowledge([constraint]).samples(xs, bounds, seed=0).violation(f)

    assert cc(Inequality("<", 0.0), lambda X: -X[:, 0]) == 0.0
    assert np.isclose(cc(Inequality("<", 0.0), lambda X: np.full(len(X), 2.0)), 2.0)
    assert cc(Inequality(">=", "d**2"), lambda X: X[:, 0]) == 0.0          # d >= d^2 on (0, 1]
    assert cc(Inequality("<=", "d**2"), lambda X: X[:, 0]) > 0.0
    assert cc(Monotonic("d"), lambda X: X[:, 0] ** 3) == 0.0
    assert cc(Monotonic("d", increasing=False), lambda X: X[:, 0] ** 3) > 0.0
    assert np.isclose(cc(Equality(-0.001, at={"d": 0.06}), lambda X: np.zeros(len(X))), 0.001)
    sym = {"d": (-1.0, 1.0)}
    even, odd = Symmetric("d", "even", domain=sym), Symmetric("d", "odd", domain=sym)
    assert cc(even, lambda X: np.cos(X[:, 0])) < 1e-15
    assert cc(odd, lambda X: np.sin(X[:, 0])) < 1e-15
    assert cc(even, lambda X: np.sin(X[:, 0])) > 0.1


def test_drone_and_magman_priors_hold_for_the_physics():
    def vx_next(X):
        v, theta, phi, psi = X.T
        tilt = np.cos(psi) * np.tan(theta) / np.cos(phi) + np.sin(psi) * np.tan(phi)
        return 0.986 * v + 0.05 * 9.81 * tilt

    bounds = {"vx": (-1, 1), "theta": (-0.2, 0.2), "phi": (-0.2, 0.2), "psi": (-np.pi, np.pi)}
    cs = drone_prior("vx").samples(("vx", "theta", "phi", "psi"), bounds, seed=0)
    assert cs.n_samples == 200 and cs.violation(vx_next) < 1e-12
    assert cs.violation(lambda X: vx_next(X) + 0.1 * X[:, 2]) > 1e-3
    mag = magman_prior().samples(("y", "v"), {"y": (-0.02, 0.02), "v": (-0.4, 0.4)}, seed=0)
    assert mag.violation(lambda X: X[:, 0] + 0.02 * X[:, 1]) == 0.0
    assert np.isclose(mag.violation(lambda X: X[:, 0] + 1e-3), 1e-3)


def test_bad_constraints_name_the_problem():
    with pytest.raises(ValueError, match=r"unknown variable\(s\) \['vz'\].*inputs are"):
        PriorKnowledge([Invariant("x", pinned={"vz": 0.0})]).samples(ROBOT, ROBOT_BOUNDS)
    with pytest.raises(ValueError, match="pinned to 2.0 outside its domain"):
        Invariant("x", pinned={"vf": 2.0}, domain={"vf": (0.0, 1.0)}).check(ROBOT)
    with pytest.raises(ValueError, match="cannot be pinned and varied"):
        Monotonic("x", pinned={"x": 0.0}).check(ROBOT)
    with pytest.raises(ValueError, match="op must be one of"):
        Inequality("!=", 0.0)
    with pytest.raises(ValueError, match=r"unknown variable\(s\) \['q'\]"):
        Inequality("<", "q*x").check(ROBOT)
    with pytest.raises(TypeError, match="constraints"):
        PriorKnowledge(["x_next = x"])


SPEC = """
[domain]
phi = [-3.14159, 3.14159]

[[constraint]]
type = "invariant"
variable = "x"
pinned = {vf = 0.0, va = 0.0}
n_samples = 50

[[constraint]]
type = "inequality"
op = "<"
bound = 1.0
domain = {x = [0.0, 0.5]}

[[feature]]
expression = "vf*cos(phi)"
"""


def test_toml_spec_parses_and_errors_name_the_line():
    pk, features = parse_prior(SPEC, "prior.toml", ROBOT)
    assert len(pk) == 2 and pk.domain["phi"] == (-3.14159, 3.14159)
    assert [str(t) for t in features[0].trees(ROBOT)] == ["vf * cos(phi)"]
    bad = SPEC.replace("pinned = {vf = 0.0, va = 0.0}", "pinned = {vz = 0.0}")
    with pytest.raises(ValueError, match=r"prior.toml line 5 \(constraint 1\).*'vz'.*inputs"):
        parse_prior(bad, "prior.toml", ROBOT)
    with pytest.raises(ValueError, match=r"line 11 \(constraint 2\).*type must be"):
        parse_prior(SPEC.replace('type = "inequality"', 'type = "sometimes"'), "prior.toml")
    with pytest.raises(ValueError, match="unknown key"):
        parse_prior(SPEC.replace("n_samples = 50", "samples = 50"), "prior.toml")
    with pytest.raises(ValueError, match="prior.toml"):
        parse_prior("[[constraint]\n", "prior.toml")


@settings(max_examples=40, deadline=None)
@given(st.sampled_from(["vf*cos(phi)", "x**2 - 3*y", "abs(x) + sin(y)*x", "x/(y**2 + 1)",
                        "sqrt(x**2 + 1)", "exp(-x**2)*y**3", "tanh(x) - log(y**2 + 1)"]),
       st.integers(0, 1000))
def test_prior_feature_trees_evaluate_like_sympy(text, seed):
    import sympy

    variables = ("x", "y", "phi", "vf")
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2, 2, size=(30, 4))
    trees = PriorFeature(text).trees(variables)
    got = compile_trees(trees, variables).evaluate(X)[0]
    fn = sympy.lambdify(sympy.symbols(variables), PriorFeature(text).sympy(), "numpy")
    want = np.broadcast_to(fn(*X.T), got.shape)
    np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


def test_prior_feature_decomposes_and_checks_its_domain():
    drone = "9.81*cos(psi)*tan(theta)/cos(phi) + 9.81*sin(psi)*tan(phi) - 0.28*vx"
    assert len(PriorFeature(drone, decompose=True).trees(("vx", "theta", "phi", "psi"))) == 3
    with pytest.raises(ValueError, match=r"unknown variable\(s\) \['vz'\]"):
        PriorFeature("vz*2").trees(("vx",))
    with pytest.raises(ValueError, match="not finite on part of the data domain"):
        PriorFeature("sqrt(x - 0.5)").check_domain(("x",), {"x": (0.0, 1.0)})
    PriorFeature("sqrt(x)").check_domain(("x",), {"x": (0.0, 1.0)})


TARGET_SPEC = """
[domain]
phi = [-3.14159, 3.14159]

[[constraint]]
type = "invariant"
variable = "x"
pinned = {vf = 0.0, va = 0.0}
target = "x"

[[constraint]]
type = "equality"
value = 0.0
at = {vf = 0.0, va = 0.0, x = 0.0, y = 0.0}

[[constraint]]
target = "phi"
type = "invariant"
variable = "phi"
pinned = {va = 0.0}
"""


def test_toml_target_key_gives_one_prior_per_state():
    priors, features = parse_target_priors(TARGET_SPEC, "prior.toml", ["x", "y", "phi"], ROBOT)
    assert features == []
    assert [c.label for c in priors["x"].constraints] == ["Invariant(x)", "Equality(0)"]
    assert [c.label for c in priors["y"].constraints] == ["Equality(0)"]
    assert [c.label for c in priors["phi"].constraints] == ["Equality(0)", "Invariant(phi)"]
    assert all(pk.domain == {"phi": (-3.14159, 3.14159)} for pk in priors.values())
    only = parse_target_priors(TARGET_SPEC, "prior.toml", ["x", "y", "phi"],
                               {"x": ["x", "phi", "vf", "va", "y"], "y": ROBOT,
                                "phi": ["phi", "va", "vf", "x", "y"]})[0]
    assert len(only["phi"]) == 2


def test_toml_target_errors_name_the_file_line_and_states(tmp_path):
    with pytest.raises(ValueError, match=r"prior.toml line 16 \(constraint 3\): unknown target "
                                         r"'phi'; .*\['x', 'y'\]"):
        parse_target_priors(TARGET_SPEC, "prior.toml", ["x", "y"])
    with pytest.raises(ValueError, match=r"line 5 \(constraint 1\): 'target' picks"):
        parse_prior(TARGET_SPEC, "prior.toml")
    narrow = {"x": ["x", "vf", "va"], "y": ROBOT, "phi": ROBOT}
    with pytest.raises(ValueError, match=r"line 10 \(constraint 2\), model of 'x'.*\['y'\]"):
        parse_target_priors(TARGET_SPEC.replace("[domain]\nphi = [-3.14159, 3.14159]", ""),
                            "prior.toml", ["x", "y", "phi"], narrow)
    with pytest.raises(ValueError, match=r"target must be the name of a state"):
        parse_target_priors(TARGET_SPEC.replace('target = "x"', "target = 1"), "p", ["x"])
    with pytest.raises(ValueError, match=r"line 2 \(feature 1\).*expression and decompose"):
        parse_prior('\n[[feature]]\nexpression = "x"\ntarget = "x"\n', "prior.toml")
    path = tmp_path / "prior.toml"
    path.write_text(TARGET_SPEC)
    assert len(load_target_priors(path, ["x", "y", "phi"])[0]["x"]) == 2
    with pytest.raises(FileNotFoundError, match="no such prior-knowledge file"):
        load_target_priors(tmp_path / "none.toml", ["x"])
