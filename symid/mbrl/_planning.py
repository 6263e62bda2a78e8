"""The planner of a learned env model, chosen from the state dimension, and its env policy.

``"value-iteration"`` solves the Bellman equation on a state grid once, then acts greedily
(cheap per step; the grid grows as ``points ** n_states``).  ``"mppi"`` plans at every
step by sampling action sequences on the model (:class:`~symid.control.MPPI`, or
:class:`~symid.control.DiscreteMPPI` for a finite action set); it needs no grid.
``"ilqr"`` refines a plan by iterative LQR on the model's exact Jacobians at every step
(:class:`~symid.control.ILQR`; Box actions and smooth rewards only: it ignores termination).
``"auto"`` takes a registered task's planner (:attr:`~symid.control.EnvTask.planner`), else
value iteration up to :data:`VI_MAX_STATES` states and MPPI beyond.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.control import (
    ILQR,
    MPPI,
    DiscreteMPPI,
    EnvActions,
    GreedyPolicy,
    Grid,
    ModelObserver,
    ObservationAdapter,
    value_iteration,
)
from symid.dynamics import Dataset

PLANNERS = ("auto", "value-iteration", "mppi", "ilqr")

OBSERVERS = ("none", "ekf")
"""What the planner acts on: ``"none"``, the observed state; ``"ekf"``, the estimate of a
:class:`~symid.control.ModelObserver` on the learned models, its noise levels estimated from
the log by :func:`~symid.control.noise_from_residuals` (and the models refitted on the
smoothed log when it is noisy, :func:`symid.mbrl.fit_denoised`)."""

VI_MAX_STATES = 2
"""``"auto"`` plans by value iteration up to this many states: a 41-point grid has 1,681
points in 2-D and 68,921 in 3-D (a table of 6 million entries with 11 actions)."""

MAX_TABLE_ENTRIES = 8_000_000
"""Largest ``grid points x actions x 2^d`` (index, weight) table value iteration may build
(about 130 MB); beyond it the state or action set is too large for a grid."""

MARGIN = 0.1
"""A grid dimension spanned by the data is widened by this fraction of its range per side."""


@dataclass(frozen=True)
class PlannerSettings:
    """How the policy is computed on the learned models.

    Attributes
    ----------
    kind : str, default="auto"
        One of :data:`PLANNERS`.
    grid_points : int or sequence of int, default=41
        Value iteration: grid points per state dimension.
    n_actions : int, default=11
        Value iteration: evenly spaced values per Box action dimension.
    gamma : float, default=0.98
        Value iteration's discount.
    horizon : int, optional
        MPPI: steps each candidate sequence looks ahead; default the registered task's,
        else :data:`HORIZON_SECONDS` of the env (between :data:`MIN_HORIZON` and
        :data:`MAX_HORIZON` steps).
    n_samples : int, default=256
        MPPI: candidate sequences per step.
    """

    kind: str = "auto"
    grid_points: object = 41
    n_actions: int = 11
    gamma: float = 0.98
    horizon: int | None = None
    n_samples: int = 256

    def resolved(self, n_states: int, preferred: str | None = None) -> str:
        """The planner ``"auto"`` stands for with ``n_states`` states: ``preferred`` (a
        registered task's) if given, else value iteration up to :data:`VI_MAX_STATES`
        states and MPPI beyond."""
        if self.kind not in PLANNERS:
            raise ValueError(f"planner must be one of {list(PLANNERS)}, got {self.kind!r}")
        if self.kind != "auto":
            return self.kind
        if preferred is not None:
            return preferred
        return "value-iteration" if n_states <= VI_MAX_STATES else "mppi"


HORIZON_SECONDS = 1.5
"""Default MPPI look-ahead of an unregistered env, in seconds of its sampling period."""

MIN_HORIZON, MAX_HORIZON = 10, 100


def default_horizon(Ts: float) -> int:
    """Steps in :data:`HORIZON_SECONDS` at sampling period ``Ts``, within the limits."""
    return int(np.clip(round(HORIZON_SECONDS / Ts), MIN_HORIZON, MAX_HORIZON))


def state_grid(adapter: ObservationAdapter, data: Dataset, n_points) -> Grid:
    """A grid over the adapter's bounds; a dimension without bounds spans the data.

    A periodic dimension without bounds spans ``[-pi, pi)``; any other spans the
    data's range widened by :data:`MARGIN` of it on each side.
    """
    X = np.concatenate(data.arrays(list(data.states)))
    bounds = []
    for j, (given, wrap) in enumerate(zip(adapter.bounds, adapter.periodic, strict=True)):
        if given is not None:
            bounds.append(tuple(float(b) for b in given))
        elif wrap:
            bounds.append((-np.pi, np.pi))
        else:
            lo, hi = float(X[:, j].min()), float(X[:, j].max())
            pad = MARGIN * (hi - lo) if hi > lo else max(1.0, abs(lo))
            bounds.append((lo - pad, hi + pad))
    return Grid(bounds, n_points, periodic=adapter.periodic, names=adapter.state_names)


def check_table_size(shape, n_actions: int) -> None:
    """Refuse a value-iteration table larger than :data:`MAX_TABLE_ENTRIES`, before the
    grid is built (a 41-point grid in 5-D alone would take 4 GB).

    Parameters
    ----------
    shape : sequence of int
        Grid points per state dimension.
    n_actions : int
    """
    shape = [int(k) for k in shape]
    entries = float(np.prod(shape, dtype=float)) * n_actions * 2 ** len(shape)
    if entries > MAX_TABLE_ENTRIES:
        shown = " x ".join(str(k) for k in shape)
        raise ValueError(f"value iteration on a {shown} grid ({len(shape)} state dimensions) "
                         f"with {n_actions} actions needs {entries:.3g} table entries, "
                         f"more than {MAX_TABLE_ENTRIES:.0e}: use fewer grid points or "
                         "actions, an observation adapter with fewer states, or the "
                         "planner 'mppi'")


def grid_shape(n_points, n_states: int) -> list[int]:
    """Grid points per dimension: ``n_points`` for each, or one entry per state."""
    if np.ndim(n_points) == 0:
        return [int(n_points)] * n_states
    shape = [int(k) for k in n_points]
    if len(shape) != n_states:
        raise ValueError(f"grid_points has {len(shape)} entries for {n_states} states")
    return shape


def build_planner(kind: str, settings: PlannerSettings, transition, objective, terminal,
                  actions: EnvActions, grid, horizon: int, seed: int):
    """The state policy of planner ``kind`` and, for value iteration, its result.

    Returns
    -------
    policy : callable
        ``policy(X) -> U`` on rows of states; MPPI plans for one state per call.
    value_iteration : ValueIterationResult or None

    ``grid`` is a callable that builds the value-iteration grid (called only for it).
    """
    if kind == "value-iteration":
        A = actions.grid(settings.n_actions)
        grid = grid()                       # built only now: the table size was checked
        result = value_iteration(transition, objective, grid, A, settings.gamma,
                                 terminal=terminal)
        return GreedyPolicy(result, transition, objective, terminal=terminal), result
    if kind == "ilqr":
        if actions.discrete:
            raise ValueError("the planner 'ilqr' needs a Box action space (gradients in the "
                             "actions); use 'mppi' for a Discrete one")
        return ILQR(transition, objective, actions.bounds, horizon=horizon,
                    random_state=seed), None
    if actions.discrete:
        return DiscreteMPPI(transition, objective, actions.values, horizon,
                            settings.n_samples, terminal=terminal, random_state=seed), None
    return MPPI(transition, objective, actions.bounds, horizon, settings.n_samples,
                terminal=terminal, random_state=seed), None


def check_observer(observer: str) -> str:
    """``observer`` if it is one of :data:`OBSERVERS`, else a ValueError naming them."""
    if observer not in OBSERVERS:
        raise ValueError(f"observer must be one of {list(OBSERVERS)}, got {observer!r}")
    return observer


def build_observer(observer: str, model, noise):
    """The observer ``observer`` names on ``model`` with the noise levels ``noise`` (a
    :class:`~symid.control.NoiseEstimate`; ``None`` for ``"none"``)."""
    if check_observer(observer) == "none":
        return None
    return ModelObserver(model.predict_step, noise.measurement_std, noise.process_std)


class EnvPolicy:
    """A state policy applied to raw observations of an env.

    ``policy(obs)`` gives one action as ``env.step`` takes it for one observation of shape
    ``observation_shape``; observations stacked as ``(B, *observation_shape)`` give model
    actions of shape ``(B, n_inputs)``.  ``reset()`` starts a new episode (a planner
    forgets its plan).

    Parameters
    ----------
    planner : callable
        ``planner(X) -> U`` on rows of states (a :class:`~symid.control.GreedyPolicy`,
        :class:`~symid.control.MPPI`, ...).
    adapter : ObservationAdapter
        Maps an observation to the planner's state.
    actions : EnvActions
        The env's actions (maps a model action to an env action).
    observation_shape : tuple of int
    observer : callable, optional
        ``observer(state, previous_action) -> estimate`` with ``reset()`` (a
        :class:`~symid.control.ModelObserver`): the planner acts on its estimate of the
        state instead of the observed one.  Stacked observations bypass it (each row is
        planned for as it is).
    """

    def __init__(self, planner, adapter: ObservationAdapter, actions: EnvActions,
                 observation_shape, observer=None):
        self.planner = planner
        self.adapter = adapter
        self.actions = actions
        self.observation_shape = tuple(observation_shape)
        self.observer = observer
        self._applied: np.ndarray | None = None

    def reset(self) -> None:
        for part in (self.planner, self.observer):
            reset = getattr(part, "reset", None)
            if reset is not None:
                reset()
        self._applied = None

    def state(self, obs) -> np.ndarray:
        """The state the planner acts on for one observation: the adapter's, filtered by
        the observer if there is one."""
        state = self.adapter(np.asarray(obs, dtype=float).reshape(-1))
        if self.observer is not None:
            state = np.asarray(self.observer(state, self._applied), dtype=float)
        return state

    def applied(self, action) -> None:
        """Tell the observer the model action actually applied (the planner's, or one
        perturbed for exploration) since the last observation."""
        self._applied = np.asarray(action, dtype=float).reshape(-1).copy()

    def model_action(self, obs) -> np.ndarray:
        """The planner's action for one observation, shape ``(n_inputs,)`` (recorded as
        applied; :meth:`applied` overrides it)."""
        u = np.asarray(self.planner(self.state(obs)[None, :]), dtype=float).reshape(-1)
        self.applied(u)
        return u

    def __call__(self, obs):
        obs = np.asarray(obs, dtype=float)
        if obs.shape == self.observation_shape:
            return self.actions.to_env(self.model_action(obs))
        rows = obs.reshape(len(obs), -1)
        if isinstance(self.planner, GreedyPolicy):
            return self.planner(self.adapter(rows))
        return np.stack([self.model_action(o) for o in rows])
