"""Property tests of the compiled SNGP population, its lazy cache and its least squares."""

import dataclasses

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from symid.expr import FUNCTIONS, Call, LinearModel, Var, parse
from symid.expr import opcodes as oc
from symid.expr.kernels import apply_op, run_program
from symid.sr import SNGPConfig, run_sngp
from symid.sr.core._final import finalize, lstsq_fit
from symid.sr.core._lstsq import solve
from symid.sr.core._population import (
    A0,
    A1,
    CONE,
    DEPTH,
    MARK,
    OP,
    SIZE,
    STALE,
    evaluate_all,
    refresh,
)
from symid.sr.sngp import _kernels as ls
from symid.sr.sngp._search import _Population

N_SAMPLES, N_VARS = 20, 3
VARIABLES = ["a", "b", "c"]
FUNCTION_NAMES = ["+", "-", "*", "/", "exp", "log", "sqrt", "tan", "square", "cube", "sign",
                  "sin", "cos", "tanh"]
CONSTANT_SETS = [(0.5, 1.0, 2.0), (), (1e-13,), (710.0, -1.0, 0.0), (1e200,)]
WELL_SCALED_CONSTANT_SETS = [(0.5, 1.0, 2.0), (), (710.0, -1.0, 0.0)]


def _data(seed, target, duplicate):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-2.0, 2.0, (N_SAMPLES, N_VARS))
    if duplicate:
        X[:, 2] = X[:, 0]                 # collinear columns must be dropped, not fail
    a, b, c = X.T
    y = {
        "exact": a * b + c,
        "smooth": np.sin(a) * b + c**2,
        "linear": 3.0 * a - 2.0,
        "big": 1e6 * np.cos(a) * b,
        "noise": rng.normal(size=N_SAMPLES),
    }[target]
    return X, y


def _is_binary(op):
    return oc.FIRST_FUNCTION <= op < oc.FIRST_UNARY


def _cone(nodes, feat, n_terminals):
    cone = np.zeros(nodes.shape[1], dtype=bool)
    cone[feat] = True
    for k in range(nodes.shape[1] - 1, n_terminals - 1, -1):
        if cone[k]:
            cone[nodes[A0, k]] = True
            if _is_binary(nodes[OP, k]):
                cone[nodes[A1, k]] = True
    return cone


def _informative(columns):
    """Columns that are not constant to the engine's tolerance (std > 1e-10 |mean|)."""
    std = columns.std(axis=0)
    return columns[:, std > 1e-10 * (np.abs(columns.mean(axis=0)) + 1e-150)]


def _lstsq_rmse(columns, y, rcond=None):
    """RMSE of the least-squares fit with intercept, on centred and equilibrated columns."""
    if columns.shape[1] == 0:
        return float(np.std(y))
    centred = columns - columns.mean(axis=0)
    norms = np.linalg.norm(centred, axis=0)
    coef, *_ = np.linalg.lstsq(centred / norms, y - y.mean(), rcond=rcond)
    residual = y - y.mean() - centred @ (coef / norms)
    return float(np.sqrt(np.mean(residual**2)))


def _scaled_condition(columns):
    if columns.shape[1] == 0:
        return 1.0
    centred = columns - columns.mean(axis=0)
    return float(np.linalg.cond(centred / np.linalg.norm(centred, axis=0)))


def _offset_ratio(columns):
    if columns.shape[1] == 0:
        return 0.0
    return float(np.max(np.abs(columns.mean(axis=0)) / columns.std(axis=0)))


