"""``symid.data.Dataset``: construction, I/O, learning views, splits and bad input."""

import warnings

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.data import Dataset, lag_names, wrap_angle

PROPERTY = settings(max_examples=60, deadline=None)


def _two_sequences():
    """Sequences ``a`` (4 samples) and ``b`` (3), time from 10 s, Ts = 0.1 s."""
    return pd.DataFrame({
        "run": ["a"] * 4 + ["b"] * 3,
        "time": [10.0, 10.1, 10.2, 10.3, 0.0, 0.1, 0.2],
        "pos": [0.0, 1.0, 4.0, 9.0, 5.0, 6.0, 8.0],
        "force": [1.0, 2.0, 3.0, 4.0, 0.5, 0.5, 0.5],
    })


# ------------------------------------------------------------------ construction
def test_frame_construction_infers_ts_and_numbers_samples_per_sequence():
    data = Dataset(_two_sequences(), states=["pos"], inputs=["force"], time="time",
                   sequence="run")
    assert data.Ts == pytest.approx(0.1)
    assert data.sequence_ids == ["a", "b"]
    assert list(data.frame.columns) == ["sequence", "k", "pos", "force"]
    assert data.frame["k"].tolist() == [0, 1, 2, 3, 0, 1, 2]
    assert len(data) == data.n_samples == 7
    assert "7 samples in 2 sequence(s)" in repr(data)


def test_given_ts_is_checked_against_the_time_column():
    frame = _two_sequences()
    assert Dataset(frame, states=["pos"], Ts=0.1, time="time", sequence="run").Ts == 0.1
    with pytest.raises(ValueError, match=r"inconsistent sampling period at row 1: .* Ts = 0.2"):
        Dataset(frame, states=["pos"], Ts=0.2, time="time", sequence="run")


def test_rows_of_interleaved_sequences_keep_their_order():
    frame = pd.DataFrame({"s": [1, 2, 1, 2, 1], "x": [0.0, 10.0, 1.0, 11.0, 2.0]})
    data = Dataset(frame, states=["x"], Ts=1.0, sequence="s")
    assert data.sequence_ids == [1, 2]
    assert data.frame["x"].tolist() == [0.0, 1.0, 2.0, 10.0, 11.0]
    assert [a[:, 0].tolist() for a in data.arrays(["x"])] == [[0.0, 1.0, 2.0], [10.0, 11.0]]


def test_from_arrays_default_names_and_sequences():
    X = np.arange(12.0).reshape(6, 2)
    data = Dataset.from_arrays(X, np.ones(6), Ts=0.5, sequence_ids=[0, 0, 0, 1, 1, 1])
    assert data.states == ("x0", "x1") and data.inputs == ("u0",)
    assert data.sequence_ids == [0, 1]
    np.testing.assert_array_equal(data.frame[["x0", "x1"]].to_numpy(), X)
    outputs = Dataset.from_arrays(X[:, 0], Ts=0.5, states=["y"], outputs=True)
    assert outputs.outputs == ("y",) and outputs.states == ()


def test_csv_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    X = rng.uniform(-3, 3, (9, 2))
    data = Dataset.from_arrays(X, rng.normal(size=9), Ts=0.02, states=["p", "th"],
                               inputs=["u"], angles=["th"], sequence_ids=[4] * 5 + [7] * 4)
    path = tmp_path / "log.csv"
    data.to_csv(path)
    back = Dataset.from_csv(path, states=["p", "th"], inputs=["u"], angles=["th"], time="t",
                            sequence="sequence")
    assert back.Ts == pytest.approx(0.02, rel=1e-12)
    assert back.sequence_ids == [4, 7]
    pd.testing.assert_frame_equal(back.frame, data.frame, check_dtype=False)
    assert list(data.to_frame().columns) == ["sequence", "t", "p", "th", "u"]


