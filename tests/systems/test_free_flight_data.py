"""The free-flying objects' data pipeline (Kim & Billard 2012, Sec. 4.1.2): markers' pose ->
filtered, spline-differentiated regression data of ``xi_ddot = f(xi, xi_dot)``."""

import json
import warnings

import numpy as np
import pandas as pd
import pytest

from symid.data import Normalizer
from symid.systems import FreeFlyingObject
from symid.systems._free_flying_data import INPUTS, TARGETS, euler_angles, second_order_data

TS = 1 / 120
EDGE = 12  # frames (0.1 s) at each end of a throw where the filter's padding shows
REL = 5e-3  # interior error bound, relative to the largest true value of the quantity


def _throws(obj, seed, n_throws=3, duration=1.0):
    system = FreeFlyingObject(obj)
    X, recorded = system.record_throws(seed, n_throws=n_throws, duration=duration,
                                       noise_std=0.0)
    return system, X, recorded


@pytest.fixture(scope="module")
def hammer():
    return _throws("hammer", 0)


def _interior(values, n_throws):
    values = np.asarray(values).reshape(n_throws, -1, values.shape[-1])
    return values[:, EDGE:-EDGE]


@pytest.mark.parametrize("obj", ["hammer", "half-bottle", "racket"])
@pytest.mark.parametrize("seed", [0, 1])
def test_recovers_true_grasp_point_derivatives(obj, seed):
    system, X, recorded = _throws(obj, seed)
    inputs, targets = second_order_data(recorded, Ts=TS)
    assert list(inputs.columns) == list(INPUTS) and list(targets.columns) == list(TARGETS)
    assert len(inputs) == X.shape[0] * X.shape[1]
    g, v, a = system.grasp_kinematics(X)
    xdot = system.dynamics(X)
    truth = {"gx": g, "gvx": v, "gwx": X[..., 10:13],  # body-frame angular velocity
             "gax": a, "gdwx": xdot[..., 10:13]}
    for first, true in truth.items():
        frame = targets if first in targets.columns else inputs
        j = list(frame.columns).index(first)
        est = _interior(frame.to_numpy()[:, j:j + 3], len(X))
        err = np.abs(est - true[:, EDGE:-EDGE]).max()
        assert err <= REL * np.abs(true).max(), (first, err, np.abs(true).max())


def test_quaternions_are_unit_and_match_the_body(hammer):
    _, X, recorded = hammer
    inputs, _ = second_order_data(recorded, Ts=TS)
    q = inputs[["gqw", "gqx", "gqy", "gqz"]].to_numpy()
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    true = X[..., 6:10].reshape(-1, 4)
    assert np.abs(np.abs(np.sum(q * true, axis=1)) - 1).max() < 1e-6  # same rotation
    euler = euler_angles(inputs)
    assert list(euler.columns) == ["roll", "pitch", "yaw"] and euler.index.equals(inputs.index)


def test_a_dataset_gives_the_same_data_as_the_raw_frames():
    data = FreeFlyingObject("hammer").collect("throws", seed=0, n_throws=2, duration=0.5,
                                              noise_std=0.0)
    _, _, recorded = _throws("hammer", 0, n_throws=2, duration=0.5)
    from_data = second_order_data(data)
    from_arrays = second_order_data(recorded, Ts=TS)
    for a, b in zip(from_data, from_arrays, strict=True):
        np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), atol=1e-9)


def test_sign_flipped_quaternions_give_the_same_data(hammer):
    _, _, recorded = hammer
    flipped = recorded.copy()
    rng = np.random.default_rng(0)
    flip = rng.random(recorded.shape[:2]) < 0.3
    flipped[..., 3:7][flip] *= -1
    flipped[1, :, 3:7] *= -1  # a whole throw of the other sign
    for a, b in zip(second_order_data(flipped, Ts=TS), second_order_data(recorded, Ts=TS),
                    strict=True):
        np.testing.assert_allclose(a.to_numpy(), b.to_numpy(), atol=1e-9)


