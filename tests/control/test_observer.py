"""ModelObserver and noise_from_residuals: known noise recovered, estimates closer to the
truth than the observations, angles wrapped, bad settings named, the env policy's wiring."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.control import ModelObserver, noise_from_residuals
from symid.data import Dataset

A = np.array([[1.0, 0.05], [-0.2, 0.98]])
B = np.array([[0.0], [0.05]])


class Linear:
    """A known model with the fitted models' contract."""

    states_ = ["p", "v"]
    angles_ = ()

    def predict_step(self, X, U):
        return np.asarray(X) @ A.T + np.asarray(U) @ B.T

    def jacobian(self, X, U):
        return np.broadcast_to(A, (len(X), 2, 2)), np.broadcast_to(B, (len(X), 2, 1))


def noisy_log(n, measurement, process, seed, sequences=1):
    """True states, observations and inputs of ``sequences`` runs of the linear system."""
    rng = np.random.default_rng(seed)
    X, Z, U, ids = [], [], [], []
    for s in range(sequences):
        x = rng.standard_normal(2) * 0.1
        for _ in range(n):
            u = rng.uniform(-1, 1, 1)
            X.append(x)
            Z.append(x + measurement * rng.standard_normal(2))
            U.append(u)
            ids.append(s)
            x = A @ x + B @ u + process * rng.standard_normal(2)
    return np.array(X), np.array(Z), np.array(U), np.array(ids)


@settings(max_examples=6, deadline=None)
@given(st.sampled_from([0.02, 0.05, 0.1]), st.sampled_from([0.5, 1.0, 2.0]),
       st.integers(0, 1000))
def test_known_noise_levels_are_recovered_from_the_residuals(measurement, ratio, seed):
    # the process variance is what remains of the residual variance: it is identifiable
    # from 3,000 transitions when it is not far below the measurement variance (at a
    # quarter of its standard deviation the estimate was off by half on one seed)
    process = ratio * measurement
    _, Z, U, ids = noisy_log(1000, measurement, process, seed, sequences=3)
    data = Dataset.from_arrays(Z, U, Ts=0.05, sequence_ids=ids)
    noise = noise_from_residuals(Linear(), data)
    np.testing.assert_allclose(noise.measurement_std, measurement, rtol=0.2)
    np.testing.assert_allclose(noise.process_std, process, rtol=0.5)


def test_a_process_noise_far_below_the_measurement_noise_is_not_overestimated():
    _, Z, U, ids = noisy_log(1000, 0.05, 0.002, 3, sequences=3)
    noise = noise_from_residuals(Linear(), Dataset.from_arrays(Z, U, Ts=0.05, sequence_ids=ids))
    np.testing.assert_allclose(noise.measurement_std, 0.05, rtol=0.2)
    assert np.all(noise.process_std < 0.3 * noise.measurement_std)


def test_the_estimates_are_closer_to_the_states_than_the_observations():
    X, Z, U, _ = noisy_log(2000, 0.05, 0.01, seed=0)
    model = Linear()
    observer = ModelObserver(model.predict_step, 0.05, 0.01)
    estimates = [observer(Z[0])] + [observer(Z[k], U[k - 1]) for k in range(1, len(Z))]
    raw = np.sqrt(np.mean((Z - X) ** 2))
    filtered = np.sqrt(np.mean((np.array(estimates) - X) ** 2))
    assert filtered < 0.6 * raw


def test_an_angle_is_filtered_across_the_wrap():
    # a wheel turning at 2 rad/s, observed with noise of 0.1 rad; the estimate follows it
    # through +-pi and stays in [-pi, pi)
    Ts = 0.05

    def step(X, U):
        X = np.asarray(X, dtype=float)
        return np.column_stack([X[:, 0] + Ts * X[:, 1], X[:, 1]])

    def jac(X, U):
        J = np.broadcast_to(np.array([[1.0, Ts], [0.0, 1.0]]), (len(X), 2, 2))
        return J, np.zeros((len(X), 2, 1))

    rng = np.random.default_rng(1)
    observer = ModelObserver(step, [0.1, 0.1], [1e-4, 1e-4], jacobian=jac, angles=[True, False])
    errors, estimates = [], []
    for k in range(400):
        phi = (2.0 * k * Ts + np.pi) % (2 * np.pi) - np.pi
        z = np.array([phi + 0.1 * rng.standard_normal(), 2.0 + 0.1 * rng.standard_normal()])
        z[0] = (z[0] + np.pi) % (2 * np.pi) - np.pi
        x = observer(z, [0.0] if k else None)
        estimates.append(x[0])
        errors.append((x[0] - phi + np.pi) % (2 * np.pi) - np.pi)
    assert np.std(errors[100:]) < 0.05
    assert -np.pi <= min(estimates) and max(estimates) < np.pi