# ------------------------------------------------------------------ transitions
def test_next_and_delta_targets_on_a_polynomial():
    k = np.arange(6.0)
    data = Dataset.from_arrays(k**2, 2 * k, Ts=0.1, states=["x"], inputs=["u"])
    X, Y = data.transitions("next")
    assert list(X.columns) == ["x", "u"] and list(Y.columns) == ["x"]
    assert X.index.names == ["sequence", "k"] and len(X) == 5
    np.testing.assert_array_equal(X["x"], k[:-1] ** 2)
    np.testing.assert_array_equal(X["u"], 2 * k[:-1])
    np.testing.assert_array_equal(Y["x"], k[1:] ** 2)
    _, D = data.transitions("delta")
    np.testing.assert_array_equal(D["x"], 2 * k[:-1] + 1)
    _, F = data.transitions("derivative", "forward")
    np.testing.assert_allclose(F["x"], (2 * k[:-1] + 1) / 0.1)


def test_central_and_spline_derivatives_are_exact_on_a_quadratic():
    Ts = 0.1
    t = np.arange(12) * Ts
    data = Dataset.from_arrays(3 * t**2 - t, Ts=Ts, states=["x"])
    _, C = data.transitions("derivative", "central")
    assert len(C) == len(t)                       # every sample, ends one-sided
    np.testing.assert_allclose(C["x"], 6 * t - 1, atol=1e-9)


def _sine_derivative_error(Ts, method, margin=5):
    t = np.arange(0.0, 4.0, Ts)
    data = Dataset.from_arrays(np.sin(2 * t), Ts=Ts, states=["x"])
    X, Y = data.transitions("derivative", method)
    k = X.index.get_level_values("k").to_numpy()
    err = np.abs(Y["x"].to_numpy() - 2 * np.cos(2 * k * Ts))
    return err[margin:-margin].max(), err.max()


def test_central_derivative_error_is_second_order():
    coarse, coarse_all = _sine_derivative_error(0.04, "central")
    fine, fine_all = _sine_derivative_error(0.02, "central")
    assert 3.5 < coarse / fine < 4.5
    assert 3.0 < coarse_all / fine_all < 5.0      # the one-sided ends are second order too
    forward, _ = _sine_derivative_error(0.04, "forward")
    assert forward > 10 * coarse


def _decay_field_errors(Ts):
    """Largest error of the midpoint and the forward derivative against the field
    ``dx/dt = -x`` of ``x = exp(-t)``, each at the row's regressor state."""
    t = np.arange(0.0, 3.0, Ts)
    data = Dataset.from_arrays(np.exp(-t), np.zeros_like(t), Ts=Ts, states=["x"],
                               inputs=["u"])
    out = []
    for method in ("midpoint", "forward"):
        X, Y = data.transitions("derivative", method)
        out.append(np.abs(Y["x"].to_numpy() + X["x"].to_numpy()).max())
    return out


def test_midpoint_derivative_is_the_field_at_the_midpoint_to_second_order():
    (mid_coarse, fwd_coarse), (mid_fine, fwd_fine) = (_decay_field_errors(0.1),
                                                      _decay_field_errors(0.05))
    assert 3.5 < mid_coarse / mid_fine < 4.5          # second order
    assert 1.7 < fwd_coarse / fwd_fine < 2.3          # the forward difference: first order
    assert mid_coarse < fwd_coarse / 50


def test_midpoint_rows_hold_the_input_of_the_step_and_cross_the_wrap():
    theta = wrap_angle(np.array([3.0, 3.1, 3.2, 3.3]))      # crosses +pi
    u = np.array([1.0, 2.0, 3.0, 4.0])
    data = Dataset.from_arrays(theta, u, Ts=0.1, states=["theta"], inputs=["u"],
                               angles=["theta"])
    X, Y = data.transitions("derivative", "midpoint")
    assert len(X) == 3
    np.testing.assert_allclose(Y["theta"], 1.0)                # 0.1 rad per 0.1 s
    np.testing.assert_allclose(X["theta"], wrap_angle(np.array([3.05, 3.15, 3.25])))
    np.testing.assert_array_equal(X["u"], u[:-1])
    with pytest.raises(ValueError, match="midpoint"):
        from symid.data import derivative
        derivative(theta[:, None], 0.1, "midpoint")


def test_spline_derivative_is_accurate_on_smooth_data():
    interior, _ = _sine_derivative_error(0.05, "spline")
    central, _ = _sine_derivative_error(0.05, "central")
    assert interior < 1e-3 and interior < central


