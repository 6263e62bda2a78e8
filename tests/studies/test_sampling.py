"""Sample selection: the methods' contracts, IterativeSelection, the study's building blocks."""

import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sklearn.base import BaseEstimator, RegressorMixin

from symid.sampling import (
    PERMIT,
    REFUSED,
    IterativeSelection,
    MaxVariance,
    OutputCoverage,
    Random,
    RobustPERMIT,
    SelectionHistory,
    SelectionMethod,
    Sequential,
    inconsistency,
)
from symid.sr import SNGPRegressor
from symid.studies import sample_selection as study
from symid.studies.sample_selection import _data as sampling_data
from symid.systems import MobileRobot

TINY_SR = {"population_size": 40, "n_epochs": 2, "epoch_length": 200, "n_features": 3,
           "max_depth": 4}
FAST = settings(max_examples=25, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


class SubsetLinear(RegressorMixin, BaseEstimator):
    """Cheap seeded regressor: least squares on a random subset of the columns."""

    def __init__(self, random_state=None):
        self.random_state = random_state

    def fit(self, X, y):
        X = np.asarray(X, float)
        rng = np.random.default_rng(self.random_state)
        k = max(1, X.shape[1] - 1)
        self.cols_ = np.sort(rng.choice(X.shape[1], size=k, replace=False))
        A = np.hstack([np.ones((len(X), 1)), X[:, self.cols_]])
        self.coef_ = np.linalg.lstsq(A, np.asarray(y, float), rcond=None)[0]
        return self

    def predict(self, X):
        X = np.asarray(X, float)
        return self.coef_[0] + X[:, self.cols_] @ self.coef_[1:]


class FullLinear(RegressorMixin, BaseEstimator):
    """Deterministic least squares on every column."""

    def fit(self, X, y):
        A = np.hstack([np.ones((len(X), 1)), np.asarray(X, float)])
        self.coef_ = np.linalg.lstsq(A, np.asarray(y, float), rcond=None)[0]
        return self

    def predict(self, X):
        return self.coef_[0] + np.asarray(X, float) @ self.coef_[1:]


class BootstrapLinear(FullLinear):
    """Least squares on every column over a seeded bootstrap sample (a diverse model set)."""

    def __init__(self, random_state=None):
        self.random_state = random_state

    def fit(self, X, y):
        rows = np.random.default_rng(self.random_state).integers(0, len(X), len(X))
        return super().fit(np.asarray(X, float)[rows], np.asarray(y, float)[rows])


class Scale:
    """A fixed model ``a * x0 + b``."""

    def __init__(self, a, b=0.0):
        self.a, self.b = a, b

    def predict(self, X):
        return self.a * np.asarray(X, float)[:, 0] + self.b


@pytest.fixture(scope="module")
def robot():
    """A 300-sample repetitive-task buffer and a test set of the mobile robot."""
    problem = study.mobile_robot_problem(n_buffer=300, n_test=200)
    return sampling_data.problem_data(problem, seed=0)


def _buffer(n, nan_rows=()):
    rng = np.random.default_rng(n)
    X = rng.uniform(-1, 1, (n, 3))
    y = X[:, 0] ** 2 + 0.3 * X[:, 1]
    X[list(nan_rows), 1] = np.nan
    return X, y


# ------------------------------------------------------------------ the methods
@FAST
@given(n=st.integers(20, 60), data=st.data(), seed=st.integers(0, 2**31))
def test_uninformed_methods_never_pick_excluded_or_nan(n, data, seed):
    nan_rows = data.draw(st.sets(st.integers(0, n - 1), max_size=5))
    exclude = data.draw(st.sets(st.integers(0, n - 1), max_size=10))
    k = data.draw(st.integers(1, n))
    X, y = _buffer(n, sorted(nan_rows))
    for method in (Sequential(), Random()):
        sel = method.select(X, y, k, exclude=sorted(exclude), random_state=seed)
        picked = sel.indices.tolist()
        assert len(set(picked)) == len(picked)
        assert not set(picked) & (nan_rows | exclude)
        assert len(picked) == min(k, n - len(nan_rows | exclude))
        assert sel.n_skipped == len(nan_rows)


def test_sequential_follows_the_buffer_order():
    X, y = _buffer(10, nan_rows=[3])
    assert Sequential().select(X, y, 4, exclude=[0, 1]).indices.tolist() == [2, 4, 5, 6]


def test_random_depends_on_the_seed_only():
    X, y = _buffer(50)
    picks = [Random().select(X, y, 5, random_state=s).indices.tolist() for s in (0, 0, 1)]
    assert picks[0] == picks[1] != picks[2]


@FAST
@given(n=st.integers(5, 40), k=st.integers(0, 6), seed=st.integers(0, 2**31))
def test_output_coverage_pick_maximises_the_distance(n, k, seed):
    rng = np.random.default_rng(seed)
    y = rng.normal(size=n)
    chosen = rng.normal(size=k)
    pick = int(OutputCoverage().select(y[:, None], y, training_y=chosen).indices[0])
    if k == 0:
        assert pick == 0
        return
    distance = np.abs(y[:, None] - chosen[None, :]).min(axis=1)
    assert distance[pick] == distance.max()


def test_output_coverage_spreads_its_own_picks():
    y = np.array([0.0, 0.1, 0.2, 0.5, 0.9, 1.0])
    assert OutputCoverage().select(y[:, None], y, 2, training_y=[0.0]).indices.tolist() == [5, 3]


@FAST
@given(seed=st.integers(0, 2**31), n_models=st.integers(2, 6))
def test_permit_and_variance_pick_the_argmax(seed, n_models):
    rng = np.random.default_rng(seed)
    X = rng.uniform(-1, 1, (30, 1))
    y = np.sin(3 * X[:, 0])
    models = [Scale(a, b) for a, b in rng.normal(size=(n_models, 2))]
    P = np.vstack([m.predict(X) for m in models])
    exclude = rng.choice(30, 5, replace=False)
    candidates = np.setdiff1d(np.arange(30), exclude)
    error, variance = np.abs(P - y).mean(axis=0), P.var(axis=0)
    permit = int(PERMIT().select(X, y, exclude=exclude, models=models).indices[0])
    var = int(MaxVariance().select(X, y, exclude=exclude, models=models).indices[0])
    assert permit == candidates[np.argmax(error[candidates])]
    assert var == candidates[np.argmax(variance[candidates])]


def test_informed_methods_need_a_model_set():
    X, y = _buffer(10)
    with pytest.raises(ValueError, match="PERMIT needs a set of at least 1"):
        PERMIT().select(X, y)
    with pytest.raises(ValueError, match="MaxVariance needs a set of at least 2"):
        MaxVariance().select(X, y, models=[Scale(1.0)])


def test_models_without_finite_output_are_left_out():
    class Broken:
        def predict(self, X):
            out = np.zeros(len(X))
            out[2] = np.nan
            return out

    X = np.arange(5.0)[:, None]
    y = np.array([0.0, 0.0, 0.0, 0.0, 3.0])
    assert PERMIT().select(X, y, models=[Scale(0.0), Broken()]).indices.tolist() == [4]
    assert PERMIT().select(X, y, models=[Broken()]).indices.tolist() == [2]   # no answer: +inf


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"n": 0}, "n must be an int >= 1"),
    ({"exclude": [10]}, r"exclude must hold buffer positions in \[0, 10\)"),
])
def test_select_rejects_bad_arguments(kwargs, message):
    X, y = _buffer(10)
    with pytest.raises(ValueError, match=message):
        Sequential().select(X, y, **kwargs)


