"""Rollouts of a symbolic state-space model in compiled code, for sampling planners.

A planner rolls hundreds of candidate action sequences out on the model at every control
step.  Through :meth:`~symid.dynamics.StateSpaceModel.predict_step` each step of the
horizon is a Python call per state model; the node evaluation itself is a tenth of the
time.  Here the features of every state's model become one flat node program (shared
subtrees once, :func:`symid.expr.compile_trees`) and the whole horizon -- the program,
the linear combination, the integrator (next-state, delta or derivative targets; Euler or
RK4 with substeps) and the angle wrapping -- runs in one numba call, on the evaluator's
own kernel (:func:`symid.expr.kernels.run_program`, the same protected operators).

*Ours*: no maintained library compiles a symbolic regression model's rollouts; the
free-flight study compiles its trajectories in the same spirit
(:mod:`symid.estimation._compiled`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from symid.expr import LinearModel, compile_trees
from symid.expr.kernels import run_program

TARGETS = {"next": 0, "delta": 1, "derivative": 2}
METHODS = {"euler": 0, "rk4": 1}


@dataclass(frozen=True)
class CompiledModel:
    """A state-space model's one-step map as arrays for :func:`compiled_rollout`."""

    n_states: int
    n_inputs: int
    target: int
    method: int
    h: float
    substeps: int
    wrap: np.ndarray         # (n_states,) bool: wrapped to [-pi, pi)
    ops: np.ndarray
    arg0: np.ndarray
    arg1: np.ndarray
    constants: np.ndarray
    roots: np.ndarray        # node of each feature
    owner: np.ndarray        # state of each feature
    coef: np.ndarray         # its coefficient
    intercept: np.ndarray    # (n_states,)


def compile_model(model) -> CompiledModel | None:
    """The :class:`CompiledModel` of a fitted symbolic state-space model, or ``None``.

    ``None`` when the model is not a fitted :class:`~symid.dynamics.StateSpaceModel`
    whose every state is a symid :class:`~symid.expr.LinearModel` over named regressor
    columns (e.g. a scikit-learn regressor's model): the caller then rolls out through
    its ``predict_step``.
    """
    states = list(getattr(model, "states_", []) or [])
    inputs = list(getattr(model, "inputs_", []) or [])
    predictors = getattr(model, "predictors_", {})
    if not states or any(s not in predictors for s in states):
        return None
    trees, owner, coef, intercept = [], [], [], np.zeros(len(states))
    for i, s in enumerate(states):
        linear = predictors[s].model
        if not isinstance(linear, LinearModel) or tuple(linear.variables) != tuple(
                predictors[s].columns):
            return None
        intercept[i] = float(linear.intercept)
        for feature, c in zip(linear.features, np.asarray(linear.coefficients), strict=True):
            trees.append(feature)
            owner.append(i)
            coef.append(float(c))
    if trees:
        program = compile_trees(trees, states + inputs)
        arrays = (program.ops, program.arg0, program.arg1, program.constants, program.roots)
    else:
        arrays = (np.zeros(0, np.int64),) * 3 + (np.zeros(0), np.zeros(0, np.int64))
    angles = set(getattr(model, "angles_", ()) or ())
    substeps = int(getattr(model, "substeps", 1) or 1)
    ops, arg0, arg1, constants, roots = (np.ascontiguousarray(a) for a in arrays)
    return CompiledModel(
        len(states), len(inputs), TARGETS[model.target], METHODS.get(model.integrator, 0),
        float(model.Ts_) / substeps, substeps, np.array([s in angles for s in states]),
        ops, arg0, arg1, constants, roots,
        np.array(owner, dtype=np.int64), np.array(coef), intercept)


@njit(cache=True, nogil=True)
def _field(ops, arg0, arg1, constants, roots, owner, coef, intercept, Z, values, out):
    """The model's outputs at the rows of ``Z`` into ``out`` ``(N, n_states)``."""
    n_rows = Z.shape[0]
    if ops.shape[0] > 0:
        run_program(ops, arg0, arg1, constants, Z, values)
    for s in range(n_rows):
        for i in range(out.shape[1]):
            out[s, i] = intercept[i]
    for f in range(roots.shape[0]):
        c, o, r = coef[f], owner[f], roots[f]
        for s in range(n_rows):
            out[s, o] += c * values[r, s]


