"""symid.estimation: learned dynamics with Jacobians, trajectory prediction, the EKF."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from symid.data import Normalizer
from symid.estimation import (
    RIGID_BODY_STATE,
    CompiledDynamics,
    ExtendedKalmanFilter,
    JacobianUnavailable,
    RigidBodyDynamics,
    SecondOrderDynamics,
    predict_trajectory,
)
from symid.expr import LinearModel
from symid.testing import numeric_jacobian

G = 9.81
V = list(RIGID_BODY_STATE)


class Symbolic:
    """A fitted multi-output symbolic model (what MultiOutputSR exposes)."""

    def __init__(self, models):
        self.models_ = models

    def predict(self, Z):
        return np.column_stack([m.predict(Z) for m in self.models_])

    def jacobian(self, Z):
        return np.stack([m.gradient(Z) for m in self.models_], axis=1)


def ballistic(drag=0.0):
    """Gravity, quadratic drag ``-k |v| v`` and, with drag, the free rigid body's rates."""
    speed = "sqrt(gvx*gvx + gvy*gvy + gvz*gvz)"
    trans = [LinearModel(-G if ax == "z" else 0.0, [-drag] if drag else [],
                         [f"{speed} * gv{ax}"] if drag else [], V) for ax in "xyz"]
    # torque-free Euler equations of inertias (1, 2, 3): bounded, energy-conserving rates
    rot = [LinearModel(0.0, [k * bool(drag)], [f"gw{b} * gw{c}"], V)
           for k, (b, c) in zip((-1.0, 1.0, -1.0 / 3.0), (("y", "z"), ("z", "x"), ("x", "y")),
                                strict=True)]
    return RigidBodyDynamics(Symbolic(trans + rot))


def throw_state(rng):
    q = rng.normal(size=4)
    return np.concatenate([rng.uniform(-1, 1, 3), q / np.linalg.norm(q),
                           rng.uniform(-3, 3, 3), rng.uniform(-8, 8, 3)])


def quat_mul(a, b):
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw])


def test_ballistic_flight_with_constant_spin_matches_the_closed_form():
    rng = np.random.default_rng(0)
    z0 = throw_state(rng)
    dt, n = 1 / 120, 120
    for compiled in (True, False):
        path = predict_trajectory(ballistic(), z0, n, dt, compiled=compiled)
        t = n * dt
        p = z0[:3] + z0[7:10] * t + 0.5 * np.array([0, 0, -G]) * t ** 2
        w = z0[10:13]
        angle = np.linalg.norm(w) * t / 2
        q = quat_mul(z0[3:7], np.concatenate([[np.cos(angle)], np.sin(angle) * w /
                                              np.linalg.norm(w)]))
        np.testing.assert_allclose(path[-1, :3], p, atol=1e-9)
        np.testing.assert_allclose(path[-1, 3:7], q, atol=1e-6)      # RK4 on the rotation
        np.testing.assert_allclose(np.linalg.norm(path[:, 3:7], axis=1), 1.0, atol=1e-12)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_compiled_and_numpy_integration_agree(seed):
    dyn = ballistic(drag=0.05)
    z0 = throw_state(np.random.default_rng(seed))
    fast = predict_trajectory(dyn, z0, 60, 1 / 120, compiled=True)
    slow = predict_trajectory(dyn, z0, 60, 1 / 120, compiled=False)
    np.testing.assert_allclose(fast, slow, rtol=1e-11, atol=1e-11)
    both = predict_trajectory(dyn, np.stack([z0, z0]), 10, 1 / 120, compiled=False)
    assert both.shape == (2, 11, 13)


@settings(max_examples=15, deadline=None)
@given(st.integers(0, 10_000))
def test_rigid_body_jacobian_equals_finite_differences(seed):
    dyn = ballistic(drag=0.05)
    Z = np.stack([throw_state(np.random.default_rng(seed + k)) for k in range(3)])
    np.testing.assert_allclose(dyn.jacobian(Z), numeric_jacobian(dyn.derivative, Z),
                               rtol=1e-6, atol=1e-6)


@settings(max_examples=10, deadline=None)
@given(st.integers(0, 10_000))
def test_one_state_compiled_model_and_jacobian_equal_the_batch_ones(seed):
    dyn = ballistic(drag=0.05)
    z = throw_state(np.random.default_rng(seed))
    np.testing.assert_allclose(dyn.derivative(z), dyn.derivative(z[None])[0], rtol=1e-14,
                               atol=1e-14)
    np.testing.assert_allclose(dyn.jacobian(z), dyn.jacobian(z[None])[0], rtol=1e-13,
                               atol=1e-13)


def test_normalised_outputs_are_mapped_back_to_physical_units():
    dyn = ballistic(drag=0.05)
    Z = np.stack([throw_state(np.random.default_rng(k)) for k in range(40)])
    Y = dyn.accelerations(Z)
    norm = Normalizer().fit(Y)
    models = [LinearModel(0.0, [1.0], ["gvx"], V)]

    class Scaled:  # a regressor trained on normalised outputs
        def predict(self, Z):
            return norm.transform(dyn.accelerations(Z))

        def jacobian(self, Z):
            scale = norm._scale()[0]
            return dyn.acceleration_jacobian(Z) * scale[None, :, None]

    scaled = RigidBodyDynamics(Scaled(), output_normalizer=norm)
    np.testing.assert_allclose(scaled.accelerations(Z), Y, atol=1e-12)
    np.testing.assert_allclose(scaled.jacobian(Z), dyn.jacobian(Z), atol=1e-10)
    assert CompiledDynamics.from_dynamics(RigidBodyDynamics(Symbolic(models))) is None