def test_select_rejects_mismatched_targets():
    X, y = _buffer(10)
    with pytest.raises(ValueError, match=r"y must have shape \(10,\)"):
        Sequential().select(X, y[:5])


def test_the_hook_contract():
    class Nothing(SelectionMethod):
        def _scores(self, context):
            return np.full(context.indices.size, REFUSED)

    class Wrong(SelectionMethod):
        def _scores(self, context):
            return np.zeros(2)

    X, y = _buffer(10)
    sel = Nothing().select(X, y, 3)
    assert sel.indices.size == 0 and sel.refused.tolist() == list(range(10))
    with pytest.raises(RuntimeError, match="Wrong._scores returned"):
        Wrong().select(X, y)


# ------------------------------------------------------------------ faulty samples
def _faulty(robot, faults, magnitudes, variable="x"):
    bX, bY, _, _ = robot
    y = bY[variable].to_numpy().copy()
    y[faults] += magnitudes
    models = [BootstrapLinear(random_state=s).fit(bX, bY[variable]) for s in range(5)]
    return bX, y, models


@FAST
@given(data=st.data())
def test_permit_picks_sensor_faults_and_robust_permit_refuses_them(robot, data):
    # isolated faults: apart in the lap (160 samples) as well as in time, so that no fault
    # is among another's input-space neighbours (equal faults clustered within one
    # neighbourhood look consistent with each other, which no neighbour test can catch)
    slots = sorted(data.draw(st.sets(st.integers(0, 5), min_size=1, max_size=5)))
    laps = data.draw(st.lists(st.integers(0, 1), min_size=len(slots), max_size=len(slots)))
    faults = np.array(sorted(5 + 26 * s + 160 * lap for s, lap in zip(slots, laps,
                                                                      strict=True)))
    size = data.draw(st.lists(st.floats(0.3, 2.0), min_size=len(faults),
                              max_size=len(faults)))
    sign = data.draw(st.lists(st.sampled_from([-1.0, 1.0]), min_size=len(faults),
                              max_size=len(faults)))
    variable = data.draw(st.sampled_from(["x", "y", "phi"]))
    X, y, models = _faulty(robot, faults, np.multiply(size, sign), variable)
    plain = PERMIT().select(X, y, len(faults), models=models)
    robust = RobustPERMIT().select(X, y, len(faults), models=models)
    assert set(plain.indices.tolist()) == set(faults.tolist())
    assert not set(robust.indices.tolist()) & set(faults.tolist())
    assert set(faults.tolist()) <= set(robust.refused.tolist())