def test_spline_derivative_beats_central_differences_on_noisy_data():
    Ts = 0.05
    t = np.arange(0.0, 6.0, Ts)
    x = np.sin(2 * t) + 0.01 * np.random.default_rng(1).standard_normal(t.size)
    data = Dataset.from_arrays(x, Ts=Ts, states=["x"])
    errors = {}
    for method in ("central", "spline"):
        _, Y = data.transitions("derivative", method, smoothing="gcv")
        errors[method] = np.sqrt(np.mean((Y["x"].to_numpy() - 2 * np.cos(2 * t))[5:-5] ** 2))
    assert errors["spline"] < errors["central"] / 3


def test_interpolating_spline_derivative_of_a_simulated_velocity_with_kinks():
    # a pendulum under switching inputs: GCV would over-smooth; the default interpolates
    from symid.systems import make

    pendulum = make("pendulum")
    data = pendulum.collect("random-5s", seed=0)
    X, Y = data.transitions("derivative", "spline")
    true = pendulum.dynamics(X[["alpha", "omega"]].to_numpy(), X[["u"]].to_numpy())
    err = np.sqrt(np.mean((Y.to_numpy() - true) ** 2, axis=0))
    assert err[0] < 0.05 * true[:, 0].std() and err[1] < 0.5 * true[:, 1].std()
    with pytest.raises(ValueError, match="smoothing"):
        data.transitions("derivative", "spline", smoothing="lots")


# ------------------------------------------------------------------ angles
def test_wrap_angle_range():
    a = np.array([-np.pi, np.pi, 3 * np.pi, -7.0, 0.5, 2 * np.pi - 1e-9])
    w = wrap_angle(a)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(a), atol=1e-12)
    assert w[1] == pytest.approx(-np.pi)


def test_angles_are_wrapped_and_next_continues_through_pi():
    th = 2.9 + 0.1 * np.arange(8)                 # crosses pi between samples 2 and 3
    data = Dataset.from_arrays(th, Ts=0.1, states=["th"], angles=["th"])
    stored = data.frame["th"].to_numpy()
    assert np.all((stored >= -np.pi) & (stored < np.pi))
    np.testing.assert_allclose(stored, wrap_angle(th))
    X, Y = data.transitions("next")
    np.testing.assert_allclose(Y["th"] - X["th"], 0.1, atol=1e-12)   # x_k + wrapped change
    _, D = data.transitions("delta")
    np.testing.assert_allclose(D["th"], 0.1, atol=1e-12)
    _, C = data.transitions("derivative", "central")
    np.testing.assert_allclose(C["th"], 1.0, atol=1e-9)


def test_radian_angles_give_no_warning():
    th = wrap_angle(0.3 * np.arange(50))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        Dataset.from_arrays(th, Ts=0.1, states=["th"], angles=["th"])


@pytest.mark.parametrize("degrees", [
    wrap_angle(np.deg2rad(1.5 * np.arange(400))) * 180 / np.pi,  # slow turn, [-180, 180)
    np.mod(40.0 * np.arange(30), 360.0),                         # coarse, [0, 360)
], ids=["slow", "coarse"])
def test_angles_in_degrees_warn(degrees):
    with pytest.warns(UserWarning, match=r"angle column 'heading'.*radians"):
        Dataset.from_arrays(degrees, Ts=0.05, states=["heading"], angles=["heading"])


# ------------------------------------------------------------------ filtering
def test_butterworth_filter_reduces_noise_without_phase_lag():
    Ts, freq = 0.01, 0.5
    t = np.arange(0.0, 6.0, Ts)
    true = np.sin(2 * np.pi * freq * t)
    noisy = true + 0.1 * np.random.default_rng(0).standard_normal(t.size)
    data = Dataset.from_arrays(noisy, Ts=Ts, states=["x"])
    X, _ = data.transitions("next", filter_cutoff=2.0)
    raw, _ = data.transitions("next")
    smooth = X["x"].to_numpy()
    rms = lambda e: np.sqrt(np.mean(e**2))  # noqa: E731
    assert rms(smooth - true[:-1]) < 0.3 * rms(raw["x"].to_numpy() - true[:-1])
    basis = np.column_stack([np.sin(2 * np.pi * freq * t[:-1]), np.cos(2 * np.pi * freq * t[:-1])])
    a, b = np.linalg.lstsq(basis, smooth, rcond=None)[0]
    assert abs(np.arctan2(b, a)) < 0.02          # zero phase: a causal filter lags ~0.2 rad


