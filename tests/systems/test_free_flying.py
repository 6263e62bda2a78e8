"""The free-flying objects: physics invariants, kinematics, throw statistics, recording."""

import numpy as np
import pytest

from symid.systems import FreeFlyingObject, make
from symid.systems._free_flying_kinematics import euler_to_quat, quat_to_euler, rotation
from symid.systems._free_flying_params import PRESETS, throw_statistics
from symid.testing import check_system

OBJECTS = sorted(PRESETS)
NO_DRAG = dict(drag=0.0, face_drag=0.0, rotational_drag=(0.0, 0.0, 0.0))


def _state(p=(0, 0, 1), v=(1, 0, 3), angles=(0.3, -0.2, 0.5), w=(4.0, -6.0, 9.0)):
    return np.concatenate([p, v, euler_to_quat(np.array(angles)), w]).astype(float)


def _momentum_energy(system, X):
    R = rotation(X[..., 6:10])
    inertia, _ = system.inertia(R, X[..., 10:13])
    L = (R @ (inertia * X[..., 10:13])[..., None])[..., 0]
    p = system.params
    energy = (0.5 * p.mass * np.sum(X[..., 3:6] ** 2, axis=-1) + p.mass * p.gravity * X[..., 2]
              + 0.5 * np.sum(inertia * X[..., 10:13] ** 2, axis=-1))
    return L, energy


@pytest.mark.parametrize("obj", OBJECTS)
def test_every_object_passes_the_system_contract(obj):
    check_system(make("free-flying", object=obj))


@pytest.mark.parametrize("obj", OBJECTS)
def test_without_drag_angular_momentum_is_conserved(obj):
    system = make("free-flying", object=obj, **NO_DRAG)
    X = system.simulate_throws(_state(), 180)
    L, energy = _momentum_energy(system, X[0])
    assert np.allclose(L, L[0], rtol=0, atol=1e-7 * np.abs(L[0]).max())
    if not system.params.liquid_mass:  # the water's shift does work: energy is not kept
        assert np.allclose(energy, energy[0], rtol=1e-8)


def test_half_bottle_inertia_changes_with_tilt():
    system = make("free-flying", object="half-bottle")
    upright = rotation(euler_to_quat(np.zeros(3)))
    lying = rotation(euler_to_quat(np.array([np.pi / 2, 0, 0])))
    w = np.zeros(3)
    assert system.inertia(upright, w)[0][0] > 1.1 * system.inertia(lying, w)[0][0]


def test_ballistic_ball_matches_the_closed_form():
    system = make("free-flying", object="ball", drag=0.0)
    x0 = _state()
    X = system.simulate_throws(x0, 180)[0]
    t = np.arange(181)[:, None] * system.Ts
    expected = x0[:3] + x0[3:6] * t - 0.5 * np.array([0, 0, 9.81]) * t**2
    assert np.allclose(X[:, :3], expected, rtol=0, atol=1e-9)


def test_quadratic_drag_slows_the_ball_as_in_the_closed_form():
    system = make("free-flying", object="ball", gravity=0.0)
    X = system.simulate_throws(_state(v=(-5.0, 0, 0)), 120)[0]
    speed = np.linalg.norm(X[:, 3:6], axis=1)
    assert np.all(np.diff(speed) < 0)
    t = np.arange(121) * system.Ts
    c_over_m = system.params.drag / system.params.mass
    assert np.allclose(speed, 5.0 / (1 + c_over_m * 5.0 * t), rtol=1e-9)


def test_racket_drag_depends_on_the_face():
    system = make("free-flying", object="racket", gravity=0.0)
    R = rotation(euler_to_quat(np.zeros(3)))  # face normal along world x
    onto_face = system.acceleration(np.array([4.0, 0, 0]), R)
    along_handle = system.acceleration(np.array([0, 0, 4.0]), R)
    assert np.linalg.norm(onto_face) > 5 * np.linalg.norm(along_handle)


def test_quaternion_stays_unit_and_recordings_are_sign_continuous():
    system = make("free-flying", object="hammer")
    X, rec = system.record_throws(np.random.default_rng(3), n_throws=6, noise_std=1e-3)
    assert np.allclose(np.linalg.norm(X[..., 6:10], axis=-1), 1.0, atol=1e-12)
    q = rec[..., 3:7]
    assert np.all(np.sum(q[:, 1:] * q[:, :-1], axis=-1) > 0)
    assert np.all(q[:, 0, 0] >= 0)
    agree = np.abs(np.sum(q * X[..., 6:10], axis=-1))
    assert np.all(agree > 0.999)


def test_noise_free_recording_gives_the_true_grasp_pose():
    for obj in ("half-bottle", "racket"):
        system = make("free-flying", object=obj)
        X, rec = system.record_throws(np.random.default_rng(0), n_throws=3, noise_std=0.0)
        g, _, _ = system.grasp_kinematics(X)
        assert np.allclose(rec[..., :3], g, atol=1e-9)
        assert np.allclose(np.abs(np.sum(rec[..., 3:7] * X[..., 6:10], axis=-1)), 1.0)


def test_intermediate_axis_is_unstable():
    # racket: I_x > I_y > I_z; a spin about y flips, one about x stays (tennis-racket effect)
    system = make("free-flying", object="racket", gravity=0.0, **NO_DRAG)
    q0 = euler_to_quat(np.zeros(3))
    spins = np.array([[1e-3, 20.0, 1e-3], [20.0, 1e-3, 1e-3]])
    X0 = np.column_stack([np.zeros((2, 6)), np.tile(q0, (2, 1)), spins])
    X = system.simulate_throws(X0, 240)
    assert X[0, :, 11].min() < -10.0  # the intermediate-axis spin reverses
    assert X[1, :, 10].min() > 19.0  # the major-axis spin stays


