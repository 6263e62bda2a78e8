"""Models as JAX functions: values and derivatives are symid's (64-bit mode), jitted and
batched alike, and a rollout differentiated through the exported step is the learned
model's."""

import numpy as np
import pytest
from export_models import PROTECTED, SMOOTH
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from symid.dynamics import StateSpaceModel
from symid.expr import FUNCTIONS, Call, Const, LinearModel, Var
from symid.sr import SNGPRegressor
from symid.systems import MobileRobot, Pendulum

jax = pytest.importorskip("jax")
jnp = pytest.importorskip("jax.numpy")


@pytest.fixture(autouse=True)
def x64():
    with jax.enable_x64(True):
        yield


def points(n=30, seed=0):
    X = np.random.default_rng(seed).uniform(-2, 2, (n, 3))
    X[0] = [1.5, -4.0, 1.0]
    X[1] = [0.0, 9.0, -1.0]
    return X


def test_values_are_the_models_the_protections_included():
    f = PROTECTED.to_jax()
    X = points()
    with np.errstate(all="ignore"):
        expected = PROTECTED.predict(X)
    np.testing.assert_allclose(np.asarray(f(X)), expected, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(np.asarray(jax.jit(f)(X)), expected, rtol=1e-12, atol=1e-12)
    one = np.array([float(f(x)) for x in X])                  # one sample at a time
    np.testing.assert_allclose(one, expected, rtol=1e-12, atol=1e-12)


def test_gradients_are_symids_exact_ones():
    grad = jax.jit(jax.vmap(jax.grad(SMOOTH.to_jax())))
    X = points()
    np.testing.assert_allclose(np.asarray(grad(X)), SMOOTH.gradient(X), rtol=1e-10,
                               atol=1e-10)


def test_the_pole_never_reaches_a_gradient():
    # at b = 0 the protected division is the constant 1 and log(0) is 0: zero derivatives,
    # where a plain a / b or log would give NaN or infinity
    f = LinearModel(0.0, [1.0, 1.0], ["x / (y - y)", "log(x - x)"], ["x", "y", "z"],
                    target="v").to_jax()
    g = np.asarray(jax.grad(f)(jnp.array([0.7, -0.3, 0.2])))
    assert np.all(np.isfinite(g)) and np.allclose(g, 0.0)


def test_32_bit_mode_is_close():
    with jax.enable_x64(False):
        value = np.asarray(SMOOTH.to_jax()(points().astype(np.float32)))
    assert value.dtype == np.float32
    np.testing.assert_allclose(value, SMOOTH.predict(points()), rtol=1e-5, atol=1e-5)


def test_wrong_sizes_are_named():
    with pytest.raises(ValueError, match="reads 3 variables"):
        SMOOTH.to_jax()(np.zeros((4, 2)))


def _trees():
    leaves = st.one_of(st.sampled_from(["x", "y", "z"]).map(Var),
                       st.floats(-3, 3, allow_nan=False).map(Const))
    names = sorted(n for n in FUNCTIONS if n != "tan")      # tan: ulps grow near its poles

    def extend(children):
        binary = [n for n in names if FUNCTIONS[n].arity == 2]
        unary = [n for n in names if FUNCTIONS[n].arity == 1]
        return st.one_of(
            st.builds(lambda f, a, b: Call(f, (a, b)), st.sampled_from(binary), children,
                      children),
            st.builds(lambda f, a: Call(f, (a,)), st.sampled_from(unary), children))

    return st.recursive(leaves, extend, max_leaves=8)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_trees(), min_size=0, max_size=3), st.floats(-5, 5))
def test_any_model_computes_predict(features, intercept):
    model = LinearModel(intercept, [1.5, -0.5, 2.0][:len(features)], features, ["x", "y", "z"],
                        target="v")
    X = points(16, seed=1)
    X[2] = 0.0
    with np.errstate(all="ignore"):
        expected = model.predict(X)
    got = np.asarray(model.to_jax()(X))
    finite = np.isfinite(expected)
    assert np.array_equal(finite, np.isfinite(got))
    np.testing.assert_allclose(got[finite], expected[finite], rtol=1e-9, atol=1e-9)


def test_a_fitted_estimator_exports_its_model():
    X = points(40, seed=2)
    y = X[:, 0] + 0.5 * np.sin(X[:, 1])
    est = SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100,
                        random_state=0).fit(X, y)
    np.testing.assert_allclose(np.asarray(est.to_jax()(X)), est.predict(X), rtol=1e-12,
                               atol=1e-12)


# ---------------------------------------------------------------- state-space models
@pytest.fixture(scope="module")
def robot():
    data = MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)
    smooth = SNGPRegressor(functions="+,-,*,sin,cos", population_size=60, n_epochs=2,
                           epoch_length=100, random_state=0)
    return StateSpaceModel(smooth, target="derivative", integrator="rk4", substeps=2).fit(data)


def test_the_step_is_predict_step_with_its_jacobian(robot):
    step = robot.to_jax()
    rng = np.random.default_rng(1)
    X, U = rng.uniform(-1, 1, (12, 3)), rng.uniform(-1, 1, (12, 2))
    np.testing.assert_allclose(np.asarray(jax.jit(step)(X, U)), robot.predict_step(X, U),
                               rtol=1e-12, atol=1e-12)
    jac = jax.jit(jax.vmap(jax.jacfwd(step, argnums=(0, 1))))
    A, B = robot.jacobian(X, U)
    JA, JB = (np.asarray(v) for v in jac(X, U))
    np.testing.assert_allclose(JA, A, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(JB, B, rtol=1e-9, atol=1e-9)


def test_a_rollout_gradient_is_the_learned_models(robot):
    # d(final x position)/d(inputs) through 10 steps, by jax.grad of the exported step,
    # against central differences of symid's own predict_step
    step = robot.to_jax(wrap_angles=False)
    x0 = np.array([0.1, -0.2, 0.3])
    U = np.random.default_rng(4).uniform(-0.5, 0.5, (10, 2))

    def final_x(inputs):
        x = jnp.asarray(x0)
        for k in range(len(U)):
            x = step(x, inputs[k])
        return x[0]

    def final_x_symid(inputs):
        x = x0[None]
        for k in range(len(U)):
            x = robot.predict_step(x, inputs[k][None])
        return x[0, 0]

    g = np.asarray(jax.grad(final_x)(jnp.asarray(U)))
    h = 1e-6
    fd = np.zeros_like(U)
    for k, j in np.ndindex(*U.shape):
        up, down = U.copy(), U.copy()
        up[k, j] += h
        down[k, j] -= h
        fd[k, j] = (final_x_symid(up) - final_x_symid(down)) / (2 * h)
    np.testing.assert_allclose(g, fd, rtol=1e-5, atol=1e-7)


def test_angles_wrap_as_predict_step_does():
    data = Pendulum().collect("random-5s", seed=0)
    tiny = SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100, random_state=0)
    model = StateSpaceModel(tiny, target="derivative", integrator="rk4").fit(data)
    X = np.array([[3.1, 8.0], [-3.1, -8.0], [0.5, 0.0]])
    U = np.full((3, 1), 2.0)
    out = np.asarray(model.to_jax()(X, U))
    np.testing.assert_allclose(out, model.predict_step(X, U), rtol=1e-12, atol=1e-12)
    assert np.all((out[:, 0] >= -np.pi) & (out[:, 0] < np.pi))
    with pytest.raises(ValueError, match="2 states"):
        model.to_jax()(np.zeros(3), np.zeros(1))