def test_robust_permit_keeps_clean_informative_samples(robot):
    """On a clean buffer the robust variant refuses only a few samples."""
    X, y, models = _faulty(robot, np.zeros(0, int), np.zeros(0))
    robust = RobustPERMIT().select(X, y, 10, models=models)
    assert robust.indices.size == 10
    assert robust.refused.size <= 0.05 * len(y)


def test_inconsistency_of_tiny_sets_is_zero():
    assert inconsistency(np.ones((2, 3)), np.zeros(3), np.zeros((3, 1))).tolist() == [0, 0, 0]


def test_robust_permit_checks_its_threshold():
    X, y = _buffer(10)
    with pytest.raises(ValueError, match="'threshold'"):
        RobustPERMIT(threshold=0).select(X, y, models=[Scale(1.0)])


def test_iterative_robust_permit_keeps_faults_out_of_the_training_set(robot):
    bX, bY, tX, tY = robot
    rng = np.random.default_rng(3)
    faults = np.arange(15, 300, 30)
    Y = bY.copy()
    for k, f in enumerate(faults):
        Y.iloc[f, k % 3] += rng.choice([-1.0, 1.0]) * rng.uniform(0.5, 2.0)   # spikes
    kept = {}
    # the robot's function set of the papers, as the test was written with: the tiny search
    # (40 nodes, 400 generations) with "/" besides (the default since the domain check)
    # models the faulty rows less well, and the rule then keeps one of them
    robot_set = ("+", "-", "*", "sin", "cos", "sign")
    for method in (PERMIT(), RobustPERMIT()):
        sel = IterativeSelection(method, SNGPRegressor(**TINY_SR, functions=robot_set), n_i=4,
                                 n_r=4, random_state=0).fit(bX, Y, tX, tY)
        kept[type(method).__name__] = set(sel.training_indices_.tolist()) & set(faults)
    assert kept["PERMIT"]
    assert not kept["RobustPERMIT"]