def check_invariants(pop, y, func_ops, max_depth):  # noqa: C901 - one list of invariants
    nodes, flags, values = pop.nodes, pop.flags, pop.values
    n_vars, n_terms, n_nodes = pop.n_vars, pop.n_terminals, pop.n_nodes
    n_consts = n_terms - n_vars
    ops = nodes[OP]

    # terminals: variables then constants, never touched
    np.testing.assert_array_equal(ops[:n_vars], oc.VAR)
    np.testing.assert_array_equal(nodes[A0, :n_vars], np.arange(n_vars))
    np.testing.assert_array_equal(ops[n_vars:n_terms], oc.CONST)
    np.testing.assert_array_equal(nodes[A0, n_vars:n_terms], np.arange(n_consts))
    np.testing.assert_array_equal(nodes[DEPTH, :n_terms], 1)
    np.testing.assert_array_equal(nodes[SIZE, :n_terms], 1)

    # function nodes: a feed-forward DAG with correct depth and size
    depth = np.ones(n_nodes, dtype=np.int64)
    size = np.ones(n_nodes, dtype=np.int64)
    for k in range(n_terms, n_nodes):
        op = ops[k]
        assert op in func_ops, (k, op)
        a = nodes[A0, k]
        assert 0 <= a < k, (k, a)
        if _is_binary(op):
            b = nodes[A1, k]
            assert 0 <= b < k, (k, b)
            depth[k] = 1 + max(depth[a], depth[b])
            size[k] = 1 + size[a] + size[b]
        else:
            assert nodes[A1, k] == a, (k, "a unary node must keep A1 == A0")
            depth[k] = 1 + depth[a]
            size[k] = 1 + size[a]
    np.testing.assert_array_equal(nodes[DEPTH], depth)
    np.testing.assert_array_equal(nodes[SIZE], size)
    assert depth.max() <= max_depth

    # features point at variables or function nodes
    feat = pop.feat
    assert np.all((feat < n_vars) | ((feat >= n_terms) & (feat < n_nodes)))

    # the cone and its bookkeeping
    cone = _cone(nodes, feat, n_terms)
    np.testing.assert_array_equal(flags[CONE], cone)
    assert not flags[MARK].any()
    assert not (flags[STALE] & cone).any(), "a node the model uses is stale"
    n_cone = int(pop.counters[ls.N_CONE])
    assert n_cone == int(cone[n_terms:].sum())
    assert sorted(pop.work.cone_list[:n_cone]) == list(np.flatnonzero(cone[n_terms:]) + n_terms)

    # lazy cache: every row not flagged stale equals a fresh evaluation
    fresh = np.empty_like(values)
    run_program(ops.copy(), nodes[A0].copy(), nodes[A1].copy(), pop.constants, pop.X, fresh)
    ok = ~flags[STALE]
    np.testing.assert_array_equal(values[ok], fresh[ok])

    # the least squares the search keeps equals an independent fit of the kept columns
    kept = pop.work.kept
    columns = fresh[feat[kept]].T
    assert np.all(np.isfinite(columns))
    # Reference: numerically constant columns left out (the engine may keep some, see
    # test_gram_system_detects_constant_and_collinear_columns), directions the engine's
    # collinearity threshold would drop truncated.
    informative = _informative(columns)
    ref = _lstsq_rmse(informative, y, rcond=1e-7)
    scale = float(np.std(y))
    # (a) the search's coefficients are least-squares optimal: the RMSE they give is the
    # optimum up to the normal equations' error, ~ eps * cond^2 (cond < ~1e5 given the
    # collinearity threshold), times offset^2 for columns with a large mean (a known bug:
    # test_gram_system_is_accurate_for_offset_columns)
    coef, means = pop.work.coef[kept], pop.work.means[kept]
    explicit = float(np.sqrt(np.mean((pop.yc - (columns - means) @ coef) ** 2)))
    offset = 1.0 + _offset_ratio(informative)
    normal_eq = (10 * N_SAMPLES * np.finfo(float).eps
                 * min(_scaled_condition(informative), 1e7) ** 2 * offset**2)
    assert abs(explicit - ref) <= 1e-9 * ref + (1e-12 + normal_eq) * scale, (explicit, ref)
    # (b) the RMSE the search records is the RMSE of its coefficients, up to the rounding
    # of the residual itself: the engine centres the raw columns (means rounded to eps *
    # |column|) and sums in another order, so with large, nearly constant columns
    # (cube(710) ~ 3.6e8, the offset case of (a)) a residual carries eps * sum |c_j b_j|
    rounding = 10 * np.finfo(float).eps * float(np.max(np.abs(columns) @ np.abs(coef),
                                                       initial=0.0))
    assert abs(pop.rmse - explicit) <= 1e-9 * explicit + 1e-12 * scale + rounding, \
        (pop.rmse, explicit)
    assert pop.state[ls.COMPLEXITY] == nodes[SIZE, feat[kept]].sum()
    assert not np.any(pop.work.coef[~kept])


@st.composite
def problems(draw, constant_sets=CONSTANT_SETS):
    """Small, printable run descriptions; the data are built from them by ``_build``."""
    return {
        "functions": tuple(draw(st.lists(st.sampled_from(FUNCTION_NAMES), min_size=1,
                                         max_size=6, unique=True))),
        "constants": draw(st.sampled_from(constant_sets)),
        "n_features": draw(st.integers(1, 6)),
        "max_depth": draw(st.integers(2, 7)),
        "population_size": draw(st.one_of(st.integers(1, 60), st.integers(150, 400))),
        "epoch_length": draw(st.integers(1, 200)),
        "p_feature": draw(st.sampled_from([0.0, 0.25, 1.0])),
        "p_cone": draw(st.sampled_from([0.0, 0.8, 1.0])),
        "p_terminal": draw(st.sampled_from([0.0, 0.5, 1.0])),
        "target": draw(st.sampled_from(["exact", "smooth", "linear", "big", "noise"])),
        "duplicate": draw(st.booleans()),
        "data_seed": draw(st.integers(0, 2**32 - 1)),
        "epochs": draw(st.lists(st.booleans(), min_size=1, max_size=5)),
        "seed": draw(st.integers(0, 2**32 - 1)),
    }