@njit(cache=True, nogil=True)
def _rollout(target, method, h, substeps, wrap, ops, arg0, arg1, constants, roots, owner,
             coef, intercept, U, X):
    """Fill ``X[k + 1]`` from ``X[k]`` and ``U[k]`` for every step ``k`` of the horizon."""
    horizon, n_rows, m = U.shape
    n = X.shape[2]
    Z = np.empty((n_rows, n + m))
    values = np.empty((max(ops.shape[0], 1), n_rows))
    k1 = np.empty((n_rows, n))
    k2 = np.empty((n_rows, n))
    k3 = np.empty((n_rows, n))
    k4 = np.empty((n_rows, n))
    z = np.empty((n_rows, n))
    for k in range(horizon):
        Z[:, n:] = U[k]
        if target != 2:
            Z[:, :n] = X[k]
            _field(ops, arg0, arg1, constants, roots, owner, coef, intercept, Z, values, k1)
            if target == 0:
                X[k + 1] = k1
            else:
                X[k + 1] = X[k] + k1
        else:
            z[:] = X[k]
            for _ in range(substeps):
                Z[:, :n] = z
                _field(ops, arg0, arg1, constants, roots, owner, coef, intercept, Z, values, k1)
                if method == 0:
                    z += h * k1
                    continue
                Z[:, :n] = z + 0.5 * h * k1
                _field(ops, arg0, arg1, constants, roots, owner, coef, intercept, Z, values, k2)
                Z[:, :n] = z + 0.5 * h * k2
                _field(ops, arg0, arg1, constants, roots, owner, coef, intercept, Z, values, k3)
                Z[:, :n] = z + h * k3
                _field(ops, arg0, arg1, constants, roots, owner, coef, intercept, Z, values, k4)
                z += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
            X[k + 1] = z
        for j in range(n):
            if wrap[j]:
                for s in range(n_rows):
                    X[k + 1, s, j] = (X[k + 1, s, j] + np.pi) % (2.0 * np.pi) - np.pi


def compiled_rollout(model: CompiledModel, x0, U) -> np.ndarray:
    """States along every candidate sequence.

    Parameters
    ----------
    model : CompiledModel
    x0 : array-like of shape (n_states,)
    U : ndarray of shape (horizon, N, n_inputs)

    Returns
    -------
    ndarray of shape (horizon + 1, N, n_states)
    """
    U = np.ascontiguousarray(U, dtype=float)
    horizon, n_rows, _ = U.shape
    X = np.empty((horizon + 1, n_rows, model.n_states))
    X[0] = np.asarray(x0, dtype=float).reshape(1, -1)
    _run(model, U, X)
    return X


def _run(model: CompiledModel, U: np.ndarray, X: np.ndarray) -> None:
    """Fill ``X[1:]`` from ``X[0]`` along ``U`` (``(horizon, N, m)``) with the kernel."""
    with np.errstate(all="ignore"):
        _rollout(model.target, model.method, model.h, model.substeps, model.wrap, model.ops,
                 model.arg0, model.arg1, model.constants, model.roots, model.owner, model.coef,
                 model.intercept, U, X)


def compiled_step(model: CompiledModel, X, U) -> np.ndarray:
    """One step of the model from every row of ``X`` ``(N, n_states)`` under ``U``
    ``(N, n_inputs)``: ``(N, n_states)`` (a closed-loop planner's forward pass)."""
    U = np.ascontiguousarray(np.asarray(U, dtype=float).reshape(1, len(X), -1))
    out = np.empty((2, len(X), model.n_states))
    out[0] = np.asarray(X, dtype=float)
    _run(model, U, out)
    return out[1]


def compiled_transition(transition, compiled: bool = True) -> CompiledModel | None:
    """The :class:`CompiledModel` behind ``transition`` when it is a symbolic state-space
    model's ``predict_step`` (and ``compiled``), else ``None`` (the planner then calls
    ``transition``)."""
    owner = getattr(transition, "__self__", None)
    if not compiled or owner is None or getattr(transition, "__name__", "") != "predict_step":
        return None
    return compile_model(owner)