def _measured_throw(rng, dyn, n, dt, pos_std, quat_std):
    truth = predict_trajectory(dyn, throw_state(rng), n - 1, dt)
    noisy = truth[:, :7].copy()
    noisy[:, :3] += pos_std * rng.standard_normal((n, 3))
    noisy[:, 3:7] += quat_std * rng.standard_normal((n, 4))
    noisy[:, 3:7] /= np.linalg.norm(noisy[:, 3:7], axis=1, keepdims=True)
    noisy[::7, 3:7] *= -1.0                     # the same rotations, other sign
    return truth, noisy


def test_ekf_tracks_a_noisy_throw_better_than_the_measurements():
    rng = np.random.default_rng(1)
    dyn, dt = ballistic(drag=0.05), 1 / 30
    truth, Z = _measured_throw(rng, dyn, 45, dt, 0.003, 0.004)
    Z[20:23] = np.nan                                        # three dropped frames
    ekf = ExtendedKalmanFilter(dyn, process_noise=[0] * 7 + [1e-4] * 6,
                               measurement_noise=[0.003 ** 2] * 3 + [0.004 ** 2] * 4,
                               n_substeps=4)
    result = ekf.filter(Z, dt)
    assert result.skipped == 3 and result.states.shape == (45, 13)
    last = slice(-25, None)
    filtered = np.sqrt(np.mean((result.states[last, :3] - truth[last, :3]) ** 2))
    measured = np.sqrt(np.nanmean((Z[last, :3] - truth[last, :3]) ** 2))
    assert filtered < 0.6 * measured
    np.testing.assert_allclose(np.linalg.norm(result.states[:, 3:7], axis=1), 1.0, atol=1e-12)
    sign = np.sign(np.sum(result.states[:, 3:7] * truth[:, 3:7], axis=1))
    q_err = np.abs(result.states[last, 3:7] * sign[last, None] - truth[last, 3:7])
    assert np.max(q_err) < 0.01
    assert np.all(np.linalg.eigvalsh(result.covariances[-1]) > -1e-12)


def test_second_order_dynamics_and_its_jacobian():
    class Pendulum:  # theta_ddot = -sin(theta) - 0.1 omega
        def predict(self, Z):
            return (-np.sin(Z[:, 0]) - 0.1 * Z[:, 1])[:, None]

        def jacobian(self, Z):
            return np.stack([-np.cos(Z[:, 0]), np.full(len(Z), -0.1)], axis=1)[:, None, :]

    dyn = SecondOrderDynamics(Pendulum(), 1)
    Z = np.random.default_rng(0).uniform(-2, 2, (5, 2))
    np.testing.assert_allclose(dyn.jacobian(Z), numeric_jacobian(dyn.derivative, Z),
                               rtol=1e-6, atol=1e-8)
    path = predict_trajectory(dyn, [1.0, 0.0], 400, 0.01)
    energy = 0.5 * path[:, 1] ** 2 - np.cos(path[:, 0])
    assert np.all(np.diff(energy) <= 1e-9)                  # damped: never gains energy


def test_a_model_without_jacobian_gives_a_clear_error_in_the_ekf():
    class Opaque:
        def predict(self, Z):
            return np.zeros((len(Z), 6))

    dyn = RigidBodyDynamics(Opaque())
    assert predict_trajectory(dyn, throw_state(np.random.default_rng(0)), 3, 0.01).shape == (
        4, 13)
    with pytest.raises(JacobianUnavailable, match="Opaque has no analytic Jacobian"):
        ExtendedKalmanFilter(dyn, 1e-4, 1e-6)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"process_noise": [1.0, 2.0]}, "process_noise needs 13 variances, got 2"),
    ({"measurement_noise": -1.0}, "measurement_noise must be finite and positive"),
    ({"n_measured": 0}, "n_measured must be in 1..13"),
    ({"n_substeps": 0}, "n_substeps must be >= 1"),
])
def test_bad_filter_settings_are_named(kwargs, match):
    settings_ = {"process_noise": 1e-4, "measurement_noise": 1e-6, **kwargs}
    with pytest.raises(ValueError, match=match):
        ExtendedKalmanFilter(ballistic(), **settings_)


def test_bad_states_and_measurements_are_named():
    dyn = ballistic()
    with pytest.raises(ValueError, match="13 values per state"):
        predict_trajectory(dyn, np.zeros(12), 5, 0.01)
    with pytest.raises(ValueError, match="dt must be a positive number"):
        predict_trajectory(dyn, throw_state(np.random.default_rng(0)), 5, 0.0)
    ekf = ExtendedKalmanFilter(dyn, 1e-4, 1e-6)
    with pytest.raises(ValueError, match=r"shape \(n_frames, 7\)"):
        ekf.filter(np.zeros((10, 3)), 0.01)
    with pytest.raises(ValueError, match="first two measurements must be finite"):
        ekf.filter(np.full((10, 7), np.nan), 0.01)
    with pytest.raises(ValueError, match="n_coordinates must be >= 1"):
        SecondOrderDynamics(dyn.regressor, 0)
