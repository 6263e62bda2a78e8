"""ESNModel: echo state network regressor, its stateful step and analytic input Jacobian."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.linear_model import LinearRegression
from sklearn.metrics import r2_score
from sklearn.utils.estimator_checks import parametrize_with_checks

from symid.baselines._esn import ESNModel
from symid.testing import numeric_jacobian


def data(seed=0, lengths=(60, 45, 35)):
    """Smooth random input sequences (d=2) and two outputs that depend on their past."""
    rng = np.random.default_rng(seed)
    n = sum(lengths)
    t = np.arange(n) * 0.1
    X = np.column_stack([np.sin(t * rng.uniform(0.5, 2)) + 0.1 * rng.standard_normal(n),
                         np.cos(t * rng.uniform(0.5, 2))])
    Y = np.column_stack([np.tanh(X[:, 0] * X[:, 1]), np.roll(X[:, 0], 2) - X[:, 1] ** 2])
    return X, Y, list(lengths)


def previous_states(est, X):
    """The reservoir state before every row of one sequence, stepped from rest."""
    states = [est.initial_state()]
    for u in X[:-1]:
        states.append(est.step(states[-1], u)[0])
    return np.array(states)


def pendulum(seed, n_sequences=8, n=120, dt=1 / 30):
    """Angle (input) and angular velocity (target) of damped pendulum swings."""
    rng = np.random.default_rng(seed)
    angles, rates = [], []
    for _ in range(n_sequences):
        th, om = rng.uniform(-2, 2, size=2)
        for _ in range(n):
            angles.append(th)
            rates.append(om)
            for _ in range(10):  # semi-implicit Euler, dt/10
                om += dt / 10 * (-9.81 * np.sin(th) - 0.3 * om)
                th += dt / 10 * om
    return np.array(angles)[:, None], np.array(rates), [n] * n_sequences


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 100), st.floats(0.1, 0.8), st.floats(0.1, 1.0), st.floats(0.2, 2.0))
def test_jacobian_equals_finite_differences_of_a_step(seed, rho, leak, scaling):
    X, Y, lengths = data(seed)
    est = ESNModel(n_reservoir=30, spectral_radius=rho, leak_rate=leak, input_scaling=scaling,
                   ridge=1e-3, washout=3, random_state=seed).fit(X, Y, sequence_lengths=lengths)
    # the reference perturbs u_k with the previous reservoir state held fixed
    seq = X[:lengths[0]]
    S = previous_states(est, seq)
    reference = numeric_jacobian(lambda U: est.step(S, U)[1], seq)
    np.testing.assert_allclose(est.step_jacobian(S, seq), reference, rtol=1e-5, atol=1e-7)
    J = est.jacobian(X, sequence_lengths=lengths)
    assert J.shape == (len(X), 2, 2)
    np.testing.assert_allclose(J[:lengths[0]], reference, rtol=1e-5, atol=1e-7)


def test_predict_is_the_step_recursion_from_rest_per_sequence():
    X, Y, lengths = data()
    est = ESNModel(n_reservoir=25, leak_rate=0.7, washout=2, random_state=0).fit(X, Y, lengths)
    pred = est.predict(X, sequence_lengths=lengths)
    start = 0
    for length in lengths:
        seq = X[start:start + length]
        np.testing.assert_allclose(pred[start:start + length], est.predict(seq), atol=1e-12)
        state, out = est.reset(), []
        for u in seq:
            state, y = est.step(state, u)
            out.append(y)
        np.testing.assert_allclose(np.array(out), pred[start:start + length], atol=1e-12)
        start += length
    # warming up on a history, then stepping, continues the sequence
    state, y = est.step(est.initial_state(X[:6]), X[6])
    np.testing.assert_allclose(y, pred[6], atol=1e-12)
    assert np.array_equal(est.initial_state(), np.zeros(25))
    # one sequence by default: the reservoir carries over between the throws
    assert not np.allclose(est.predict(X), pred)


def test_shapes_single_output_and_batched_step():
    X, Y, lengths = data()
    est = ESNModel(n_reservoir=20, random_state=0).fit(X, Y[:, 0], lengths)
    assert est.predict(X).shape == (140,) and est.jacobian(X).shape == (140, 1, 2)
    state, y = est.step(est.reset(), X[0])
    assert state.shape == (20,) and y.shape == ()
    states, ys = est.step(np.zeros((5, 20)), X[:5])
    assert states.shape == (5, 20) and ys.shape == (5,)
    assert est.step_jacobian(states, X[:5]).shape == (5, 1, 2)
    assert np.array_equal(states, est.step(est.reset(), X[:5])[0])  # a state broadcasts
    multi = ESNModel(n_reservoir=20, random_state=0).fit(X, Y)
    assert multi.predict(X).shape == (140, 2) and multi.step(multi.reset(), X[0])[1].shape == (2,)
    assert np.isclose(np.max(np.abs(np.linalg.eigvals(multi.W_))), multi.spectral_radius)


def test_washout_samples_do_not_enter_the_fit():
    X, Y, lengths = data()
    est = ESNModel(n_reservoir=20, washout=4, random_state=0).fit(X, Y, lengths)
    corrupted = Y.copy()
    for start in np.cumsum(lengths) - lengths:
        corrupted[start:start + 4] = 1e3
    other = ESNModel(n_reservoir=20, washout=4, random_state=0).fit(X, corrupted, lengths)
    np.testing.assert_allclose(other.predict(X, lengths), est.predict(X, lengths), atol=1e-9)


def test_learns_a_velocity_from_positions_only():
    """The pendulum's rate is no function of its angle: only the reservoir's memory helps."""
    X, y, lengths = pendulum(0)
    Xt, yt, lengths_t = pendulum(1)
    est = ESNModel(n_reservoir=40, spectral_radius=0.5, washout=6, random_state=0)
    est.fit(X, y, sequence_lengths=lengths)
    keep = np.ones(len(Xt), dtype=bool)
    for start in np.cumsum(lengths_t) - lengths_t:
        keep[start:start + 6] = False  # Sec. 4.3: 0.05 s of data before predicting
    r2 = r2_score(yt[keep], est.predict(Xt, sequence_lengths=lengths_t)[keep])
    static = r2_score(yt[keep], LinearRegression().fit(X, y).predict(Xt)[keep])
    assert r2 > 0.98 and static < 0.2, (r2, static)


def test_same_random_state_same_model():
    X, Y, lengths = data()
    fit = [ESNModel(n_reservoir=30, random_state=s).fit(X, Y, lengths).predict(X, lengths)
           for s in (7, 7, 8)]
    assert np.array_equal(fit[0], fit[1]) and not np.allclose(fit[0], fit[2])


@pytest.mark.parametrize("params, match", [
    ({"spectral_radius": 0.0}, "spectral_radius"),
    ({"spectral_radius": -0.5}, "spectral_radius"),
    ({"leak_rate": 0.0}, "leak_rate"),
    ({"leak_rate": 1.5}, "leak_rate"),
    ({"n_reservoir": 0}, "n_reservoir"),
    ({"n_reservoir": 2.5}, "n_reservoir"),
    ({"input_scaling": 0.0}, "input_scaling"),
    ({"ridge": -1.0}, "ridge"),
    ({"washout": -1}, "washout"),
    ({"spectral_radius": float("inf")}, r"'spectral_radius' must be a real number in \(0.0, inf\)"),
    ({"ridge": float("nan")}, "ridge"),
    ({"n_reservoir": True}, r"'n_reservoir' must be an int in \[1, inf\)"),
    ({"washout": 35}, r"washout=35 .* sequence 2 has 35 samples"),
])
def test_bad_parameters_are_named(params, match):
    X, Y, lengths = data()
    with pytest.raises(ValueError, match=match):
        ESNModel(**params).fit(X, Y, sequence_lengths=lengths)


@pytest.mark.parametrize("lengths, match", [([60, 45], r"sum to .*\(140\).* sums to 105"),
                                            ([70, 70, 0], "integers >= 1"),
                                            ([70.0, 70.0], "integers >= 1")])
def test_bad_sequence_lengths_are_named(lengths, match):
    X, Y, _ = data()
    with pytest.raises(ValueError, match=match):
        ESNModel(n_reservoir=10).fit(X, Y, sequence_lengths=lengths)
    est = ESNModel(n_reservoir=10, random_state=0).fit(X, Y)
    with pytest.raises(ValueError, match=match):
        est.predict(X, sequence_lengths=lengths)


def test_bad_state_or_input_shape_is_named():
    X, Y, _ = data()
    est = ESNModel(n_reservoir=10, random_state=0).fit(X, Y)
    with pytest.raises(ValueError, match="n_reservoir=10"):
        est.step(np.zeros(9), X[0])
    with pytest.raises(ValueError, match="n_features_in_=2"):
        est.step_jacobian(est.reset(), X[0, :1])


def _recurrent(estimator):
    why = "an ESN's output depends on the earlier rows of its sequence (its reservoir state)"
    return {"check_methods_subset_invariance": why,
            "check_methods_sample_order_invariance": why}


@parametrize_with_checks([ESNModel(n_reservoir=20, random_state=0)],
                         expected_failed_checks=_recurrent, xfail_strict=True)
def test_sklearn_contract(estimator, check):
    check(estimator)