# ------------------------------------------------------------------ IterativeSelection
def _linear_problem(n=80, n_test=30, seed=0):
    rng = np.random.default_rng(seed)
    X = pd.DataFrame(rng.uniform(-1, 1, (n + n_test, 3)), columns=["a", "b", "u"])
    Y = pd.DataFrame({"a": X["a"] + 0.1 * X["u"], "b": 0.9 * X["b"] - 0.2 * X["a"] ** 2})
    return X[:n], Y[:n], X[n:], Y[n:]


@pytest.mark.parametrize("method", ["sequential", "random", "variance", "coverage", "permit",
                                    "robust-permit"])
def test_history_bookkeeping(method):
    bX, bY, tX, tY = _linear_problem()
    sel = IterativeSelection(method, SubsetLinear(), n0=4, n_s=2, n_i=3, n_r=3,
                             random_state=1).fit(bX, bY, tX, tY)
    h = sel.history_
    frame = h.to_frame()
    assert frame["n_train"].tolist() == [4, 6, 8, 10, 12, 14]
    assert frame["variable"].tolist() == ["a", "b"] * 3
    assert h.initial == (0, 1, 2, 3) and h.stopped_by == "n_i"
    train = h.training_indices
    assert len(set(train)) == len(train) == 4 + 3 * 2 * 2
    assert sel.training_indices_.tolist() == list(train)
    assert all(np.isfinite(frame["test_rmse"])) and set(sel.models_) == {"a", "b"}
    assert len(sel.model_sets_["a"]) == 3


def test_sequential_selection_takes_the_buffer_in_order_and_skips_nan():
    bX, bY, tX, tY = _linear_problem()
    bX = bX.copy()
    bX.iloc[[2, 7], 1] = np.nan
    sel = IterativeSelection("sequential", SubsetLinear(), n0=3, n_i=2, n_r=2).fit(
        bX, bY, tX, tY)
    assert sel.history_.training_indices == (0, 1, 3, 4, 5, 6, 8)
    assert sel.history_.nan_rows == (2, 7) and sel.history_.n_nan == 2


@FAST
@given(nan_rows=st.sets(st.integers(0, 59), max_size=12), seed=st.integers(0, 100))
def test_nan_rows_are_never_selected(nan_rows, seed):
    bX, bY, tX, tY = _linear_problem(60)
    bY = bY.copy()
    bY.iloc[sorted(nan_rows), 0] = np.nan
    sel = IterativeSelection("random", SubsetLinear(), n0=3, n_i=5, n_r=2,
                             random_state=seed).fit(bX, bY, tX, tY)
    assert not set(sel.history_.training_indices) & nan_rows
    assert sel.history_.n_nan == len(nan_rows)


def test_the_target_stops_the_selection():
    bX, bY, tX, tY = _linear_problem()
    bY, tY = bY.assign(b=0.9 * bX["b"]), tY.assign(b=0.9 * tX["b"])   # linear: exact fits
    sel = IterativeSelection("permit", FullLinear(), n0=6, n_i=5, n_r=1, target_rmse=1e-8)
    h = sel.fit(bX, bY, tX, tY).history_
    assert h.stopped_by == "target" and h.n_iterations == 1
    data = _linear_problem()                                             # b is not linear
    for target, stop in (({"a": 1e-8, "b": 1e-8}, "n_i"), ({"a": 1e-8}, "target")):
        sel = IterativeSelection("permit", FullLinear(), n0=6, n_i=3, n_r=1,
                                 target_rmse=target)
        assert sel.fit(*data).history_.stopped_by == stop


def test_a_small_buffer_is_an_error_that_counts():
    bX, bY, tX, tY = _linear_problem(20)
    bX = bX.copy()
    bX.iloc[0, 0] = np.nan
    with pytest.raises(ValueError, match=r"18 usable sample\(s\) \(1 row\(s\) with NaN "
                                         r"skipped\); n0 \+ n_i \* n_s \* n_variables = "
                                         r"5 \+ 8 \* 1 \* 2 = 21 are needed"):
        IterativeSelection(n0=5, n_i=8).fit(bX[:19], bY[:19], tX, tY)