def _build(p):
    config = SNGPConfig.build(
        opcodes=tuple(FUNCTIONS[f].opcode for f in p["functions"]),
        **{k: p[k] for k in ("constants", "n_features", "max_depth", "population_size",
                             "epoch_length", "p_feature", "p_cone", "p_terminal")})
    X, y = _data(p["data_seed"], p["target"], p["duplicate"])
    return config, X, y, p["epochs"], np.random.default_rng(p["seed"])


@settings(max_examples=40, deadline=None)
@given(problem=problems())
@example(problem={"functions": ("+", "cube", "-"), "constants": (710.0, -1.0, 0.0),
                  "n_features": 3, "max_depth": 4, "population_size": 150, "epoch_length": 1,
                  "p_feature": 0.0, "p_cone": 0.0, "p_terminal": 0.0, "target": "exact",
                  "duplicate": False, "data_seed": 0, "epochs": [False], "seed": 128})
def test_population_invariants_hold_after_any_epochs(problem):
    config, X, y, epochs, rng = _build(problem)
    pop = _Population(X, y, config)
    func_ops = set(config.space.opcodes)
    pop.reset(rng)
    check_invariants(pop, y, func_ops, config.space.max_depth)
    terminals = pop.nodes[:, : pop.n_terminals].copy()
    previous = pop.key
    for fresh in epochs:
        pop.epoch(rng, fresh=fresh)
        check_invariants(pop, y, func_ops, config.space.max_depth)
        np.testing.assert_array_equal(pop.nodes[:, : pop.n_terminals], terminals)
        assert pop.key <= previous          # first improvement: never worse
        previous = pop.key
    assert pop.counters[ls.N_GENS] == config.epoch_length * len(epochs)


@settings(max_examples=30, deadline=None)
@given(problem=problems())
def test_reset_after_epochs_gives_a_consistent_population(problem):
    config, X, y, epochs, rng = _build(problem)
    pop = _Population(X, y, config)
    pop.reset(rng)
    for fresh in epochs:
        pop.epoch(rng, fresh=fresh)
    pop.reset(rng)
    check_invariants(pop, y, set(config.space.opcodes), config.space.max_depth)
    pop.epoch(rng, fresh=True)
    check_invariants(pop, y, set(config.space.opcodes), config.space.max_depth)


@settings(max_examples=25, deadline=None)
@given(problem=problems(WELL_SCALED_CONSTANT_SETS), n_epochs=st.integers(1, 8),
       stall=st.integers(1, 3))
def test_run_history_is_non_increasing_and_result_consistent(problem, n_epochs, stall):
    config, X, y, _, rng = _build(problem)
    config = dataclasses.replace(config, n_epochs=n_epochs, stall_epochs=stall)
    seen = []
    result = run_sngp(X, y, VARIABLES, config, rng,
                      progress=lambda e, n, r: seen.append((e, n, r)))
    history = np.asarray(result.history)
    assert 1 <= history.size <= n_epochs
    assert np.all(np.diff(history) <= 0), history
    assert [s[2] for s in seen] == list(history)
    assert [s[0] for s in seen] == list(range(1, history.size + 1))
    assert result.stopped_by in ("epochs", "exact_fit")
    if result.stopped_by == "epochs":
        assert history.size == n_epochs
    model = LinearModel(result.intercept, result.coefficients, result.features, VARIABLES)
    rmse = float(np.sqrt(np.mean((model.predict(X) - y) ** 2)))
    scale = float(np.std(y))
    assert abs(rmse - result.rmse) <= 1e-9 * rmse + 1e-12 * scale
    # the refit is as good as the search's measurement, up to the quantum of the objective
    # within which finalize may drop features
    assert result.rmse <= history[-1] + 2e-10 * scale + 1e-12 * scale, (result.rmse, history)
    assert result.complexity == sum(f.size for f in result.features)
    assert all(f.depth <= config.space.max_depth for f in result.features)
    assert len(result.features) <= config.n_features
    assert len(set(result.features)) == len(result.features)
    # an exact fit is followed by one polishing epoch, which records no history entry
    polish = 1 if result.stopped_by == "exact_fit" else 0
    assert result.n_generations == config.epoch_length * (history.size + polish)


