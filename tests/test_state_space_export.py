"""A state-space model exported as Python or C source computes predict_step."""

import ctypes
import importlib.util
import itertools
import shutil
import subprocess

import numpy as np
import pytest
from sklearn.linear_model import LinearRegression

from symid.dynamics import StateSpaceModel, state_space_source
from symid.sr import SNGPRegressor
from symid.systems import MobileRobot, Pendulum

CC = shutil.which("cc") or shutil.which("gcc")
_BUILDS = itertools.count()


def tiny():
    return SNGPRegressor(population_size=60, n_epochs=2, epoch_length=100, random_state=0)


@pytest.fixture(scope="module")
def robot_data():
    return MobileRobot().collect("random", seed=3, n_sequences=2, n_steps=30)


def python_step(source, tmp_path):
    stem = f"exported_{next(_BUILDS)}"
    path = tmp_path / f"{stem}.py"
    path.write_text(source)
    spec = importlib.util.spec_from_file_location(stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.model_step


def c_step(source, tmp_path, n, m):
    stem = f"exported_{next(_BUILDS)}"
    src, lib = tmp_path / f"{stem}.c", tmp_path / f"lib{stem}.so"
    src.write_text(source)
    subprocess.run([CC, "-std=c99", "-Wall", "-Werror", "-Wno-unused-function", "-O1",
                    "-shared", "-fPIC", str(src), "-o", str(lib), "-lm"],
                   check=True, capture_output=True)
    fn = ctypes.CDLL(str(lib)).model_step
    fn.restype = None
    ptr = ctypes.POINTER(ctypes.c_double)
    fn.argtypes = [ptr, ptr, ptr]

    def step(X, U):
        out = np.empty((len(X), n))
        for k in range(len(X)):
            x, u = np.ascontiguousarray(X[k]), np.ascontiguousarray(U[k])
            o = np.empty(n)
            fn(x.ctypes.data_as(ptr), u.ctypes.data_as(ptr), o.ctypes.data_as(ptr))
            out[k] = o
        return out

    return step


def exported_steps(model, tmp_path):
    """The model's step from its Python source, and from its C source where a compiler is."""
    n, m = len(model.states_), len(model.inputs_)
    steps = {"python": python_step(model.to_source("python"), tmp_path)}
    if CC is not None:
        steps["c"] = c_step(model.to_source("c"), tmp_path, n, m)
    return steps


@pytest.mark.parametrize("target, integrator, substeps", [
    ("next", "euler", 1), ("delta", "euler", 1), ("derivative", "euler", 2),
    ("derivative", "rk4", 3)])
def test_the_exported_step_is_predict_step(robot_data, tmp_path, target, integrator,
                                           substeps):
    model = StateSpaceModel(tiny(), target=target, integrator=integrator,
                            substeps=substeps).fit(robot_data)
    n, m = len(model.states_), len(model.inputs_)
    rng = np.random.default_rng(0)
    X = np.concatenate(robot_data.arrays(model.states_))[:20] + rng.normal(0, 0.1, (20, n))
    U = rng.uniform(-1, 1, (20, m))
    for language, step in exported_steps(model, tmp_path).items():
        np.testing.assert_allclose(step(X, U), model.predict_step(X, U), rtol=1e-9,
                                   atol=1e-9, err_msg=language)


def test_angles_are_wrapped_as_predict_step_does(tmp_path):
    data = Pendulum().collect("random-5s", seed=0)
    model = StateSpaceModel(tiny(), target="derivative", integrator="rk4").fit(data)
    assert model.angles_
    X = np.array([[3.1, 8.0], [-3.1, -8.0], [0.5, 0.0]])
    U = np.full((3, 1), 2.0)
    for language, step in exported_steps(model, tmp_path).items():
        out = step(X, U)
        np.testing.assert_allclose(out, model.predict_step(X, U), rtol=1e-9, atol=1e-9,
                                   err_msg=language)
        assert np.all((out[:, 0] >= -np.pi) & (out[:, 0] < np.pi))


def test_models_that_are_not_symbolic_are_named(robot_data):
    model = StateSpaceModel(LinearRegression()).fit(robot_data)
    with pytest.raises(ValueError, match="is not modelled by a symbolic model"):
        state_space_source(model, "c")
    with pytest.raises(ValueError, match="language must be one of"):
        state_space_source(model, "rust")