def test_a_test_set_of_other_variables_is_named():
    bX, bY, tX, tY = _linear_problem()
    with pytest.raises(ValueError, match=r"test_X .* missing \['u'\], extra \['v'\]"):
        IterativeSelection().fit(bX, bY, tX.rename(columns={"u": "v"}), tY)
    with pytest.raises(ValueError, match=r"test_Y .* missing \['b'\]"):
        IterativeSelection().fit(bX, bY, tX, tY[["a"]])


def test_a_test_set_with_nan_is_an_error():
    bX, bY, tX, tY = _linear_problem()
    tX = tX.copy()
    tX.iloc[3, 2] = np.nan
    with pytest.raises(ValueError, match="test_X contains NaN or infinity in column.*'u'"):
        IterativeSelection().fit(bX, bY, tX, tY)


@pytest.mark.parametrize(("params", "name"), [
    ({"n0": 0}, "'n0'"), ({"n_s": 1.5}, "'n_s'"), ({"method": "best"}, "'method'"),
    ({"target_rmse": -1.0}, "'target_rmse'"), ({"regressor": object()}, "'regressor'"),
    ({"target_rmse": {"zz": 1.0}}, r"unknown variable\(s\) \['zz'\]"),
])
def test_parameters_are_checked_at_fit(params, name):
    bX, bY, tX, tY = _linear_problem()
    with pytest.raises(ValueError, match=name):
        IterativeSelection(**{"regressor": SubsetLinear(), "n_i": 2, **params}).fit(
            bX, bY, tX, tY)


def test_arrays_work_like_frames():
    bX, bY, tX, tY = _linear_problem()
    a = IterativeSelection("permit", SubsetLinear(), n_i=2, n_r=2, random_state=0)
    b = IterativeSelection("permit", SubsetLinear(), n_i=2, n_r=2, random_state=0)
    ha = a.fit(bX.to_numpy(), bY.to_numpy(), tX.to_numpy(), tY.to_numpy()).history_
    hb = b.fit(bX, bY, tX, tY).history_
    assert ha.variables == ("y0", "y1")
    assert ha.training_indices == hb.training_indices


class SerialClient:
    """The two methods of a Dask client the selection uses, run in-process."""

    def __init__(self):
        self.calls = 0

    def map(self, func, seeds, pure=True, **kwargs):
        self.calls += 1
        return [func(s, **kwargs) for s in seeds]

    def gather(self, futures):
        return futures


def test_the_result_does_not_depend_on_n_jobs_or_the_client():
    bX, bY, tX, tY = _linear_problem(40)
    kw = {"n0": 4, "n_i": 2, "n_r": 3, "random_state": 7}
    runs = [IterativeSelection("permit", SNGPRegressor(**TINY_SR), n_jobs=j, **kw)
            for j in (1, 2)]
    client = SerialClient()
    runs.append(IterativeSelection("permit", SNGPRegressor(**TINY_SR), client=client, **kw))
    frames = [r.fit(bX, bY, tX, tY).history_.to_frame() for r in runs]
    cols = ["n_train", "test_rmse", "chosen", "equation"]
    for f in frames[1:]:
        pd.testing.assert_frame_equal(frames[0][cols], f[cols])
    assert client.calls == 4


def test_history_round_trips_through_json():
    bX, bY, tX, tY = _linear_problem()
    bX = bX.copy()
    bX.iloc[5, 0] = np.nan
    h = IterativeSelection("coverage", SubsetLinear(), n_i=2, n_r=2).fit(bX, bY, tX, tY).history_
    text = json.dumps(h.to_dict(), allow_nan=False)
    assert SelectionHistory.from_dict(json.loads(text)) == h