def test_exact_target_is_found_and_stops_early():
    X, y = _data(0, "exact", False)
    config = SNGPConfig.build(opcodes=(oc.ADD, oc.MUL), population_size=50, n_epochs=20,
                        epoch_length=500)
    result = run_sngp(X, y, VARIABLES, config, np.random.default_rng(0))
    assert result.stopped_by == "exact_fit"
    assert result.rmse < 1e-12
    assert len(result.history) < 20


def test_max_depth_one_is_respected():
    X, y = _data(1, "smooth", False)
    config = SNGPConfig.build(opcodes=(oc.ADD, oc.SIN), max_depth=1, population_size=20,
                        epoch_length=200)
    rng = np.random.default_rng(0)
    pop = _Population(X, y, config)
    pop.reset(rng)
    pop.epoch(rng, fresh=True)
    check_invariants(pop, y, {oc.ADD, oc.SIN}, 1)


def _refit_cases():
    X, y = _data(0, "exact", False)
    a, b, c = X.T
    yield "tiny-scale", y, {"c + a": c + a, "1e-13 * a": 1e-13 * a, "exp(c)": np.exp(c)}
    X, y = _data(0, "exact", True)
    a, b, c = X.T
    ee = np.exp(np.exp(b))
    yield "exp-exp-exp", y, {"exp(exp(b))": ee, "exp(a)": np.exp(a), "exp(b)": np.exp(b),
                             "exp(exp(exp(b)))": np.exp(np.minimum(ee, 709.0)), "b": b}


@pytest.mark.parametrize("case", ["tiny-scale", "exp-exp-exp"])
def test_final_refit_is_as_good_as_the_equilibrated_fit(case):
    _, y, features = next(c for c in _refit_cases() if c[0] == case)
    columns = np.column_stack(list(features.values()))
    best = _lstsq_rmse(columns, y)
    _, _, rmse = lstsq_fit(columns, y)
    quantum = 1e-10 * np.std(y)
    assert rmse <= best + quantum, (rmse, best)
    _, _, _, final = finalize([parse(t) for t in features], columns, y, quantum)
    assert final <= best + quantum, (final, best)


def test_search_rmse_matches_equilibrated_fit_on_badly_scaled_features():
    # the search's own least squares (Cholesky of the equilibrated Gram matrix) is fine
    for _, y, features in _refit_cases():
        config = SNGPConfig.build(opcodes=(oc.EXP,), n_features=len(features), population_size=1)
        X = np.column_stack(list(features.values()))
        pop = _Population(X, y, config)
        pop.reset(np.random.default_rng(0))
        pop.feat[:] = np.arange(len(features))          # the features are the variables
        pop.state[ls.RMSE] = ls.fit_all_rows(pop.values, pop.feat, pop.yc, pop.lsq, pop.state)
        assert abs(pop.rmse - _lstsq_rmse(X, y)) <= 1e-9 * pop.rmse


@pytest.mark.parametrize("case", ["nested-sqrt", "offset-columns"])
def test_search_rmse_is_accurate_to_the_objective_quantum(case):
    # Cases where RSS = |yc|^2 - |z|^2 from the normal equations is off by 18 and 108
    # quanta (1e-10 * std(y)): a model the search may keep must get the explicit figure.
    def nested_sqrt(v, k):
        for _ in range(k):
            v = np.sqrt(np.abs(v))
        return v

    if case == "nested-sqrt":      # condition number ~2e3
        X, y = _data(1, "big", False)
        columns = np.column_stack([nested_sqrt(X[:, 0], k) for k in (4, 2, 3)])
    else:                          # log(710 + c), exp(b), b - c - 710: condition number 10
        X, y = _data(0, "exact", True)
        _, b, c = X.T
        columns = np.column_stack([np.log(np.abs(710.0 + c)), np.exp(b), b - c - 710.0])
    config = SNGPConfig.build(opcodes=(oc.SQRT,), n_features=3, population_size=1)
    pop = _Population(columns, y, config)
    pop.reset(np.random.default_rng(0))
    pop.feat[:] = [0, 1, 2]
    ref = _lstsq_rmse(columns, y)
    quantum = pop.state[ls.QUANTUM]
    rmse = ls.fit_all_rows(pop.values, pop.feat, pop.yc, pop.lsq, pop.state)
    assert abs(rmse - ref) <= quantum, (rmse - ref) / quantum
    G, Fy, means, colok, coef, kept, work, r = pop.lsq[:8]
    args = (pop.values, pop.feat, pop.yc, pop.state[ls.Y_SCALE], G, Fy, means, colok, coef,
            kept, work, r)
    for current in (ref, ref * (1 + 1e-9), ref * (1 - 1e-9)):    # a model it might keep
        rmse = solve(*args, current + quantum)
        assert abs(rmse - ref) <= quantum, (rmse - ref) / quantum
    assert solve(*args, 0.5 * ref) > 0.5 * ref                    # clearly worse: rejected