def test_a_model_that_blows_up_restarts_from_the_observation():
    def step(X, U):
        return np.full(np.shape(X), np.inf)

    def jac(X, U):
        return np.full((len(X), 1, 1), np.inf), np.zeros((len(X), 1, 1))

    observer = ModelObserver(step, 0.1, 0.1, jacobian=jac)
    observer([1.0])
    np.testing.assert_array_equal(observer([2.0], [0.0]), [2.0])
    assert observer.n_resets == 1


@pytest.mark.parametrize("kwargs, match", [
    (dict(measurement_std=-0.1, process_std=0.1), "measurement_std must be"),
    (dict(measurement_std=[0.1, 0.1, 0.1], process_std=0.1), r"one per state \(2\)"),
    (dict(measurement_std=0.1, process_std=np.nan), "process_std must be"),
])
def test_bad_noise_levels_are_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        observer = ModelObserver(Linear().predict_step, **kwargs)
        observer([0.0, 0.0])
        observer([0.0, 0.0], [0.0])


def test_no_noise_at_all_passes_the_observations_through():
    observer = ModelObserver(Linear().predict_step, 0.0, 0.0)
    observer([1.0, 0.0])
    np.testing.assert_array_equal(observer([0.5, 0.2], [0.0]), [0.5, 0.2])


def test_a_transition_without_jacobian_is_refused():
    with pytest.raises(TypeError, match="jacobian"):
        ModelObserver(lambda X, U: X, 0.1, 0.1)


def test_too_short_sequences_are_refused():
    data = Dataset.from_arrays(np.zeros((4, 2)), np.zeros((4, 1)), Ts=0.1,
                               sequence_ids=[0, 0, 1, 1])
    with pytest.raises(ValueError, match="at least 3 samples"):
        noise_from_residuals(Linear(), data)


def test_the_env_policy_filters_through_its_observer_and_resets_it():
    from symid.control import EnvActions, ObservationAdapter
    from symid.mbrl import EnvPolicy

    seen = []

    class Recorder:
        def __init__(self):
            self.resets = 0

        def reset(self):
            self.resets += 1

        def __call__(self, state, applied):
            seen.append((state.copy(), None if applied is None else applied.copy()))
            return state + 1.0

    planned = []

    def planner(X):
        planned.append(X.copy())
        return np.array([[0.5]])

    adapter = ObservationAdapter(("a",), (False,), (None,))
    actions = EnvActions(np.array([[-1.0, 1.0]]), None, (1,))
    observer = Recorder()
    policy = EnvPolicy(planner, adapter, actions, (1,), observer)
    policy.reset()
    policy.model_action(np.array([2.0]))
    policy.applied([0.7])                            # e.g. exploration noise
    policy.model_action(np.array([3.0]))
    assert seen[0][1] is None and seen[1][1].tolist() == [0.7]
    assert [p[0, 0] for p in planned] == [3.0, 4.0]  # the planner got the estimates
    policy.reset()
    assert observer.resets == 2
    policy.model_action(np.array([3.0]))
    assert seen[2][1] is None                        # a new episode has no previous action