# ------------------------------------------------------------------ the study
def test_the_repetitive_task_closes_its_lap_and_randomises_a_fifth():
    robot = MobileRobot()
    X, U = sampling_data.repetitive_task(robot, np.random.default_rng(0), 160, random_fraction=0.0)
    assert np.allclose(X[-1], X[0], atol=1e-9)
    X, U = sampling_data.repetitive_task(robot, np.random.default_rng(0), 2000)
    lap = np.tile(sampling_data.lap_inputs(), (13, 1))[:2000]
    changed = np.any(U != lap, axis=1).mean()
    assert 0.17 < changed < 0.23


def test_teleoperation_flies_within_the_input_bounds():
    drone = study.get_problem("drone")
    from symid.systems import Drone

    X, U = sampling_data.teleoperation(Drone(), np.random.default_rng(1), 300)
    bounds = np.asarray(Drone.input_bounds)
    assert np.isfinite(X).all() and X.shape == (301, 6)
    assert (U >= bounds[:, 0]).all() and (U <= bounds[:, 1]).all()
    assert drone.n_r == 10 and drone.n_buffer == 1000


def test_problem_data_have_matching_columns():
    for name, n in (("mobile-robot", 120), ("drone", 100)):
        bX, bY, tX, tY = sampling_data.problem_data(study.get_problem(name, n_buffer=n, n_test=50))
        assert len(bX) == n and len(tX) == 50
        assert list(bX.columns) == list(tX.columns) and list(bY.columns) == list(tY.columns)
    assert list(bY.columns) == ["vx", "vy", "vz", "theta", "phi", "psi"]
    with pytest.raises(ValueError, match="unknown sample-selection problem 'boat'"):
        study.get_problem("boat")


def test_run_selection_gives_a_json_record():
    problem = study.get_problem("mobile-robot", n_buffer=60, n_test=40, n_r=2, n_i=2,
                                regressor=TINY_SR)
    record = study.run_selection(problem, "robust-permit", seed=3)
    json.dumps(record, allow_nan=False)
    steps = record["history"]["steps"]
    assert [s["n_train"] for s in steps] == [5, 6, 7, 8, 9, 10]
    assert set(record["thresholds"]) == {"x", "y", "phi"}
    with pytest.raises(ValueError, match="unknown selection method 'best'"):
        study.run_selection(problem, "best", seed=0)


def _record(method, seed, rmse_by_step, thresholds):
    """A hand-made record: one variable ``x``, training sizes 5, 6, 7, ..."""
    steps = [{"iteration": i + 1, "variable": "x", "n_train": 5 + i, "test_rmse": r,
              "median_test_rmse": r, "chosen": [i], "refused": [], "fit_seconds": 0.0,
              "select_seconds": 0.0, "equation": None} for i, r in enumerate(rmse_by_step)]
    history = {"steps": steps, "variables": ["x"], "initial": [0], "nan_rows": [],
               "n_buffer": 100, "stopped_by": "n_i", "seconds": 0.0}
    return {"problem": "toy", "method": method, "seed": seed, "thresholds": thresholds,
            "history": history}


def test_curves_and_samples_needed():
    th = {"x": 0.1}
    records = [_record("permit", 0, [1.0, 0.05, 0.01], th),
               _record("permit", 1, [1.0, 0.5, 0.05], th),
               _record("permit", 2, [0.5, 0.2, 0.09], th),
               _record("random", 0, [1.0, 1.0, 1.0], th),
               _record("random", 1, [1.0, 1.0, 0.01], th)]
    curves = study.selection_curves(records)
    permit = curves[curves["method"] == "permit"]
    assert permit["n_train"].tolist() == [5, 6, 7]
    assert permit["median"].tolist() == [1.0, 0.2, 0.05]
    needed = study.samples_needed(records).set_index(["variable", "method"])
    assert needed.loc[("x", "permit"), "median"] == 7.0     # reached at 6, 7, 7
    assert needed.loc[("x", "permit"), "reached"] == 3
    assert np.isinf(needed.loc[("x", "random"), "median"])  # 1 of 2 never gets there
    assert needed.loc[("x", "random"), "reached"] == 1
    table = study.samples_table(study.samples_needed(records))
    assert "not reached (1/2 reached)" in table and "7 [6, 7] (3/3)" in table


