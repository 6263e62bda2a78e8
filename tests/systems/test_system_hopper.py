"""The hopper simulator: contact, purity, integration order, energy, hopping, protocol."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from symid import integrate
from symid.systems._base import describe_params
from symid.systems._hopper import (
    Hopper,
    HopperParams,
    advance,
    dynamics,
    find_apexes,
    in_contact,
    normal_force,
    spring_force,
    total_energy,
)
from symid.systems._registry import system_class

PARAMS = HopperParams()
UNDAMPED = HopperParams(b=0.0)
SUBSTEPS = Hopper.substeps


def _flight_states(n):
    """Foot 0.5-1 m up (in the air for 0.1 s), spring within 5 cm of its rest length."""
    unit = arrays(float, (n, 4), elements=st.floats(0, 1))
    return unit.map(lambda a: np.column_stack([
        0.5 + 0.5 * a[:, 1] + PARAMS.L0 + 0.1 * (a[:, 0] - 0.5), 0.5 + 0.5 * a[:, 1],
        4.0 * (a[:, 2] - 0.5), 4.0 * (a[:, 3] - 0.5)]))


def _inputs(n):
    return arrays(float, (n, 1), elements=st.floats(-300, 300))


def _drop(y2=0.1):
    return np.array([y2 + PARAMS.L0, y2, 0.0, 0.0])


# ------------------------------------------------------------------ dynamics
@settings(max_examples=40, deadline=None)
@given(_flight_states(6), _inputs(6))
def test_batch_equals_per_sample(X, U):
    batch = dynamics(X, U, PARAMS)
    single = np.array([dynamics(x, u, PARAMS) for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    grid = dynamics(X.reshape(2, 3, 4), U.reshape(2, 3, 1), PARAMS)
    np.testing.assert_allclose(grid.reshape(6, 4), batch, rtol=1e-12, atol=1e-12)


def test_step_on_a_batch_equals_per_sample_through_contact():
    # mixed modes: flying, landing inside the step, standing, lifting off
    X = np.array([_drop(0.5), _drop(0.001), [0.28, 0.0, 0.0, 0.0], [0.32, 0.0, 1.5, 0.0]])
    U = np.array([[0.0], [200.0], [-300.0], [100.0]])
    batch = advance(X, U, PARAMS, SUBSTEPS)
    single = np.array([advance(x, u, PARAMS, SUBSTEPS) for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(batch, single, rtol=1e-12, atol=1e-12)
    assert batch[1, 1] == 0.0 and batch[1, 3] == 0.0             # landed and stopped
    assert batch[3, 1] > 0.0                                     # pulled off the ground


def test_dynamics_and_step_are_pure():
    X = np.array([_drop(0.2), [0.25, 0.0, -0.5, 0.0]])
    U = np.array([[50.0], [-100.0]])
    X0, U0 = X.copy(), U.copy()
    first, stepped = dynamics(X, U, PARAMS), Hopper().step(X, U)
    assert np.array_equal(first, dynamics(X, U, PARAMS))
    assert np.array_equal(stepped, Hopper().step(X, U))
    assert np.array_equal(X, X0) and np.array_equal(U, U0)


def test_spring_pushes_the_masses_apart():
    compressed = np.array([0.35, 0.1, 0.0, 0.0])                  # 5 cm shorter than L0
    force = spring_force(compressed, [0.0], PARAMS)
    assert force == pytest.approx(PARAMS.kappa_nominal * 0.05)
    a1, a2 = dynamics(compressed, [0.0], PARAMS)[2:]
    assert a1 == pytest.approx(-PARAMS.g + force / PARAMS.m1)      # body pushed up
    assert a2 == pytest.approx(-PARAMS.g - force / PARAMS.m2)      # foot pushed down
    stiffer = spring_force(compressed, [300.0], PARAMS)
    assert stiffer == pytest.approx(1.5 * force)                  # kappa = kappa' + u


def test_constants_documented_and_registered():
    assert system_class("hopper") is Hopper
    assert all(unit and source for _, _, unit, source in describe_params(PARAMS))
    low, high = Hopper.input_bounds[0]
    assert PARAMS.kappa_nominal + low > 0                          # spring constant stays > 0


def test_rk4_converges_at_fourth_order_in_flight():
    x = np.array([[0.8, 0.6, 0.3, -0.5], [0.45, 0.2, 1.0, 2.0]])   # foot bouncing on the spring
    u = np.array([[100.0], [-250.0]])
    ref = advance(x, u, PARAMS, 2048)
    assert np.all(ref[:, 1] > 0.1)                                 # no contact on the way
    errors = [np.abs(advance(x, u, PARAMS, n) - ref).max() for n in (16, 32, 64)]
    orders = np.log2(np.array(errors[:-1]) / errors[1:])
    assert np.all((orders > 3.6) & (orders < 4.4)), orders


# ------------------------------------------------------------------ physics
def test_free_fall_follows_the_parabola_then_lands_inelastically():
    hopper = Hopper(UNDAMPED)
    y2 = 0.1
    X = hopper.simulate(_drop(y2), np.zeros((30, 1)))
    t = np.arange(31) * PARAMS.Ts
    landing = np.sqrt(2 * y2 / PARAMS.g)
    falling = t < landing
    np.testing.assert_allclose(X[falling, 0], _drop(y2)[0] - 0.5 * PARAMS.g * t[falling] ** 2,
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(X[falling, 2], -PARAMS.g * t[falling], rtol=0, atol=1e-12)
    # then the body rides the spring on a standing foot: an offset harmonic oscillation
    w = np.sqrt(PARAMS.kappa_nominal / PARAMS.m1)
    tau = t - landing
    sag = PARAMS.m1 * PARAMS.g / PARAMS.kappa_nominal
    squeeze = sag * (1 - np.cos(w * tau)) + PARAMS.g * landing / w * np.sin(w * tau)
    standing = ~falling & (w * tau < 0.9 * np.pi)
    assert standing.sum() >= 5 and np.all(X[standing, 1] == 0) and np.all(X[standing, 3] == 0)
    np.testing.assert_allclose(X[standing, 0], PARAMS.L0 - squeeze[standing], atol=1e-8)


def test_momentum_in_flight_follows_gravity():
    x = np.array([0.8, 0.6, 0.3, -0.5])
    X = Hopper(UNDAMPED).simulate(x, np.full((10, 1), 150.0))
    assert np.all(X[:, 1] > 0)
    momentum = PARAMS.m1 * X[:, 2] + PARAMS.m2 * X[:, 3]
    expected = momentum[0] - (PARAMS.m1 + PARAMS.m2) * PARAMS.g * np.arange(11) * PARAMS.Ts
    np.testing.assert_allclose(momentum, expected, atol=1e-10)


@settings(max_examples=25, deadline=None)
@given(_flight_states(1), _inputs(1))
def test_energy_is_conserved_in_flight_without_damping(x, u):
    X = Hopper(UNDAMPED).simulate(x[0], np.tile(u, (5, 1)))
    assert np.all(X[:, 1] > 0.05)                                  # in flight all along
    energy = total_energy(X, u, UNDAMPED)
    assert np.abs(energy - energy[0]).max() < 1e-6 * energy[0]


class _EverySubstep(Hopper):
    """The hopper sampled at every substep (the same arithmetic, ``Ts`` of 1 ms)."""

    substeps = 1


@settings(max_examples=15, deadline=None)
@given(st.floats(0.05, 0.3), st.floats(-300, 300))
def test_energy_only_lost_at_landings_without_damping(y2, u):
    fine = _EverySubstep(UNDAMPED, Ts=UNDAMPED.Ts / SUBSTEPS)
    X = fine.simulate(_drop(y2), np.full((1000, 1), u))          # 1 s
    energy = total_energy(X, [u], UNDAMPED)
    change = np.diff(energy) / energy[0]
    assert change.max() < 1e-9                                     # never gains
    # a landing: the free flight of the substep would end below the ground (the foot
    # may be pulled up again at once when it lands while the spring is stretched)
    def flight(s, v):
        return dynamics(s, v, UNDAMPED, contact=False)

    free = integrate.rk4(flight, X[:-1], np.array([u]), fine.Ts)
    landing = (X[:-1, 1] > 0) & (free[:, 1] < 0)
    assert landing.sum() >= 2                                      # it does bounce
    assert np.all(np.abs(change[~landing]) < 1e-9)                 # and only loses there
    assert np.all(change[landing] < 0)


def test_damping_slows_the_foot():
    x = np.array([0.8, 0.6, 0.0, -2.0])
    a2 = dynamics(x, [0.0], PARAMS)[3] - dynamics(x, [0.0], UNDAMPED)[3]
    assert a2 == pytest.approx(PARAMS.b / PARAMS.m2 * 2.0)


def test_standing_still_is_an_equilibrium():
    sag = PARAMS.m1 * PARAMS.g / PARAMS.kappa_nominal
    x = np.array([PARAMS.L0 - sag, 0.0, 0.0, 0.0])
    assert normal_force(x, [0.0], PARAMS) == pytest.approx((PARAMS.m1 + PARAMS.m2) * PARAMS.g)
    np.testing.assert_allclose(dynamics(x, [0.0], PARAMS), 0.0, atol=1e-12)
    X = Hopper().simulate(x, np.zeros((50, 1)))
    np.testing.assert_allclose(X, np.tile(x, (51, 1)), atol=1e-12)


def test_foot_lifts_off_only_when_the_spring_pulls_harder_than_gravity():
    pull = PARAMS.m2 * PARAMS.g / PARAMS.kappa_nominal            # stretch that lifts the foot
    held = np.array([PARAMS.L0 + 0.9 * pull, 0.0, 0.0, 0.0])
    freed = np.array([PARAMS.L0 + 1.1 * pull, 0.0, 0.0, 0.0])
    assert normal_force(held, [0.0], PARAMS) > 0 > normal_force(freed, [0.0], PARAMS)
    assert in_contact(held, [0.0], PARAMS) and not in_contact(freed, [0.0], PARAMS)
    assert dynamics(freed, [0.0], PARAMS)[3] > 0.0
    assert Hopper().step(held, [0.0])[1] == 0.0
    one_substep = dataclasses.replace(PARAMS, Ts=PARAMS.Ts / SUBSTEPS)
    assert advance(held, [0.0], one_substep, 1)[1] == 0.0
    assert advance(freed, [0.0], one_substep, 1)[1] > 0.0         # (and soon lands again)


@settings(max_examples=15, deadline=None)
@given(st.floats(0.0, 0.3), arrays(float, (100, 1), elements=st.floats(-300, 300)))
def test_foot_never_below_ground(y2, U):
    X = Hopper().simulate(_drop(y2), U)
    assert X[:, 1].min() >= 0.0
    assert np.all(X[:, 0] - X[:, 1] > 0.2 * PARAMS.L0)              # spring never collapses


# ------------------------------------------------------------------ protocol
@pytest.fixture(scope="module")
def logs():
    hopper = Hopper()
    return [hopper.collect(seed=s) for s in range(3)]


def test_keeps_hopping_under_the_random_protocol(logs):
    hopper = Hopper()
    for data in logs:
        h = data.frame["h"].to_numpy()
        apexes = hopper.apexes(h)
        assert len(apexes) >= 10                                   # 10 s of data
        assert np.sum(apexes > len(h) // 2) >= 4                   # still at it at the end
        assert h.min() > 0.2 * PARAMS.L0 and h.max() < Hopper.state_bounds[0][1]


def test_random_protocol_records_only_the_body_height(logs):
    data = logs[0]
    assert data.outputs == ("h",) and data.states == () and data.inputs == ("u",)
    assert data.n_samples == 501 and data.Ts == PARAMS.Ts
    low, high = Hopper.input_bounds[0]
    assert data.frame["u"].between(low, high).all()
    assert len(data.frame["u"].unique()) == 100                     # 500 steps, held 5
    lagged = data.lagged(ny=2, nu=2)
    assert lagged is not None


def test_protocol_is_seeded(logs):
    hopper = Hopper()
    again = hopper.collect(seed=0)
    assert logs[0].frame.equals(again.frame)
    assert not logs[0].frame.equals(logs[1].frame)


def test_protocol_options_and_noise():
    hopper = Hopper()
    clean = hopper.collect(seed=7, duration=2.0, n_sequences=2)
    assert clean.n_samples == 2 * 101 and clean.sequence_ids == [0, 1]
    noisy = hopper.collect(seed=7, duration=2.0, n_sequences=2, noise_std=0.001)
    assert np.array_equal(clean.frame["u"], noisy.frame["u"])
    error = noisy.frame["h"] - clean.frame["h"]
    assert 0.0007 < error.std() < 0.0013
    with pytest.raises(ValueError, match="noise_std"):
        hopper.collect(seed=0, noise_std=-1.0)
    with pytest.raises(ValueError, match="duration"):
        hopper.collect(seed=0, duration=0.0)


def test_the_simulated_states_pass_through_outputs():
    hopper = Hopper()
    X = hopper.simulate(_drop(), np.zeros((10, 1)))
    assert np.array_equal(hopper.outputs(X), X[:, :1])


def test_find_apexes():
    h = np.array([0.30, 0.32, 0.35, 0.33, 0.29, 0.28, 0.31, 0.36, 0.37, 0.31, 0.30, 0.32])
    assert find_apexes(h, 0.305).tolist() == [2, 8, 11]
    assert find_apexes(h, 0.5).tolist() == []
    threshold = Hopper().liftoff_height()
    assert PARAMS.L0 < threshold < PARAMS.L0 + 0.01
