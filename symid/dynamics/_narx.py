"""``NARXModel``: input-output models ``y_{k+1} = g(y_k .. y_{k-ny+1}, u_k .. u_{k-nu+1})``."""

from __future__ import annotations

import numpy as np

from symid import integrate
from symid._utils._threads import single_blas
from symid.data import lag_names
from symid.dynamics._base import DynamicModelBase, check_dataset
from symid.dynamics._fitting import fit_model
from symid.dynamics._holdout import DEFAULT_FRACTION
from symid.dynamics._refine import DEFAULT_HORIZON
from symid.dynamics._selection import DEFAULT_TOLERANCE, Selection
from symid.dynamics._settings import check_narx
from symid.expr import register_kind

TARGETS = ("next", "delta")


class NARXModel(DynamicModelBase):
    """A nonlinear autoregressive model with exogenous inputs, one regressor per output.

    When the state is not measured, the regressor vector of past outputs and inputs
    stands in for it (Derner et al., "Input-output (NARX) models").  Lag ``i`` of a
    variable ``v`` is the column ``v_i`` (``v`` itself for ``i = 0``), so a learned
    equation reads e.g. ``h_next = 1.9*h - 0.9*h_1 + 0.01*u``.

    Parameters
    ----------
    ny : int, default=2
        Number of output lags (``y_k .. y_{k-ny+1}``).
    nu : int, default=1
        Number of input lags (``u_k .. u_{k-nu+1}``).
    regressor : scikit-learn regressor, optional
        Cloned per output; :class:`symid.SNGPRegressor` when ``None``.
    outputs : sequence of str, optional
        The modelled outputs (default: the dataset's outputs, else its states).
    target : {"next", "delta"}, default="next"
        ``y_{k+1}`` or ``y_{k+1} - y_k``.
    prior : PriorKnowledge or dict of str to PriorKnowledge, optional
        As for :class:`StateSpaceModel`; constraints name the regressor columns
        (``h``, ``h_1``, ``u``, ...) and constrain the regressor's output.
    random_state : int, default=0
        Seed of the validation constraint samples of final model selection.
    validation_fraction, refine, refine_horizon, joint_selection, selection_tolerance
        As for :class:`StateSpaceModel`: the held-out tail when ``fit`` needs
        validation data and gets none (default 20 % of each sequence), the
        simulation-error refinement of the constants (default ``"simulation"``), its
        free-run windows (default 50 predictions), the joint choice of several
        outputs' candidates on their joint free run (default True) and the share of
        the best validation RMSE_sim within which the smallest candidate is chosen
        (default 0.05).

    Attributes
    ----------
    outputs_, inputs_, angles_ : tuple of str
    regressor_names_ : tuple of str
        Columns of the regressor vector, outputs' lags then inputs' lags.
    Ts_ : float
    selection_ : dict of str to Selection
        Final model selection per output when ``fit`` had validation data.
    refinement_ : Refinement or None
    validation_source_ : {"given", "tail", None}
        As for :class:`StateSpaceModel` (not saved).

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> from sklearn.linear_model import LinearRegression
    >>> from symid.data import Dataset
    >>> u = np.sin(np.arange(50) * 0.3)
    >>> y = np.zeros(50)
    >>> for k in range(49):
    ...     y[k + 1] = 0.8 * y[k] + 0.5 * u[k]
    >>> data = Dataset(pd.DataFrame({"y": y, "u": u}), outputs=["y"], inputs=["u"], Ts=0.1)
    >>> model = NARXModel(ny=1, nu=1, regressor=LinearRegression()).fit(data)
    >>> round(model.rmse_sim(data, "y"), 8)
    0.0
    """

    def __init__(self, ny=2, nu=1, regressor=None, outputs=None, target="next", prior=None,
                 random_state=0, validation_fraction=DEFAULT_FRACTION, refine="simulation",
                 refine_horizon=DEFAULT_HORIZON, joint_selection=True,
                 selection_tolerance=DEFAULT_TOLERANCE):
        self.ny = ny
        self.nu = nu
        self.regressor = regressor
        self.outputs = outputs
        self.target = target
        self.prior = prior
        self.random_state = random_state
        self.validation_fraction = validation_fraction
        self.refine = refine
        self.refine_horizon = refine_horizon
        self.joint_selection = joint_selection
        self.selection_tolerance = selection_tolerance

    @single_blas
    def fit(self, data, validation=None) -> NARXModel:
        """Fit one regressor per output on the lagged regressors of ``data``, then
        choose and refine the model on simulation error.

        ``validation`` (a Dataset) runs final model selection per output, as in
        :meth:`StateSpaceModel.fit` (diverging candidates rejected; several outputs
        chosen coordinate-wise on their joint free run), for regressors that keep
        candidate models, and judges the refinement (``refine``).  Without it, when
        the fit needs validation data, the tail of ``data`` is held out
        (``validation_fraction``) and the chosen model's constants are finally
        re-estimated on all of ``data`` (see ``symid.dynamics._fitting``).
        """
        return fit_model(self, data, validation)

    def _setup(self, data) -> dict[str, list[str]]:
        """Check the settings against ``data``, set the fitted names; each output's
        regressor columns."""
        self._check_settings()
        outs = list(self.outputs) if self.outputs is not None else list(
            data.outputs or data.states)
        unknown = [o for o in outs if o not in data.variables]
        if unknown:
            raise ValueError(f"unknown output(s) {unknown}; the dataset has {list(data.variables)}")
        self.outputs_, self.inputs_ = tuple(outs), tuple(data.inputs)
        self.angles_ = tuple(a for a in data.angles if a in outs)
        self.Ts_ = float(data.Ts)
        self.regressor_names_ = tuple(lag_names(outs, self.ny)
                                      + lag_names(list(data.inputs), self.nu))
        return {o: list(self.regressor_names_) for o in outs}

    def _data_columns(self) -> tuple[str, ...]:
        return self.outputs_ + self.inputs_

    def _regression_data(self, data):
        """Lagged regressor rows and the outputs' targets (next value or change)."""
        X, Y = data.lagged(self.ny, self.nu, list(self.outputs_))
        if self.target == "delta":
            Y = Y - X[list(self.outputs_)].to_numpy()
        return X, Y

    def _tail_limits(self) -> tuple[int, int]:
        """Fewest samples of a held-out tail and of the part that stays."""
        return self.lag + 3, self.lag + 2

    _META_NAMES = ("outputs_", "inputs_", "angles_", "regressor_names_")

    def _check_settings(self, where: str = "") -> None:
        check_narx(self, where)

    def _regressor_pool(self) -> tuple[str, ...]:
        return self.regressor_names_

    @property
    def lag(self) -> int:
        """Samples of history one prediction needs: ``max(ny, nu)``."""
        return max(self.ny, self.nu)

    def _lhs(self, name: str) -> str:
        return f"{name}_next" if self.target == "next" else f"delta_{name}"

    def _meta_items(self):
        selection = {s: sel.to_dict() for s, sel in getattr(self, "selection_", {}).items()}
        return [("outputs_", self.outputs_), ("inputs_", self.inputs_),
                ("angles_", self.angles_), ("Ts_", self.Ts_),
                ("regressor_names_", self.regressor_names_), ("selection_", selection)]

    def _set_meta(self, meta: dict) -> None:
        super()._set_meta({k: v for k, v in meta.items() if k != "selection_"})
        self.selection_ = {s: Selection.from_dict(d)
                           for s, d in meta.get("selection_", {}).items()}

    # ------------------------------------------------------------------ prediction
    def _next_of(self, name: str, Z: np.ndarray) -> np.ndarray:
        out = self.predictors_[name].predict(Z)
        if self.target == "delta":
            out = out + Z[:, self.regressor_names_.index(name)]
        return self._wrap(out[:, None], [name])[:, 0]

    def predict_step(self, Z) -> np.ndarray:
        """Next outputs for regressor rows ``Z`` of shape ``(n, len(regressor_names_))``."""
        self._check_fitted()
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        if Z.shape[1] != len(self.regressor_names_):
            raise ValueError(f"regressor rows need {len(self.regressor_names_)} columns "
                             f"{list(self.regressor_names_)}, got {Z.shape[1]}")
        return np.stack([self._next_of(o, Z) for o in self.outputs_], axis=-1)

    def _row(self, Y: np.ndarray, U: np.ndarray, k: int) -> np.ndarray:
        """Regressor rows at sample ``k`` from histories ``Y (n, T, ny_vars)``, ``U``."""
        parts = [Y[:, k - i, j] for j in range(Y.shape[2]) for i in range(self.ny)]
        parts += [U[:, k - i, j] for j in range(U.shape[2]) for i in range(self.nu)]
        return np.stack(parts, axis=-1)

    def simulate(self, Y0, U) -> np.ndarray:
        """Free run of the outputs.

        Parameters
        ----------
        Y0 : array_like of shape (lag, n_outputs)
            The first ``lag = max(ny, nu)`` output samples (oldest first).
        U : array_like of shape (n_samples - 1, n_inputs)
            ``U[k]`` is the input at sample ``k`` (as in a dataset's rows); needs
            ``n_samples - 1 >= lag``.

        Returns
        -------
        ndarray of shape (len(U) + 1, n_outputs)
            ``Y0`` followed by the simulated outputs.
        """
        self._check_fitted()
        Y0 = np.asarray(Y0, dtype=float).reshape(self.lag, len(self.outputs_))
        U = np.asarray(U, dtype=float).reshape(-1, len(self.inputs_))
        if len(U) < self.lag:
            raise ValueError(f"simulate needs at least lag = {self.lag} input samples, got "
                             f"{len(U)}")
        Y = np.zeros((1, len(U) + 1, len(self.outputs_)))
        Y[0, :self.lag] = Y0
        for k in range(self.lag - 1, len(U)):
            Y[0, k + 1] = self.predict_step(self._row(Y, U[None], k))[0]
            integrate.check_finite_state(Y[0, k + 1], k + 1, self.outputs_)
        return Y[0]

    # ------------------------------------------------------------------ errors
    def rmse_step(self, data) -> dict[str, float]:
        """One-step prediction RMSE of every output on ``data``."""
        self._check_fitted()
        X, Y = check_dataset(data).lagged(self.ny, self.nu, self.outputs_)
        Z = X[list(self.regressor_names_)].to_numpy()
        return {o: float(np.sqrt(np.mean(self._error(self._next_of(o, Z), Y[o], o) ** 2)))
                for o in self.outputs_}

    def rmse_sim(self, data, variable: str | None = None, horizon: int | None = None):
        """Free-run simulation RMSE (Eq. (4) of Kubalik et al. 2021 for NARX models).

        Each sequence (or each window of ``horizon`` predictions) starts from
        ``lag`` measured samples; the modelled output is fed back from the model,
        the other outputs and the inputs come from the data.

        Parameters
        ----------
        data : symid.data.Dataset
        variable : str, optional
            One output; all outputs (a dict) when omitted.
        horizon : int, optional
            Predictions per free run (default: to the end of each sequence).
        """
        self._check_fitted()
        data = check_dataset(data)
        if variable is None:
            return {o: self.rmse_sim(data, o, horizon) for o in self.outputs_}
        if variable not in self.outputs_:
            raise ValueError(f"{variable!r} is not a modelled output; modelled: "
                             f"{list(self.outputs_)}")
        preds, truths = self.feedback_runs(data, variable, horizon)
        if not preds:
            raise ValueError(f"no sequence is longer than the lag {self.lag}")
        errors = [self._error(p[self.lag:], t[self.lag:], variable)
                  for p, t in zip(preds, truths, strict=True)]
        return float(np.sqrt(np.mean(np.square(np.concatenate(errors)))))

    def feedback_runs(self, data, variable: str, horizon: int | None = None):
        """The free runs behind :meth:`rmse_sim`: per run (sequence or window), the
        simulated and the measured ``variable``; the first ``lag`` entries are data."""
        self._check_fitted()
        j = self.outputs_.index(variable)
        data = check_dataset(data)
        preds, truths = [], []
        for Yd, Ud in zip(data.arrays(self.outputs_), data.arrays(self.inputs_), strict=True):
            for start in _windows(len(Yd), self.lag, horizon):
                pred, truth = self._free_run(Yd, Ud, j, start, horizon)
                preds.append(pred)
                truths.append(truth)
        return preds, truths

    def _free_run(self, Yd, Ud, j, start, horizon):
        end = len(Yd) - 1 if horizon is None else min(len(Yd) - 1, start + self.lag - 1 + horizon)
        Y = Yd[None, start:end + 1].copy()
        U = Ud[None, start:end + 1]
        name = self.outputs_[j]
        for k in range(self.lag - 1, Y.shape[1] - 1):
            Y[0, k + 1, j] = self._next_of(name, self._row(Y, U, k))[0]
            if not np.isfinite(Y[0, k + 1, j]):
                raise integrate.SimulationDiverged(start + k + 1, name)
        return Y[0, :, j], Yd[start:end + 1, j]

    def jacobian(self, Z) -> np.ndarray:
        """Derivatives of the next outputs w.r.t. the regressor vector.

        Returns
        -------
        ndarray of shape (n, n_outputs, len(regressor_names_))
        """
        self._check_fitted()
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        out = np.stack([self.predictors_[o].gradient(Z) for o in self.outputs_], axis=1)
        if self.target == "delta":
            for i, o in enumerate(self.outputs_):
                out[:, i, self.regressor_names_.index(o)] += 1.0
        return out

    def lag_names(self) -> list[str]:
        """Names of the regressor columns (outputs' lags then inputs' lags)."""
        return lag_names(list(self.outputs_), self.ny) + lag_names(list(self.inputs_), self.nu)


def _windows(n: int, lag: int, horizon: int | None) -> range:
    """Start indices of free runs over a sequence of ``n`` samples."""
    if n <= lag:
        return range(0)
    if horizon is None:
        return range(0, 1)
    return range(0, n - lag, horizon)


register_kind("NARXModel", NARXModel.from_dict)