def _reaching(method, seed, n_reach, th=0.1):
    """A record whose ``x`` first gets below ``th`` at training size ``n_reach``
    (``None``: never, within sizes 5-40)."""
    rmse = [1.0 if n_reach is None or 5 + i < n_reach else 0.01 for i in range(36)]
    return _record(method, seed, rmse, {"x": th})


def test_samples_ratio_is_the_ratio_of_medians_with_an_interval_around_it():
    permit = [_reaching("permit", s, n) for s, n in enumerate((10, 12, 12, 14, 20))]
    random = [_reaching("random", s, n) for s, n in enumerate((20, 22, 24, 30, None))]
    (row,) = study.samples_ratio(permit + random, variable="x").to_dict("records")
    assert row["method"] == "permit" and row["reference"] == "random"
    assert row["ratio"] == pytest.approx(12 / 24)
    assert 0.0 <= row["low"] < row["ratio"] < row["high"] <= 20 / 20
    assert row["low"] < 12 / 30          # a resample with 3 of random's never-runs: 0
    again = study.samples_ratio(permit + random, variable="x")
    assert again.to_dict("records") == [row]                   # seeded resampling
    both = study.samples_ratio(permit + random, reference=("random", "permit"), variable="x")
    assert both[["method", "reference"]].values.tolist() == [["permit", "random"],
                                                             ["random", "permit"]]
    assert both["ratio"][1] == pytest.approx(24 / 12)
    wider = study.samples_ratio(permit + random, variable="x", confidence=0.99)
    assert wider["low"][0] <= row["low"] and wider["high"][0] >= row["high"]


def test_samples_ratio_counts_runs_that_never_get_there():
    never = [_reaching("sequential", s, None) for s in range(3)]
    permit = [_reaching("permit", s, 10) for s in range(3)]
    rows = study.samples_ratio(permit + never, reference="sequential", variable="x")
    assert rows["ratio"].tolist() == [0.0]                     # the reference never does
    rows = study.samples_ratio(permit + never, reference="permit", variable="x")
    assert np.isinf(rows[["ratio", "low", "high"]].to_numpy()).all()
    assert "| toy | Sequential | PERMIT | not reached | 3 / 3 |" in study.ratio_table(rows)
    one = study.samples_ratio(permit + [_reaching("random", 0, 20)], variable="x")
    assert one["ratio"][0] == 0.5 and np.isnan(one["low"][0])  # one reference run
    assert study.samples_ratio(permit, variable="x").empty      # no reference runs
    with pytest.raises(ValueError, match="confidence must be in"):
        study.samples_ratio(permit + never, confidence=1.5)


@settings(max_examples=15, deadline=None)
@given(st.lists(st.integers(6, 40), min_size=2, max_size=6),
       st.lists(st.integers(6, 40), min_size=2, max_size=6))
def test_samples_ratio_interval_stays_within_what_the_runs_allow(a, b):
    records = ([_reaching("permit", s, n) for s, n in enumerate(a)]
               + [_reaching("random", s, n) for s, n in enumerate(b)])
    row = study.samples_ratio(records, variable="x", n_resamples=200).iloc[0]
    assert row["ratio"] == pytest.approx(np.median(a) / np.median(b))
    assert min(a) / max(b) - 1e-12 <= row["low"] <= row["high"] <= max(a) / min(b) + 1e-12


def test_report_writes_the_curves_figure(tmp_path):
    th = {"x": 0.1}
    records = [_record(m, s, [1.0, 0.1 * (s + 1), 0.01], th)
               for m in ("permit", "sequential") for s in range(3)]
    text = study.selection_markdown(records, tmp_path)
    assert (tmp_path / "curves-toy.png").stat().st_size > 0
    assert "| toy | x | PERMIT |" in text and "Samples needed" in text
    assert "| toy | PERMIT | Sequential |" in text and "bootstrap interval" in text