@pytest.mark.parametrize("obj", ["hammer", "half-bottle", "racket"])
def test_grasp_kinematics_equal_finite_differences(obj):
    system = make("free-flying", object=obj, Ts=1e-4)
    X = system.simulate_throws(_state(), 50)[0]
    pos, vel, acc = system.grasp_kinematics(X)
    h = system.Ts
    assert np.allclose((pos[2:] - pos[:-2]) / (2 * h), vel[1:-1], rtol=0, atol=1e-5)
    assert np.allclose((vel[2:] - vel[:-2]) / (2 * h), acc[1:-1], rtol=0, atol=1e-3)


@pytest.mark.parametrize("obj", OBJECTS)
def test_throw_statistics_match_the_tables(obj):
    system = make("free-flying", object=obj)
    n = 20000
    draws = system.throw_values(n, np.random.default_rng(7))
    mean, std, width = throw_statistics(obj)
    reachable = np.minimum(std, width / np.sqrt(12))  # uniform when the table's std is larger
    assert np.all(np.abs(draws.mean(axis=0) - mean) < 5 * reachable / np.sqrt(n))
    assert np.allclose(draws.std(axis=0), reachable, rtol=0.05)
    assert np.all(np.abs(draws - mean) <= width / 2 + 1e-12)
    X0 = system.initial_states(50, np.random.default_rng(7))
    pos, vel, _ = system.grasp_kinematics(X0)
    first = draws[:50]
    assert np.allclose(pos, first[:, :3]) and np.allclose(vel, first[:, 3:6])
    assert np.allclose(X0[:, 10:13], first[:, 9:12])
    assert np.allclose(rotation(euler_to_quat(quat_to_euler(X0[:, 6:10]))),
                       rotation(euler_to_quat(first[:, 6:9])), atol=1e-9)


def test_throws_protocol_shape_and_seeding():
    system = make("free-flying", object="bottle")
    data = system.collect("throws", seed=5)
    assert data.Ts == pytest.approx(1 / 120)
    assert data.frame["sequence"].nunique() == 20 and len(data.frame) == 20 * 181
    assert data.inputs == () and data.states[0] == "gx" and data.outputs[0] == "m1x"
    assert data.frame.equals(system.collect("throws", seed=5).frame)
    assert not data.frame.equals(system.collect("throws", seed=6).frame)


def test_dropout_leaves_nan_frames_in_the_raw_recording():
    system = make("free-flying", object="racket")
    _, rec = system.record_throws(np.random.default_rng(1), n_throws=4, dropout=0.1)
    lost = np.isnan(rec).any(axis=-1)
    assert 0 < lost.mean() < 0.5
    assert np.array_equal(np.isnan(rec).all(axis=-1), lost)  # whole frames are lost
    with pytest.warns(UserWarning, match="dropped"):
        data = system.collect("throws", seed=1, n_throws=4, dropout=0.1)
    assert np.isfinite(data.frame[list(data.states + data.outputs)].to_numpy()).all()
    assert data.frame["sequence"].nunique() > 4  # throws split at the gaps


@pytest.mark.parametrize("kwargs, word", [
    (dict(mass=-1.0), "mass"), (dict(inertia=(1.0, 1.0, 3.0)), "inertia"),
    (dict(drag=-0.1), "drag"), (dict(markers=((0, 0, 0), (1, 0, 0), (2, 0, 0))), "markers"),
    (dict(liquid_mass=1.0), "liquid_mass"), (dict(object="frisbee"), "object"),
    (dict(wings=2), "wings"), (dict(Ts=0.0), "Ts"),
])
def test_bad_parameters_are_named(kwargs, word):
    with pytest.raises(ValueError, match=word):
        make("free-flying", **kwargs)


@pytest.mark.parametrize("option, value", [("dropout", 1.0), ("noise_std", -1.0),
                                           ("n_throws", 0), ("duration", 0.0)])
def test_bad_protocol_options_are_named(option, value):
    with pytest.raises(ValueError, match=option):
        make("free-flying").collect("throws", seed=0, **{option: value})


def test_repr_and_class():
    system = FreeFlyingObject("hammer")
    assert "hammer" in repr(system) and system.n_inputs == 0
    q, angles = system.grasp_orientation(_state(angles=(0.3, -0.2, 0.5)))
    assert np.allclose(angles, [0.3, -0.2, 0.5]) and np.isclose(np.linalg.norm(q), 1.0)
    X = system.simulate(_state(), np.zeros((5, 0)))
    assert X.shape == (6, 13) and np.array_equal(X, system.simulate_throws(_state(), 5)[0])


def test_sign_continuity_skips_gaps_and_undoes_flips():
    from symid.systems._free_flying_kinematics import continuous_sign

    t = np.linspace(0, 3, 60)
    q = euler_to_quat(np.column_stack([4 * t, 0.5 * t, -2 * t]))[None]
    flipped = q * np.where(np.random.default_rng(0).random(60) < 0.5, -1.0, 1.0)[None, :, None]
    flipped[0, 20:23] = np.nan
    out = continuous_sign(flipped)
    assert np.all(np.isnan(out[0, 20:23]))
    valid = out[0][np.isfinite(out[0, :, 0])]
    assert np.all(np.sum(valid[1:] * valid[:-1], axis=-1) > 0) and valid[0, 0] >= 0
