"""Models as CasADi functions: values and derivatives are symid's, and an optimal-control
problem solved on a learned model drives the model where it was asked to go."""

import numpy as np
import pytest
from export_models import PROTECTED, SMOOTH

from symid.dynamics import StateSpaceModel
from symid.expr import casadi_expression
from symid.sr import SNGPRegressor
from symid.systems import MobileRobot, Pendulum

ca = pytest.importorskip("casadi")


def tiny():
    return SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100, random_state=0)


def test_values_are_the_models_the_protections_included():
    f = PROTECTED.to_casadi()
    X = np.random.default_rng(0).uniform(-2, 2, (30, 3))
    X[0] = [1.5, -4.0, 1.0]
    X[1] = [0.0, 9.0, -1.0]
    with np.errstate(all="ignore"):
        values = np.array([float(f(x)) for x in X])
        np.testing.assert_allclose(values, PROTECTED.predict(X), rtol=1e-9, atol=1e-9)


def test_gradients_are_symids_exact_ones():
    z = ca.SX.sym("z", 3)
    grad = ca.Function("g", [z], [ca.gradient(casadi_expression(SMOOTH, z), z)])
    X = np.random.default_rng(0).uniform(-2, 2, (30, 3))
    gradients = np.array([np.asarray(grad(x)).ravel() for x in X])
    np.testing.assert_allclose(gradients, SMOOTH.gradient(X), rtol=1e-9, atol=1e-9)


def test_a_wrong_input_size_is_named():
    with pytest.raises(ValueError, match="reads 3 variables"):
        casadi_expression(PROTECTED, ca.SX.sym("z", 2))


@pytest.fixture(scope="module")
def robot():
    data = MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)
    smooth = SNGPRegressor(functions="+,-,*,sin,cos", population_size=60, n_epochs=2,
                           epoch_length=100, random_state=0)
    return StateSpaceModel(smooth, target="derivative", integrator="rk4").fit(data)


def test_the_step_is_predict_step_with_its_jacobian(robot):
    step = robot.to_casadi()
    rng = np.random.default_rng(1)
    X, U = rng.uniform(-1, 1, (12, 3)), rng.uniform(-1, 1, (12, 2))
    out = np.array([np.asarray(step(x, u)).ravel() for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(out, robot.predict_step(X, U), rtol=1e-9, atol=1e-9)
    x, u = ca.SX.sym("x", 3), ca.SX.sym("u", 2)
    jac = ca.Function("j", [x, u], [ca.jacobian(step(x, u), x), ca.jacobian(step(x, u), u)])
    A, B = robot.jacobian(X, U)
    for k in range(len(X)):
        Ak, Bk = (np.asarray(v) for v in jac(X[k], U[k]))
        np.testing.assert_allclose(Ak, A[k], rtol=1e-6, atol=1e-6)
        np.testing.assert_allclose(Bk, B[k], rtol=1e-6, atol=1e-6)


def test_an_optimal_control_problem_is_solved_on_the_learned_model(robot):
    """Drive the learned robot model from the origin to (0.2, 0.1) in 20 steps with
    bounded inputs, IPOPT through CasADi's Opti; symid's own predict_step with the optimal
    inputs must arrive there too."""
    step = robot.to_casadi(wrap_angles=False)
    N, goal = 20, np.array([0.2, 0.1])
    opti = ca.Opti()
    X, U = opti.variable(3, N + 1), opti.variable(2, N)
    opti.subject_to(X[:, 0] == 0)
    for k in range(N):
        opti.subject_to(X[:, k + 1] == step(X[:, k], U[:, k]))
    opti.subject_to(opti.bounded(-1, ca.vec(U), 1))
    opti.minimize(ca.sumsqr(U) * 1e-3 + 1e3 * ca.sumsqr(X[:2, N] - goal))
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 300})
    solution = opti.solve()
    inputs = np.asarray(solution.value(U)).T
    x = np.zeros((1, 3))
    for u in inputs:
        x = robot.predict_step(x, u[None])
    np.testing.assert_allclose(x[0, :2], goal, atol=1e-3)


def test_angles_wrap_as_predict_step_does():
    data = Pendulum().collect("random-5s", seed=0)
    model = StateSpaceModel(tiny()).fit(data)
    step = model.to_casadi()
    X, U = np.array([[3.1, 8.0], [-3.1, -8.0]]), np.full((2, 1), 2.0)
    out = np.array([np.asarray(step(x, u)).ravel() for x, u in zip(X, U, strict=True)])
    np.testing.assert_allclose(out, model.predict_step(X, U), rtol=1e-9, atol=1e-9)