def test_reproduce_sample_selection_smoke_writes_curves_and_resumes(tmp_path, capsys):
    from symid.cli import main
    from symid.experiments import RunStore

    db, out = tmp_path / "runs.db", tmp_path / "report"
    args = ["reproduce", "sample-selection", "--problem", "mobile-robot", "--smoke",
            "--db", str(db), "--out", str(out)]
    assert main(args) == 0
    text = (out / "sample-selection.md").read_text()
    for label in ("PERMIT", "Random", "Sequential", "Max. variance", "Output coverage",
                  "PERMIT (MGGP)"):
        assert label in text
    assert "Samples needed" in text and (out / "curves-mobile-robot.png").exists()
    store = RunStore(db)
    frame = store.frame("sample-selection")
    assert len(frame) == 7 and set(frame["status"]) == {"done"}
    assert {"final_rmse:x", "final_rmse:y", "final_rmse:phi", "record"} <= set(frame.columns)
    capsys.readouterr()
    assert main(args) == 0   # everything is stored: nothing runs again
    assert "7 already stored" in capsys.readouterr().out


def test_control_check_learns_from_the_selected_samples_only():
    from symid.studies.sample_selection import control_check, selected_dataset

    data = selected_dataset("permit", seed=0, n_samples=14, n_r=3)
    assert len(data.sequence_ids) == 14 and data.n_samples == 28
    (record,) = control_check([0], "permit", n_samples=14, n_r=3)
    assert set(record) >= {"success", "ratio", "return_learned", "return_reference"}
    assert record["return_learned"] < 0 and record["return_reference"] < 0
    assert record["ratio"] == pytest.approx(record["return_reference"]
                                            / record["return_learned"])


def test_selected_dataset_comes_from_the_problems_buffer():
    from symid.studies.sample_selection import mobile_robot_problem, selected_dataset
    from symid.systems import make

    robot = make("mobile-robot")
    noisy = mobile_robot_problem(options={"random_fraction": 0.2, "noise_std": 0.002})
    for problem, exact in ((None, True), (noisy, False)):
        data = selected_dataset("random", seed=0, n_samples=11, n_r=2, problem=problem)
        frame = data.to_frame()
        X, U = frame[["x", "y", "phi"]].to_numpy(), frame[["vf", "va"]].to_numpy()
        step = robot.step(X[0::2], U[0::2])
        err = np.abs(X[1::2, :2] - step[:, :2]).max()
        assert (err < 1e-12) == exact, (problem, err)


def test_repetitive_task_noise_is_measurement_noise():
    from symid.studies.sample_selection import repetitive_task
    from symid.systems import make

    robot = make("mobile-robot")
    clean, U = repetitive_task(robot, np.random.default_rng(3), 200)
    noisy, U2 = repetitive_task(robot, np.random.default_rng(3), 200, noise_std=1e-3)
    np.testing.assert_array_equal(U, U2)
    err = noisy[:, :2] - clean[:, :2]
    assert 0.5e-3 < np.std(err) < 2e-3 and abs(np.mean(err)) < 3e-4


def test_teleoperation_noise_is_on_the_buffer_only():
    from symid.studies import sample_selection as study
    from symid.studies.sample_selection import teleoperation
    from symid.systems import make

    drone = make("drone")
    clean, U = teleoperation(drone, np.random.default_rng(4), 150)
    noisy, U2 = teleoperation(drone, np.random.default_rng(4), 150, noise_std=[0.01] * 3
                              + [0.002] * 3)
    np.testing.assert_array_equal(U, U2)          # the pilot saw the true states
    assert 0.005 < np.std(noisy[:, 0] - clean[:, 0]) < 0.02
    with pytest.raises(ValueError, match="noise_std must be >= 0"):
        teleoperation(drone, np.random.default_rng(4), 10, noise_std=-1.0)
    quiet = study.drone_problem(n_buffer=120, n_test=40)
    loud = quiet.replace(options={"noise_std": [0.01] * 3 + [0.002] * 3})
    _, _, tX, tY = sampling_data.problem_data(quiet)
    bX, _, tX2, tY2 = sampling_data.problem_data(loud)
    assert tX.equals(tX2) and tY.equals(tY2)      # the test flight stays exact