@pytest.mark.parametrize("length", [1, 3, 5])
def test_short_gaps_are_interpolated(hammer, length):
    _, _, recorded = hammer
    gappy = recorded.copy()
    gappy[1, 50:50 + length] = np.nan
    gappy[2, 30] = np.nan
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        inputs, targets = second_order_data(gappy, Ts=TS)
    clean_inputs, clean_targets = second_order_data(recorded, Ts=TS)
    assert inputs.index.equals(clean_inputs.index)
    pose = np.abs(inputs.to_numpy()[:, :7] - clean_inputs.to_numpy()[:, :7]).max()
    assert pose < 3e-3  # metres / quaternion units; measured 1.8e-3 for 5 frames
    err = np.abs(targets.to_numpy() - clean_targets.to_numpy()).max(axis=0)
    # measured for a 5-frame gap of the hammer: 1.1 m/s^2 and 12 rad/s^2, 3-4 % of the scale
    assert np.all(err <= 0.1 * np.abs(clean_targets.to_numpy()).max(axis=0)), err
    far = np.abs(inputs.index.get_level_values("k") - 50) > 20
    assert np.allclose(targets[far], clean_targets[far], rtol=0, atol=0.05)


def test_linear_fill_is_available_and_worse(hammer):
    _, _, recorded = hammer
    gappy = recorded.copy()
    gappy[1, 50:53] = np.nan
    clean = second_order_data(recorded, Ts=TS)[1].to_numpy()
    errs = {fill: np.abs(second_order_data(gappy, Ts=TS, gap_fill=fill)[1].to_numpy()
                         - clean).max() for fill in ("cubic", "linear")}
    assert errs["cubic"] < errs["linear"]


def test_nan_frames_at_the_ends_are_cut_off(hammer):
    _, _, recorded = hammer
    gappy = recorded.copy()
    gappy[0, :20] = np.nan
    gappy[0, -3:] = np.nan
    inputs, _ = second_order_data(gappy, Ts=TS)
    k = inputs.loc[0].index.to_numpy()
    assert k[0] == 20 and k[-1] == recorded.shape[1] - 4


def test_long_gap_rejects_the_throw_with_a_message(hammer):
    _, _, recorded = hammer
    gappy = recorded.copy()
    gappy[1, 40:52] = np.nan
    with pytest.warns(UserWarning, match=r"throw 1 rejected: a gap of 12 frame\(s\)"):
        inputs, _ = second_order_data(gappy, Ts=TS)
    assert inputs.index.get_level_values("sequence").unique().tolist() == [0, 2]
    with pytest.warns(UserWarning, match="throw 1"):
        second_order_data(gappy, Ts=TS, max_gap=11)  # a gap of 12 frames is one too many
    second_order_data(gappy, Ts=TS, max_gap=12)


def test_every_throw_rejected_is_an_error(hammer):
    _, _, recorded = hammer
    gappy = recorded.copy()
    gappy[:, 40:50] = np.nan
    with pytest.warns(UserWarning), pytest.raises(ValueError, match="every throw was rejected"):
        second_order_data(gappy, Ts=TS)


@pytest.mark.parametrize(("kwargs", "match"), [
    (dict(max_gap=-1), "max_gap"), (dict(gap_fill="nearest"), "gap_fill"),
    (dict(cutoff=70.0), "cutoff"), (dict(Ts=None), "Ts"),
])
def test_bad_parameters_are_named(hammer, kwargs, match):
    _, _, recorded = hammer
    with pytest.raises(ValueError, match=match):
        second_order_data(recorded, **{"Ts": TS, **kwargs})


def test_normalizer_maps_training_outputs_into_range_and_round_trips(hammer):
    _, _, recorded = hammer
    _, targets = second_order_data(recorded, Ts=TS)
    norm = Normalizer().fit(targets)
    z = norm.transform(targets)
    assert isinstance(z, pd.DataFrame) and z.index.equals(targets.index)
    np.testing.assert_allclose(z.min(), -0.5, atol=1e-12)
    np.testing.assert_allclose(z.max(), 0.5, atol=1e-12)
    again = Normalizer.from_dict(json.loads(json.dumps(norm.to_dict())))
    np.testing.assert_allclose(again.inverse_transform(z), targets, rtol=1e-12, atol=1e-12)
    assert again.columns_ == list(TARGETS)


def test_normalizer_edge_cases():
    norm = Normalizer().fit(np.array([[1.0, 2.0], [1.0, 4.0]]))  # a constant column
    np.testing.assert_allclose(norm.transform([[1.0, 3.0]]), [[0.0, 0.0]])
    with pytest.raises(RuntimeError, match="not fitted"):
        Normalizer().transform([[1.0]])
    with pytest.raises(ValueError, match="feature_range"):
        Normalizer(feature_range=(1.0, 0.0)).fit([[1.0]])
    with pytest.raises(ValueError, match="2 column"):
        norm.transform([[1.0, 2.0, 3.0]])