def test_filter_cutoff_above_nyquist_is_refused():
    data = Dataset.from_arrays(np.arange(10.0), Ts=0.1, states=["x"])
    with pytest.raises(ValueError, match=r"filter cutoff must be in \(0, 5\) Hz"):
        data.transitions(filter_cutoff=6.0)


# ------------------------------------------------------------------ sequence boundaries
def _code(s, k):
    return 1000.0 * s + k


# each column's value at sample k of sequence s, so a wrong row or column is seen
COLUMNS = {"x": lambda c: c, "z": lambda c: c + 0.5, "u": lambda c: -c, "w": lambda c: -c - 0.5}


@st.composite
def multi_sequence(draw, min_length=1):
    """A frame whose rows encode (sequence, k), with the sequences' rows interleaved."""
    lengths = draw(st.lists(st.integers(min_length, 9), min_size=1, max_size=5))
    labels = draw(st.permutations([s for s, n in enumerate(lengths) for _ in range(n)]))
    as_text = draw(st.booleans())
    seen = [0] * len(lengths)
    rows = []
    for s in labels:
        code = _code(s, seen[s])
        rows.append([f"run{s}" if as_text else s] + [f(code) for f in COLUMNS.values()])
        seen[s] += 1
    frame = pd.DataFrame(rows, columns=["run", *COLUMNS])
    index = {(f"run{s}" if as_text else s): s for s in range(len(lengths))}
    return frame, lengths, index


@PROPERTY
@given(multi_sequence())
def test_transitions_never_cross_a_sequence_boundary(case):
    frame, lengths, index = case
    data = Dataset(frame, states=["x", "z"], inputs=["u", "w"], Ts=1.0, sequence="run")
    X, Y = data.transitions("next")
    assert len(X) == sum(n - 1 for n in lengths)
    for row, (sid, k) in enumerate(X.index):
        s = index[sid]
        assert k + 1 < lengths[s]
        for name, f in COLUMNS.items():
            assert X[name].iloc[row] == f(_code(s, k))
        assert (Y["x"].iloc[row], Y["z"].iloc[row]) == (_code(s, k + 1), _code(s, k + 1) + 0.5)


@PROPERTY
@given(multi_sequence(min_length=4), st.integers(1, 3), st.integers(0, 3))
def test_narx_lags_never_cross_a_sequence_boundary(case, ny, nu):
    frame, lengths, index = case
    data = Dataset(frame, outputs=["x", "z"], inputs=["u", "w"], Ts=1.0, sequence="run")
    X, Y = data.lagged(ny, nu)
    lag = max(ny, nu)
    assert list(X.columns) == lag_names(["x", "z"], ny) + lag_names(["u", "w"], nu)
    assert len(X) == sum(n - lag for n in lengths)
    lags = [(v, i) for v in ("x", "z") for i in range(ny)] + [(v, i) for v in ("u", "w")
                                                               for i in range(nu)]
    for row, (sid, k) in enumerate(X.index):
        s = index[sid]
        assert lag - 1 <= k < lengths[s] - 1
        assert Y["x"].iloc[row] == _code(s, k + 1) and Y["z"].iloc[row] == _code(s, k + 1) + 0.5
        for (v, i), column in zip(lags, X.columns, strict=True):
            assert X[column].iloc[row] == COLUMNS[v](_code(s, k - i)), (column, v, i)


@st.composite
def partition(draw):
    n = draw(st.integers(1, 8))
    cuts = sorted(draw(st.lists(st.integers(0, n), max_size=3)))
    return n, list(np.diff([0, *cuts, n]))