def test_smoothing_is_closer_to_the_states_than_filtering_and_keeps_a_clean_log():
    from symid.control import NoiseEstimate, smooth_states

    X, Z, U, _ = noisy_log(2000, 0.05, 0.01, seed=2)
    data = Dataset.from_arrays(Z, U, Ts=0.05, states=["p", "v"])
    model = Linear()
    noise = NoiseEstimate(np.full(2, 0.05), np.full(2, 0.01))
    smoothed = smooth_states(model, data, noise)
    S = smoothed.arrays(["p", "v"])[0]
    observer = ModelObserver(model.predict_step, 0.05, 0.01)
    F = np.array([observer(Z[0])] + [observer(Z[k], U[k - 1]) for k in range(1, len(Z))])
    rmse = {name: np.sqrt(np.mean((E - X) ** 2)) for name, E in
            (("raw", Z), ("filtered", F), ("smoothed", S))}
    assert rmse["smoothed"] < 0.9 * rmse["filtered"] < 0.6 * rmse["raw"]
    np.testing.assert_array_equal(smoothed.arrays(list(smoothed.inputs))[0], U)
    clean = smooth_states(model, data, NoiseEstimate(np.zeros(2), np.full(2, 0.01)))
    np.testing.assert_allclose(clean.arrays(["p", "v"])[0], Z, atol=1e-12)


def test_a_refit_on_the_smoothed_log_undoes_the_attenuation():
    from sklearn.linear_model import LinearRegression

    from symid.mbrl import fit_denoised, fit_dynamics

    X, Z, U, ids = noisy_log(700, 0.05, 0.005, seed=4, sequences=3)
    data = Dataset.from_arrays(Z, U, Ts=0.05, states=["p", "v"], sequence_ids=ids)
    first = fit_dynamics("discrete", LinearRegression(), 0, data)
    model, form, scores, noise = fit_denoised("discrete", LinearRegression(), 0, data, first)
    assert form == "discrete" and set(scores) == {"discrete"}
    np.testing.assert_allclose(noise.measurement_std, 0.05, rtol=0.3)
    x0 = np.zeros((1, 2))
    A_raw = first[0].jacobian(x0, np.zeros((1, 1)))[0][0]
    A_new = model.jacobian(x0, np.zeros((1, 1)))[0][0]
    assert np.abs(A_new - A).max() < 0.5 * np.abs(A_raw - A).max()


def test_a_clean_log_is_not_refitted():
    from sklearn.linear_model import LinearRegression

    from symid.mbrl import fit_denoised, fit_dynamics

    X, _, U, ids = noisy_log(300, 0.0, 0.01, seed=5, sequences=2)
    data = Dataset.from_arrays(X, U, Ts=0.05, states=["p", "v"], sequence_ids=ids)
    first = fit_dynamics("discrete", LinearRegression(), 0, data)
    model, *_ = fit_denoised("discrete", LinearRegression(), 0, data, first)
    assert model is first[0]


def test_a_sequence_the_smoother_drives_off_the_log_is_kept_as_logged():
    from symid.control import NoiseEstimate, smooth_states

    class Wrong(Linear):                       # an unstable model that disagrees with the log
        def predict_step(self, X, U):
            return 3.0 * np.asarray(X) + 1.0

        def jacobian(self, X, U):
            return np.broadcast_to(3.0 * np.eye(2), (len(X), 2, 2)), np.zeros((len(X), 2, 1))

    _, Z, U, _ = noisy_log(200, 0.05, 0.01, seed=6)
    data = Dataset.from_arrays(Z, U, Ts=0.05, states=["p", "v"])
    smoothed = smooth_states(Wrong(), data, NoiseEstimate(np.full(2, 0.05), np.full(2, 1e-4)))
    np.testing.assert_array_equal(smoothed.arrays(["p", "v"])[0], Z)


def test_the_refit_rounds_stop_at_their_limit(monkeypatch):
    from sklearn.linear_model import LinearRegression

    import symid.mbrl._dynamics as forms

    _, Z, U, ids = noisy_log(500, 0.05, 0.005, seed=7, sequences=2)
    data = Dataset.from_arrays(Z, U, Ts=0.05, states=["p", "v"], sequence_ids=ids)
    first = forms.fit_dynamics("discrete", LinearRegression(), 0, data)
    calls = []
    fit = forms.fit_dynamics
    monkeypatch.setattr(forms, "fit_dynamics", lambda *a: calls.append(1) or fit(*a))
    forms.fit_denoised("discrete", LinearRegression(), 0, data, first)
    assert 1 <= len(calls) <= forms.DENOISE_ROUNDS
