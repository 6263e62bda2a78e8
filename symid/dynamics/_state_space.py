"""``StateSpaceModel``: one regressor per state, assembled into ``x_{k+1} = f(x_k, u_k)``."""

from __future__ import annotations

import numpy as np

from symid import integrate
from symid._utils._threads import single_blas
from symid.dynamics import _jacobian
from symid.dynamics._angle_encoding import add_encoded, check_symbolic, encoding_names
from symid.dynamics._base import DynamicModelBase, check_dataset
from symid.dynamics._export import state_space_casadi, state_space_jax, state_space_source
from symid.dynamics._fitting import fit_model
from symid.dynamics._holdout import DEFAULT_FRACTION
from symid.dynamics._refine import DEFAULT_HORIZON
from symid.dynamics._selection import DEFAULT_TOLERANCE, Selection
from symid.dynamics._settings import check_state_space
from symid.expr import register_kind

TARGETS = ("next", "delta", "derivative")


class StateSpaceModel(DynamicModelBase):
    """A discrete-time state-space model learned one state variable at a time.

    Each state variable ``x^j`` gets its own regressor (Eq. (2) of Kubalik et al.,
    2021) for one of three targets: the next value ``x^j_{k+1}`` (the papers'
    choice), the change ``x^j_{k+1} - x^j_k``, or the derivative ``dx^j/dt``
    (estimated from the data, integrated by ``integrator`` when simulating).

    Parameters
    ----------
    regressor : scikit-learn regressor, optional
        Cloned for every state variable; :class:`symid.SNGPRegressor` when ``None``.
    target : {"next", "delta", "derivative"}, default="next"
    integrator : {"euler", "rk4"}, default="euler"
        Integration of derivative models over one sampling period.
    substeps : int, default=1
        Integration substeps per sampling period (derivative models).
    derivative : {"forward", "central", "spline", "midpoint"}, default="forward"
        How derivative targets are estimated from the data (``midpoint``: the forward
        difference at the midpoint state, second-order accurate; see
        :meth:`symid.data.Dataset.transitions`).
    filter_cutoff : float, optional
        Cut-off (Hz) of a zero-phase Butterworth filter applied before differencing.
    states : sequence of str, optional
        The state variables to model (default: all).  A model of a subset can be
        judged by :meth:`rmse_sim` but not simulated on its own.
    model_inputs : dict of str to sequence of str, optional
        Regressor columns of a state's model (default: every state and input), e.g.
        ``{"vx": ["vx", "theta", "phi", "psi"]}`` for the drone.
    prior : PriorKnowledge or dict of str to PriorKnowledge, optional
        Prior knowledge of every modelled state, or of some (``{state: prior}``; the
        others get none).  Its constraints name the state model's inputs (the columns
        ``model_inputs[state]``) and constrain the regressor's output (for
        ``target="next"`` the next value).  Each state's clone of ``regressor`` gets
        ``set_params(prior=...)``; a regressor without a ``prior`` parameter is refused
        unless ``fit`` gets validation data and the regressor keeps candidate models,
        in which case the prior serves final model selection only.  When ``None`` the
        regressor's own ``prior`` is left as it is.  Not saved by :meth:`save`.
    random_state : int, default=0
        Seed of the constraint samples drawn on the validation data for final model
        selection (the same samples judge every candidate of a state).
    validation_fraction : float, default=0.2
        Share of the end of each training sequence held out as validation data when
        ``fit`` gets none but needs some (a regressor that keeps candidate models, or
        ``refine="simulation"`` with a symid regressor); the rule is in
        ``symid.dynamics._holdout``.  0 holds out nothing.
    refine : {"simulation", None}, default="simulation"
        ``"simulation"``: after selection, tune the linear constants of the symbolic
        state models jointly on truncated free runs of ``refine_horizon`` steps
        (``scipy.optimize.least_squares``), kept only if they lower the validation
        simulation error.  ``None``: the regressors' least-squares constants.
    refine_horizon : int, default=50
        Steps of each free-run window of the refinement.
    joint_selection : bool, default=True
        For a model of every state: after each state's candidate is chosen with the
        other states taken from the data (Algorithm 2), choose again coordinate-wise
        on the full free run, every state fed back (``select_jointly``).  False keeps
        the per-state choice of the paper.
    angle_encoding : {"raw", "sincos"}, default="raw"
        How a periodic state (``data.angles``) enters the models.  ``raw``: as it is
        (the papers').  ``sincos``: the regressor is fitted on its sine and cosine in
        its place and the expressions are rewritten in the angle, so every model is
        periodic in it and continuous where the log wraps it
        (``symid.dynamics._angle_encoding``).  Needs ``target="delta"`` or
        ``"derivative"`` (an angle's next value needs the angle itself) and a symbolic
        regressor.
    selection_tolerance : float, default=0.05
        Parsimony of the choice among candidates: the candidate with the fewest terms
        (then nodes) among those whose validation RMSE_sim is within this share of the
        best one's (``symid.dynamics._selection``).  0 takes the best, Algorithm 2 as
        published.

    Attributes
    ----------
    models_ : dict of str to estimator
        The fitted regressor of each modelled state.
    states_, inputs_, angles_ : tuple of str
    Ts_ : float
    selection_ : dict of str to Selection
        Final model selection of each state whose regressor kept candidates, when
        ``fit`` had validation data (empty otherwise); saved with the model.
    refinement_ : Refinement or None
        What the simulation-error refinement did (validation score before and after,
        whether it was kept); not saved.
    validation_source_ : {"given", "tail", None}
        Where the validation data of ``fit`` came from; not saved.

    References
    ----------
    Kubalik, Derner & Babuska (2021), "Toward physically plausible data-driven
    models", Sec. 3.1 (model structure), Eq. (4) (RMSE_sim) and Algorithm 2 (final
    model selection).

    Examples
    --------
    >>> from sklearn.linear_model import LinearRegression
    >>> from symid.systems import make
    >>> data = make("mobile-robot").collect("random", seed=0)
    >>> model = StateSpaceModel(LinearRegression()).fit(data)
    >>> model.simulate([0.0, 0.0, 0.0], [[0.5, 0.1]] * 3).shape
    (4, 3)
    """

    def __init__(self, regressor=None, target="next", integrator="euler", substeps=1,
                 derivative="forward", filter_cutoff=None, states=None, model_inputs=None,
                 prior=None, random_state=0, validation_fraction=DEFAULT_FRACTION,
                 refine="simulation", refine_horizon=DEFAULT_HORIZON,
                 joint_selection=True, selection_tolerance=DEFAULT_TOLERANCE,
                 angle_encoding="raw"):
        self.regressor = regressor
        self.target = target
        self.integrator = integrator
        self.substeps = substeps
        self.derivative = derivative
        self.filter_cutoff = filter_cutoff
        self.states = states
        self.model_inputs = model_inputs
        self.prior = prior
        self.random_state = random_state
        self.validation_fraction = validation_fraction
        self.refine = refine
        self.refine_horizon = refine_horizon
        self.joint_selection = joint_selection
        self.selection_tolerance = selection_tolerance
        self.angle_encoding = angle_encoding

    # ------------------------------------------------------------------ fit
    @single_blas
    def fit(self, data, validation=None) -> StateSpaceModel:
        """Fit one regressor per state variable on the one-step transitions of ``data``,
        then choose and refine the model on simulation error.

        Parameters
        ----------
        data : symid.data.Dataset
        validation : symid.data.Dataset, optional
            Validation sequence(s) (each of at least 3 samples) for final model
            selection (:func:`select_model`, Algorithm 2): for every state whose fitted
            regressor kept ``candidates_`` (e.g. :class:`symid.BOSNGPRegressor`), the
            candidate with the lowest validation RMSE_sim among those whose validation
            ``C_c`` is at most the median is installed (``use_candidate``); a
            diverging candidate, or one whose RMSE_sim exceeds the state's range, is
            rejected.  A state without prior knowledge has ``C_c = 0`` for all: the
            lowest RMSE_sim wins.  A model of every state then chooses its states'
            candidates coordinate-wise on the full free run.  The validation data also
            judge the refinement (``refine``).  Without them, when the fit needs
            some, the tail of ``data`` is held out (``validation_fraction``) and the
            constants of the chosen model are finally re-estimated on all of
            ``data`` (see ``symid.dynamics._fitting``).
        """
        return fit_model(self, data, validation)

    def _setup(self, data) -> dict[str, list[str]]:
        """Check the settings against ``data``, set the fitted names; each modelled
        state's model inputs."""
        self._check_params(data)
        self.states_, self.inputs_ = tuple(data.states), tuple(data.inputs)
        self.angles_ = tuple(a for a in data.angles if a in data.states)
        self.Ts_ = float(data.Ts)
        self._modelled = list(self.states) if self.states is not None else list(data.states)
        names = list(data.states) + list(data.inputs)
        self._encoding = {}
        if self.angle_encoding == "sincos":
            check_symbolic(self._base_regressor())
            self._encoding = encoding_names(self.angles_, names)
        return {s: list((self.model_inputs or {}).get(s, names)) for s in self._modelled}

    def _data_columns(self) -> tuple[str, ...]:
        return self.states_ + self.inputs_

    def _regression_data(self, data):
        """One-step regression rows and the modelled states' targets."""
        X, Y = data.transitions(self.target, self.derivative, self.filter_cutoff)
        return add_encoded(X, self._encoding), Y[self._modelled]

    def _tail_limits(self) -> tuple[int, int]:
        """Fewest samples of a held-out tail and of the part that stays."""
        return 3, 3

    _META_NAMES = ("states_", "inputs_", "angles_")

    def _check_settings(self, where: str = "") -> None:
        check_state_space(self, where)

    def _regressor_pool(self) -> tuple[str, ...]:
        return self.states_ + self.inputs_

    def _check_params(self, data) -> None:
        self._check_settings()
        regressors = set(data.states) | set(data.inputs)
        bad = [s for s in (self.states or ()) if s not in data.states]
        for name, cols in (self.model_inputs or {}).items():
            bad += [name] if name not in data.states else []
            bad += [c for c in cols if c not in regressors]
        if bad:
            raise ValueError(f"unknown variable(s) {bad}; the dataset has states "
                             f"{list(data.states)} and inputs {list(data.inputs)}")

    def _lhs(self, name: str) -> str:
        return {"next": f"{name}_next", "delta": f"delta_{name}", "derivative": f"d{name}/dt"}[
            self.target]

    def _meta_items(self):
        selection = {s: sel.to_dict() for s, sel in getattr(self, "selection_", {}).items()}
        return [("states_", self.states_), ("inputs_", self.inputs_),
                ("angles_", self.angles_), ("Ts_", self.Ts_), ("selection_", selection)]

    def _set_meta(self, meta: dict) -> None:
        super()._set_meta({k: v for k, v in meta.items() if k != "selection_"})
        self.selection_ = {s: Selection.from_dict(d)
                           for s, d in meta.get("selection_", {}).items()}

    # ------------------------------------------------------------------ prediction
    def _regressors(self, X, U) -> np.ndarray:
        """States and inputs side by side, broadcast: ``(..., n_states + n_inputs)``."""
        X = np.asarray(X, dtype=float)
        U = np.zeros(X.shape[:-1] + (0,)) if U is None else np.asarray(U, dtype=float)
        if X.shape[-1] != len(self.states_) or U.shape[-1] != len(self.inputs_):
            raise ValueError(f"expected states of width {len(self.states_)} "
                             f"{list(self.states_)} and inputs of width {len(self.inputs_)} "
                             f"{list(self.inputs_)}, got {X.shape} and {U.shape}")
        lead = np.broadcast_shapes(X.shape[:-1], U.shape[:-1])
        return np.concatenate([np.broadcast_to(X, lead + X.shape[-1:]),
                               np.broadcast_to(U, lead + U.shape[-1:])], axis=-1)

    def _value(self, name: str, Z: np.ndarray) -> np.ndarray:
        """The regressor's output for state ``name`` at full regressor rows ``Z``."""
        p = self.predictors_[name]
        names = self.states_ + self.inputs_
        idx = [names.index(c) for c in p.columns]
        return p.predict(Z.reshape(-1, Z.shape[-1])[:, idx]).reshape(Z.shape[:-1])

    def _field(self, X, U) -> np.ndarray:
        """The learned derivative of every state at ``(X, U)``."""
        Z = self._regressors(X, U)
        return np.stack([self._value(s, Z) for s in self.states_], axis=-1)

    def _require_all(self) -> None:
        missing = [s for s in self.states_ if s not in self.predictors_]
        if missing:
            raise ValueError(f"state(s) {missing} have no model; simulating the whole state "
                             "needs a model of every state (fit with states=None)")

    def predict_step(self, X, U=None) -> np.ndarray:
        """The next state: ``X`` of shape ``(..., n_states)``, ``U`` of ``(..., n_inputs)``."""
        self._check_fitted()
        self._require_all()
        X = np.asarray(X, dtype=float)
        if self.target == "derivative":
            nxt = integrate.step(self._field, X, U, self.Ts_, self.integrator, self.substeps)
        else:
            Z = self._regressors(X, U)
            out = np.stack([self._value(s, Z) for s in self.states_], axis=-1)
            nxt = out if self.target == "next" else X + out
        return self._wrap(nxt, self.states_)

    def simulate(self, x0, U) -> np.ndarray:
        """Free run from ``x0`` under the inputs ``U``.

        Parameters
        ----------
        x0 : array_like of shape (n_states,)
        U : array_like of shape (n_steps, n_inputs)

        Returns
        -------
        ndarray of shape (n_steps + 1, n_states)

        Raises
        ------
        symid.integrate.SimulationDiverged
            When the state stops being finite (names the step and the variable).
        """
        self._check_fitted()
        U = _inputs_of_run(U, len(self.inputs_))
        out = np.empty((U.shape[0] + 1, len(self.states_)))
        out[0] = np.asarray(x0, dtype=float)
        for k in range(U.shape[0]):
            out[k + 1] = self.predict_step(out[k], U[k])
            integrate.check_finite_state(out[k + 1], k + 1, self.states_)
        return out

    def _next_of(self, name: str, Z: np.ndarray) -> np.ndarray:
        """Next value of one state at regressor rows ``Z`` (other states held)."""
        j = self.states_.index(name)
        x = Z[..., j]
        if self.target == "next":
            nxt = self._value(name, Z)
        elif self.target == "delta":
            nxt = x + self._value(name, Z)
        else:
            def field(v, _u, Z=Z):
                Zv = Z.copy()
                Zv[..., j] = v
                return self._value(name, Zv)
            nxt = integrate.step(field, x, None, self.Ts_, self.integrator, self.substeps)
        return self._wrap(nxt[..., None], [name])[..., 0]

    # ------------------------------------------------------------------ errors
    def rmse_step(self, data) -> dict[str, float]:
        """One-step prediction RMSE of every modelled state on ``data``."""
        self._check_fitted()
        X, Y = check_dataset(data).transitions("next")
        Z = X[list(self.states_ + self.inputs_)].to_numpy()
        return {s: float(np.sqrt(np.mean(self._error(self._next_of(s, Z), Y[s], s) ** 2)))
                for s in self.predictors_}

    def rmse_sim(self, data, variable: str | None = None):
        """Simulation RMSE of Eq. (4) of Kubalik et al. (2021).

        Along each sequence, the modelled variable is fed back from the model's
        previous prediction; every other state and the inputs come from the data.
        Each sequence restarts from its measured first state.

        Parameters
        ----------
        data : symid.data.Dataset
        variable : str, optional
            One state; all modelled states (a dict) when omitted.
        """
        self._check_fitted()
        data = check_dataset(data)
        if variable is None:
            return {s: self.rmse_sim(data, s) for s in self.predictors_}
        if variable not in self.predictors_:
            raise ValueError(f"{variable!r} is not a modelled state; modelled: "
                             f"{list(self.predictors_)}")
        errors = [self._error(p[1:], t[1:], variable)
                  for p, t in zip(*self.feedback_runs(data, variable), strict=True)]
        return float(np.sqrt(np.mean(np.square(np.concatenate(errors)))))

    def feedback_runs(self, data, variable: str):
        """The runs behind :meth:`rmse_sim`: per sequence, the fed-back prediction of
        ``variable`` and its measured values, both of shape ``(n_steps,)`` (the first
        entry is the measured start)."""
        self._check_fitted()
        j = self.states_.index(variable)
        preds, truths = [], []
        for Z, lengths in _padded(check_dataset(data).arrays(self.states_ + self.inputs_)):
            fed = Z[:, 0, j].copy()
            out = np.empty(Z.shape[:2])
            out[:, 0] = fed
            for k in range(Z.shape[1] - 1):
                active = lengths > k + 1
                rows = Z[active, k].copy()
                rows[:, j] = fed[active]
                fed[active] = self._next_of(variable, rows)
                if not np.all(np.isfinite(fed[active])):
                    raise integrate.SimulationDiverged(k + 1, variable)
                out[:, k + 1] = fed
            preds += [out[i, :n] for i, n in enumerate(lengths)]
            truths += [Z[i, :n, j] for i, n in enumerate(lengths)]
        return preds, truths

    def simulate_dataset(self, data) -> list[np.ndarray]:
        """Full-state free run of every sequence of ``data`` (from its first state)."""
        self._check_fitted()
        runs = []
        for Z in check_dataset(data).arrays(self.states_ + self.inputs_):
            n = len(self.states_)
            runs.append(self.simulate(Z[0, :n], Z[:-1, n:]))
        return runs

    def rmse_sim_full(self, data) -> dict[str, float]:
        """Per-state RMSE of the full-state free run (every state fed back)."""
        sims = self.simulate_dataset(data)
        truth = check_dataset(data).arrays(self.states_)
        out = {}
        for j, s in enumerate(self.states_):
            err = np.concatenate([self._error(p[1:, j], t[1:, j], s)
                                  for p, t in zip(sims, truth, strict=True)])
            out[s] = float(np.sqrt(np.mean(err ** 2)))
        return out

    # ------------------------------------------------------------------ Jacobians
    def to_source(self, language: str = "python", name: str = "model") -> str:
        """Self-contained source (``"python"`` or ``"c"``) of the one-step map
        :meth:`predict_step` computes, integrator and angle wrapping included (see
        :func:`symid.dynamics.state_space_source`)."""
        return state_space_source(self, language, name)

    def to_casadi(self, name: str = "model", wrap_angles: bool = True):
        """The one-step map as a ``casadi.Function`` ``NAME_step(x, u) -> x_next`` (see
        :func:`symid.dynamics.state_space_casadi`; needs the ``export`` extra)."""
        return state_space_casadi(self, name, wrap_angles)

    def to_jax(self, wrap_angles: bool = True):
        """The one-step map as a JAX function ``step(x, u) -> x_next``, jit-able and
        differentiable (see :class:`symid.dynamics.JaxStep`; needs ``jax``)."""
        return state_space_jax(self, wrap_angles)

    def jacobian(self, X, U=None):
        """Jacobians of the one-step map ``x_{k+1} = F(x_k, u_k)``.

        Exact for symbolic models (SymPy derivatives, propagated through the
        integrator's stages for derivative targets); central differences for other
        regressors.

        Returns
        -------
        A : ndarray of shape (n, n_states, n_states)
        B : ndarray of shape (n, n_states, n_inputs)
        """
        self._check_fitted()
        self._require_all()
        X = np.atleast_2d(np.asarray(X, dtype=float))
        U = np.zeros((len(X), 0)) if U is None else np.atleast_2d(np.asarray(U, dtype=float))
        U = np.broadcast_to(U, (len(X), len(self.inputs_)))
        return _jacobian.step_jacobian(self, X, U)

    def gradients(self, Z: np.ndarray) -> np.ndarray:
        """Derivatives of each state's regressor output: ``(n, n_states, n_states + n_inputs)``."""
        names = self.states_ + self.inputs_
        out = np.zeros((Z.shape[0], len(self.states_), len(names)))
        for i, s in enumerate(self.states_):
            p = self.predictors_[s]
            idx = [names.index(c) for c in p.columns]
            out[:, i, idx] = p.gradient(Z[:, idx])
        return out


def _padded(arrays):
    """Sequences stacked as ``(n_sequences, max_len, width)`` (edge padded), with lengths.

    Yields nothing for a dataset without transitions.
    """
    lengths = np.array([len(a) for a in arrays])
    if lengths.size == 0 or lengths.max() < 2:
        return
    Z = np.stack([np.pad(a, ((0, lengths.max() - len(a)), (0, 0)), mode="edge")
                  for a in arrays])
    yield Z, lengths


register_kind("StateSpaceModel", StateSpaceModel.from_dict)


def _inputs_of_run(U, n_inputs: int) -> np.ndarray:
    """``U`` as ``(n_steps, n_inputs)``; an autonomous model (no inputs) takes
    ``(n_steps, 0)``, e.g. ``np.zeros((n_steps, 0))``."""
    U = np.asarray(U, dtype=float)
    if n_inputs:
        return U.reshape(-1, n_inputs)
    if U.ndim != 2 or U.shape[1] != 0:
        raise ValueError(f"the model has no inputs: simulate it with U of shape (n_steps, 0), "
                         f"e.g. np.zeros((n_steps, 0)); got shape {U.shape}")
    return U
