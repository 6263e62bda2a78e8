"""Simulation errors of a whole dynamic model: the joint free-run score and windowed runs.

``sim_score`` judges a model by free runs on validation data with every modelled
variable fed back at once when the model can simulate them together (a state-space
model of all its states; a NARX model's outputs), else one variable at a time
(:meth:`rmse_sim`).  ``Windows`` cuts training sequences into truncated free runs
of ``horizon`` steps, each started from measured values, for the simulation-error
refinement of a model's constants (``symid.dynamics._refine``).
"""

from __future__ import annotations

import numpy as np

from symid.integrate import SimulationDiverged


def _scale(values: np.ndarray) -> float:
    spread = float(np.ptp(values)) if values.size else 0.0
    return spread if spread > 0 and np.isfinite(spread) else 1.0


def modelled(model) -> list[str]:
    """The model's fed-back variables, in the model's order."""
    if hasattr(model, "regressor_names_"):
        return list(model.outputs_)
    return [s for s in model.states_ if s in model.predictors_]


def _joint_rmse(model, data) -> dict[str, float]:
    if hasattr(model, "regressor_names_"):
        if len(model.outputs_) == 1:
            return {model.outputs_[0]: model.rmse_sim(data, model.outputs_[0])}
        return _narx_joint_rmse(model, data)
    if len(modelled(model)) == len(model.states_):
        return model.rmse_sim_full(data)
    return {v: model.rmse_sim(data, v) for v in modelled(model)}


def _narx_joint_rmse(model, data) -> dict[str, float]:
    """Per-output RMSE of free runs with every output fed back."""
    errors: dict[str, list[float]] = {o: [] for o in model.outputs_}
    for Y, U in zip(data.arrays(model.outputs_), data.arrays(model.inputs_), strict=True):
        if len(Y) <= model.lag:
            continue
        sim = model.simulate(Y[:model.lag], U[:-1])
        for j, o in enumerate(model.outputs_):
            errors[o].append(model._error(sim[model.lag:, j], Y[model.lag:, j], o))
    return {o: float(np.sqrt(np.mean(np.square(np.concatenate(e))))) for o, e in errors.items()}


def sim_score(model, data) -> tuple[float, dict[str, float]]:
    """``(score, {variable: RMSE_sim})`` of a fitted model's free runs on ``data``.

    The score is the mean over the modelled variables of RMSE_sim divided by the
    variable's range in ``data``; ``inf`` when a run diverges (``SimulationDiverged``
    or a non-finite error).  (A score above 1 is worse than any constant inside the
    range; candidate selection rejects such models, see ``symid.dynamics._selection``,
    but a drifting plant's free runs can all be that bad, and they still compare.)
    """
    try:
        with np.errstate(all="ignore"):
            rmse = _joint_rmse(model, data)
    except (SimulationDiverged, FloatingPointError, OverflowError):
        return np.inf, {}
    ratios = []
    for v, value in rmse.items():
        scale = _scale(data.frame[v].to_numpy(dtype=float))
        if not np.isfinite(value):
            return np.inf, rmse
        ratios.append(value / scale)
    return float(np.mean(ratios)), rmse


class Windows:
    """Truncated free runs of ``horizon`` steps over the sequences of ``data``.

    Runs start every ``horizon`` samples from measured values (the state, or a NARX
    model's ``lag`` past samples) and feed back every modelled variable; the other
    columns come from the data.  A simulated value is clipped to the data's range
    widened ten times on each side, so a run that blows up gives large but finite
    residuals.
    """

    def __init__(self, model, data, horizon: int):
        self.narx = hasattr(model, "regressor_names_")
        self.names = modelled(model)
        self.lag = model.lag if self.narx else 1
        cols = (list(model.outputs_) + list(model.inputs_) if self.narx
                else list(model.states_ + model.inputs_))
        self.width = len(model.outputs_) if self.narx else len(model.states_)
        segments = []
        for Z in data.arrays(cols):
            for s in range(0, max(len(Z) - self.lag, 0), horizon):
                segments.append(Z[s:s + self.lag + horizon])
        lengths = np.array([len(s) for s in segments])
        T = int(lengths.max()) if lengths.size else 0
        self.Z = (np.stack([np.pad(s, ((0, T - len(s)), (0, 0)), mode="edge")
                            for s in segments]) if segments else np.empty((0, 0, len(cols))))
        steps = np.arange(T)
        self.mask = (steps[None, :] >= self.lag) & (steps[None, :] < lengths[:, None])
        self.idx = [cols.index(v) for v in self.names]
        values = data.frame[self.names].to_numpy(dtype=float)
        lo, hi = values.min(axis=0), values.max(axis=0)
        self.lo, self.hi = lo - 10 * (hi - lo) - 1.0, hi + 10 * (hi - lo) + 1.0
        self.scale = np.array([_scale(values[:, j]) for j in range(len(self.names))])

    def __len__(self) -> int:
        return int(self.mask.sum())

    def run(self, model) -> np.ndarray:
        """Simulated values of the modelled variables, shape ``(n_runs, T, n_modelled)``."""
        Z = self.Z.copy()
        with np.errstate(all="ignore"):
            for k in range(self.lag - 1, Z.shape[1] - 1):
                nxt = self._step(model, Z, k)
                Z[:, k + 1, self.idx] = np.clip(np.nan_to_num(nxt, nan=self.hi, posinf=self.hi,
                                                              neginf=self.lo), self.lo, self.hi)
        return Z[:, :, self.idx]

    def _step(self, model, Z, k) -> np.ndarray:
        if self.narx:
            rows = model._row(Z[:, :, :self.width], Z[:, :, self.width:], k)
            return np.stack([model._next_of(v, rows) for v in self.names], axis=-1)
        rows = Z[:, k]
        if len(self.names) == self.width:
            return model.predict_step(rows[:, :self.width], rows[:, self.width:])
        return np.stack([model._next_of(v, rows) for v in self.names], axis=-1)

    def residuals(self, model) -> np.ndarray:
        """Scaled errors ``(simulated - measured) / range`` of every simulated sample."""
        sim = self.run(model)
        truth = self.Z[:, :, self.idx]
        err = np.stack([model._error(sim[..., j], truth[..., j], v) / self.scale[j]
                        for j, v in enumerate(self.names)], axis=-1)
        return err[self.mask].reshape(-1)