@PROPERTY
@given(partition(), st.integers(0, 2**32 - 1))
def test_split_by_whole_sequences(case, seed):
    n, sizes = case
    ids = np.repeat(np.arange(n) * 3, 2 + np.arange(n) % 3)
    data = Dataset.from_arrays(np.arange(ids.size, dtype=float), Ts=1.0, sequence_ids=ids)
    parts = data.split(sizes, seed=seed)
    again = data.split(sizes, seed=seed)
    assert [p.sequence_ids for p in parts] == [p.sequence_ids for p in again]
    assert [len(p.sequence_ids) for p in parts] == sizes
    flat = [sid for p in parts for sid in p.sequence_ids]
    assert sorted(flat) == data.sequence_ids                 # disjoint, union complete
    whole = dict(data.sequences())
    for part in parts:
        for sid, f in part.sequences():                       # sequences stay whole
            np.testing.assert_array_equal(f.to_numpy(), whole[sid].to_numpy())


def test_split_without_shuffle_keeps_the_order():
    data = Dataset.from_arrays(np.arange(6.0), Ts=1.0, sequence_ids=[5, 5, 1, 1, 9, 9])
    first, second = data.split((2, 1), shuffle=False)
    assert first.sequence_ids == [5, 1] and second.sequence_ids == [9]


# ------------------------------------------------------------------ bad input
def test_missing_column_lists_the_columns_present():
    with pytest.raises(ValueError, match=r"\['vel'\] not in the data; columns present: "
                                         r"\['run', 'time', 'pos', 'force'\]"):
        Dataset(_two_sequences(), states=["pos", "vel"], Ts=0.1)


def test_non_numeric_column():
    frame = _two_sequences().assign(force=list("abcdefg"))
    with pytest.raises(ValueError, match=r"\['force'\] are not numeric"):
        Dataset(frame, states=["pos"], inputs=["force"], Ts=0.1)


def test_time_must_increase_and_the_row_is_named():
    frame = _two_sequences()
    frame.loc[5, "time"] = -0.5
    with pytest.raises(ValueError, match=r"time does not increase at row 5 \(t = 0.0 then -0.5\)"):
        Dataset(frame, states=["pos"], time="time", sequence="run")


def test_inconsistent_sampling_period_names_the_row():
    frame = _two_sequences()
    frame.loc[2, "time"] = 10.25
    with pytest.raises(ValueError, match=r"inconsistent sampling period at row 2: t jumps by "
                                         r"0.15 s but Ts = 0.1 s"):
        Dataset(frame, states=["pos"], time="time", sequence="run")


def test_nan_rows_are_an_error_naming_column_and_count():
    frame = _two_sequences()
    frame.loc[[1, 5], "force"] = np.nan
    with pytest.raises(ValueError, match=r"2 row\(s\) \(first: row 1\) in column\(s\) "
                                         r"'force' \(2 row\(s\)\).*drop_nan=True") as info:
        Dataset(frame, states=["pos"], inputs=["force"], time="time", sequence="run")
    assert "'pos'" not in str(info.value)


def test_dropped_nan_rows_split_the_sequence():
    frame = pd.DataFrame({"t": np.arange(10) * 0.1, "x": np.arange(10.0), "u": 1.0})
    frame.loc[4, "u"] = np.nan
    with pytest.warns(UserWarning, match=r"dropped 1 row\(s\) with NaN"):
        data = Dataset(frame, states=["x"], inputs=["u"], time="t", drop_nan=True)
    assert len(data.sequence_ids) == 2 and len(data) == 9
    X, Y = data.transitions("delta")
    assert len(X) == 3 + 4
    np.testing.assert_array_equal(Y["x"], 1.0)                # no step across the gap
    Xl, _ = data.lagged(2, 2)
    assert len(Xl) == 2 + 3


def test_missing_sequence_id_is_an_error():
    frame = _two_sequences().astype({"run": object})
    frame.loc[3, "run"] = None
    with pytest.raises(ValueError, match=r"sequence column 'run' has no id in 1 row\(s\) "
                                         r"\(first: row 3\)"):
        Dataset(frame, states=["pos"], Ts=0.1, sequence="run")