def _offset_columns(case):
    X, y = _data(0, "exact", True)          # column c is column a
    a, b, c = X.T
    if case == "constant":                  # third column: 1421 up to rounding
        cols = [710.0 + (710.0 + c), (-1.0 + a) - (b + a), (710.0 + (710.0 + c)) - (-1.0 + a)]
    else:                                   # first two columns: c + 1420 and a - 711
        cols = [710.0 + (710.0 + c), (-1.0 - 710.0) + a, b]
    return np.column_stack(cols), y


def _fit_columns(columns, y):
    """The search's least squares with the columns themselves as the features."""
    n = columns.shape[1]
    pop = _Population(columns, y, SNGPConfig.build(opcodes=(oc.ADD,), n_features=n,
                                             population_size=1))
    pop.reset(np.random.default_rng(0))
    pop.feat[:] = np.arange(n)
    rmse = ls.fit_all_rows(pop.values, pop.feat, pop.yc, pop.lsq, pop.state)
    return rmse, pop.work.kept.copy()


@pytest.mark.parametrize("case", ["constant", "collinear"])
def test_gram_system_detects_constant_and_collinear_columns(case):
    columns, y = _offset_columns(case)
    _, kept = _fit_columns(columns, y)
    assert kept.sum() == 2, kept


def test_gram_system_is_accurate_for_offset_columns():
    X, y = _data(6, "smooth", False)
    a, b, c = X.T
    s = np.sin
    base = [b - s(s(a)), s(c) * s(710.0), b, s(s(b) - b), s(s(c)) + b, s(s(c) + 710.0)]
    centred, _ = _fit_columns(np.column_stack(base), y)
    assert abs(centred - _lstsq_rmse(np.column_stack(base), y)) <= 1e-9 * centred
    offset = list(base)
    offset[2] = b - 710.0
    shifted, _ = _fit_columns(np.column_stack(offset), y)
    assert abs(shifted - centred) <= 1e-9 * centred, (shifted, centred)


@pytest.mark.parametrize("name", FUNCTION_NAMES)
def test_engine_evaluates_bitwise_like_the_model_evaluator(name):
    # The search's cached rows (eval_node, evaluate_all, refresh) and LinearModel.predict
    # (run_program) must run the same code, so that a model predicts exactly what the
    # search measured.  A mismatch here usually means a stale numba cache: numba does not
    # invalidate a cached function when a function it calls from another file changes.
    rng = np.random.default_rng(FUNCTIONS[name].opcode)
    X = np.column_stack([rng.uniform(-4, 4, 64), rng.uniform(-4, 4, 64)])
    X[:8, 0] = [0.0, -0.0, 1e-13, 709.0, 710.0, np.pi / 2, 1e5 + 0.5, -3e6]
    nodes = np.zeros((5, 3), dtype=np.int64)
    nodes[OP] = [oc.VAR, oc.VAR, FUNCTIONS[name].opcode]
    nodes[A0] = [0, 1, 0]
    nodes[A1] = [0, 0, 1 if FUNCTIONS[name].arity == 2 else 0]
    flags = np.zeros((3, 3), dtype=np.bool_)
    engine = np.zeros((3, 64))
    unchecked = np.zeros((2, 0))  # the domain check off: every row as evaluated
    evaluate_all(nodes, flags, engine, unchecked, X, np.zeros(0))
    evaluator = np.zeros((3, 64))
    run_program(nodes[OP].copy(), nodes[A0].copy(), nodes[A1].copy(), np.zeros(0), X, evaluator)
    direct = np.zeros(64)
    apply_op(nodes[OP, 2], X[:, 0].copy(), X[:, 1].copy(), direct)
    np.testing.assert_array_equal(evaluator[2], direct)
    np.testing.assert_array_equal(engine[2], direct, err_msg="stale numba cache?")
    flags[STALE] = True
    engine[:] = 0.0
    refresh(nodes, flags, engine, unchecked, X, np.zeros(0), 2)
    np.testing.assert_array_equal(engine[2], direct, err_msg="stale numba cache?")
    model = LinearModel(0.0, [1.0], [Call(name, (Var("a"), Var("b"))[: FUNCTIONS[name].arity])],
                        ["a", "b"])
    np.testing.assert_array_equal(model.feature_values(X)[:, 0], direct)