def test_sequence_shorter_than_the_lags_is_named():
    data = Dataset(_two_sequences(), states=["pos"], inputs=["force"], Ts=0.1, sequence="run")
    with pytest.raises(ValueError, match=r"sequence 'b' has 3 sample\(s\), fewer than the 4 "
                                         r"that lags ny=3, nu=1 need"):
        data.lagged(3, 1)
    with pytest.raises(ValueError, match=r"ny >= 1 and nu >= 0, got ny=0"):
        data.lagged(0, 1)


def test_sequence_too_short_for_a_derivative_is_named():
    data = Dataset.from_arrays(np.arange(7.0), Ts=0.1, sequence_ids=[0] * 5 + [1] * 2)
    assert len(data.transitions("derivative", "central")[0]) == 7
    with pytest.raises(ValueError, match=r"sequence 1 has 2 sample\(s\); the 'spline' "
                                         r"derivative needs at least 5"):
        data.transitions("derivative", "spline")


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"target": "next_state"}, r"unknown target 'next_state'; known: \['next', 'delta'"),
    ({"target": "derivative", "derivative": "backward"},
     r"unknown derivative method 'backward'; known: \['forward', 'central', 'spline', "
     r"'midpoint'\]"),
    ({"derivative": "centre"}, r"unknown derivative method 'centre'"),
])
def test_unknown_target_or_derivative(kwargs, match):
    data = Dataset.from_arrays(np.arange(6.0), Ts=0.1)
    with pytest.raises(ValueError, match=match):
        data.transitions(**kwargs)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({}, r"give the sampling period Ts \(or a time column"),
    ({"Ts": 0.0}, r"Ts must be a positive number of seconds, got 0.0"),
    ({"Ts": 0.1, "angles": ["force"]}, r"angle\(s\) \['force'\] are not among the variables"),
    ({"Ts": 0.1, "inputs": ["pos"]}, r"\['pos'\] named more than once"),
    ({"Ts": 0.1, "states": []}, r"at least one state or output"),
])
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        Dataset(_two_sequences(), **{"states": ["pos"], **kwargs})


def test_single_samples_cannot_give_ts():
    frame = pd.DataFrame({"t": [0.0, 5.0], "x": [1.0, 2.0], "s": [0, 1]})
    with pytest.raises(ValueError, match="cannot infer Ts from sequences of one sample"):
        Dataset(frame, states=["x"], time="t", sequence="s")


def test_reserved_variable_names_are_refused():
    frame = pd.DataFrame({"k": [0.0, 1.0], "x": [1.0, 2.0]})
    with pytest.raises(ValueError, match=r"\['k'\] are reserved"):
        Dataset(frame, states=["x", "k"], Ts=0.1)


def test_other_misuse():
    with pytest.raises(TypeError, match="use Dataset.from_arrays for arrays"):
        Dataset(np.zeros((3, 1)), states=["x"], Ts=0.1)
    data = Dataset(_two_sequences(), states=["pos"], Ts=0.1, sequence="run")
    with pytest.raises(ValueError, match=r"no sequence\(s\) \['c'\]; this dataset has"):
        data.select(["c"])
    with pytest.raises(ValueError, match=r"cannot split 2 sequence\(s\) into parts of \[2, 1\]"):
        data.split((2, 1), seed=0)
    outputs = Dataset(_two_sequences(), outputs=["pos"], Ts=0.1)
    with pytest.raises(ValueError, match="no state columns; use lagged"):
        outputs.transitions()
    with pytest.raises(FileNotFoundError, match="no such data file"):
        Dataset.from_csv("does-not-exist.csv", states=["x"])


def test_parquet_round_trip(tmp_path):
    pytest.importorskip("pyarrow")
    from symid.systems import make

    data = make("mobile-robot").collect("turtlebot", seed=0, n_sequences=2)
    path = tmp_path / "log.parquet"
    data.to_parquet(path)
    back = Dataset.from_parquet(path, states=["x", "y", "phi"], inputs=["vf", "va"],
                                angles=["phi"], time="t", sequence="sequence")
    pd.testing.assert_frame_equal(back.frame, data.frame)
    with pytest.raises(FileNotFoundError, match="no such data file"):
        Dataset.from_parquet(tmp_path / "none.parquet", states=["x"], Ts=0.1)
