"""The form of the learned state model, and its choice on the data ("auto").

Two forms, both :class:`symid.StateSpaceModel` settings (:data:`DYNAMICS`):

- ``discrete``: ``x_{k+1} = f(x_k, u_k)``, the papers' form.  Exact for an env that is
  itself a discrete map, such as gymnasium's classic-control Euler steps with their
  velocity clipping.
- ``continuous``: the vector field ``dx/dt = f(x, u)`` learned from midpoint differences
  (second-order accurate) and integrated by RK4 over the sampling period, with the angles
  entering as their sine and cosine.  The form of a physical system sampled coarsely: on
  PILCO's cart-pole at 0.1 s one Euler step of the true field is already off by
  0.4-0.7 m/s in the cart velocity, and the discrete models learned from 200 steps are off
  by as much; the continuous ones are 3-5 times closer.

``auto`` (the default) fits both and keeps the discrete one unless the continuous one's
one-step predictions of the log are clearly closer (:func:`form_score`, by
:data:`PREFER_MARGIN`): neither form is right for every env, and the log tells them apart --
the discrete form reproduces a discrete simulator exactly, the continuous one a coarsely
sampled physical system far better.
"""

from __future__ import annotations

import numpy as np

from symid._utils._model_estimator import LinearModelEstimatorMixin
from symid.control import noise_from_residuals, smooth_states
from symid.dynamics import StateSpaceModel, wrap_angle

DYNAMICS = {
    "discrete": {},
    "continuous": {"target": "derivative", "derivative": "midpoint", "integrator": "rk4",
                   "angle_encoding": "sincos"},
}
"""The state-model forms by name (``StateSpaceModel`` settings)."""

PREFER_MARGIN = 0.75
"""``auto`` keeps the discrete form unless the continuous one's :func:`form_score` is below
this fraction of the discrete one's.  Scores within a quarter of each other are within the
search's own spread (on Acrobot-v1 both forms score 0.017-0.033 from one log to the next,
and the choice between them flipped from fit to fit with no gain), and the discrete form is
the simpler claim: no integrator, and its training target is what it predicts.  Where the
continuous form is the right one it wins by far more (the cart-pole swing-up: 0.15-0.34 of
the discrete score at the last fit of every seed measured)."""

AUTO = "auto"
DEFAULT_DYNAMICS = AUTO
"""The model form of :func:`symid.mbrl.learn_env_policy` and
:func:`symid.mbrl.learn_episodic`."""


def check_dynamics(dynamics: str) -> None:
    if dynamics != AUTO and dynamics not in DYNAMICS:
        raise ValueError(f"unknown dynamics {dynamics!r}; known: {[AUTO, *DYNAMICS]}")


def dynamic_model(dynamics: str, regressor, seed: int) -> StateSpaceModel:
    """The unfitted state model of form ``dynamics`` (a key of :data:`DYNAMICS`).

    A regressor that is not a symid SR estimator sees the angles as they are (the sine
    and cosine encoding rewrites expressions)."""
    check_dynamics(dynamics)
    if dynamics == AUTO:
        raise ValueError("dynamic_model needs one form; 'auto' is chosen by fit_dynamics")
    settings = dict(DYNAMICS[dynamics])
    if regressor is not None and not isinstance(regressor, LinearModelEstimatorMixin):
        settings.pop("angle_encoding", None)
    return StateSpaceModel(regressor, random_state=seed, **settings)


def form_score(model: StateSpaceModel, data) -> float:
    """Mean over the states of the one-step RMSE on ``data`` relative to the RMS change of
    the state per step (0: exact; 1: no better than predicting no change).

    The one-step prediction is the whole model's (:meth:`StateSpaceModel.predict_step`):
    a vector field is integrated over the step with every state moving, as the planner
    uses it (``rmse_step`` holds the other states at their logged values instead)."""
    X, Y = data.transitions("next")
    states, inputs = list(data.states), list(data.inputs)
    with np.errstate(all="ignore"):
        pred = model.predict_step(X[states].to_numpy(), X[inputs].to_numpy())
    true, now = Y[states].to_numpy(), X[states].to_numpy()
    err, change = pred - true, true - now
    angles = [j for j, s in enumerate(states) if s in data.angles]
    err[:, angles] = wrap_angle(err[:, angles])
    change[:, angles] = wrap_angle(change[:, angles])
    rmse = np.sqrt(np.mean(err ** 2, axis=0))
    scale = np.sqrt(np.mean(change ** 2, axis=0))
    # a state that never changed: exact (0) or infinitely worse than no change
    ratios = np.divide(rmse, scale, out=np.where(rmse == 0, 0.0, np.inf), where=scale > 0)
    score = float(np.mean(ratios))
    return score if np.isfinite(score) else np.inf


def fit_dynamics(dynamics: str, regressor, seed: int, data):
    """The fitted state model of form ``dynamics`` and its form's name; with ``"auto"``
    both forms are fitted, and the continuous one is kept when its :func:`form_score` is
    below :data:`PREFER_MARGIN` of the discrete one's.

    Returns
    -------
    model : StateSpaceModel
    form : str
    scores : dict of str to float
        :func:`form_score` of every fitted form (one entry unless ``"auto"``).
    """
    check_dynamics(dynamics)
    forms = list(DYNAMICS) if dynamics == AUTO else [dynamics]
    fitted, scores = {}, {}
    for form in forms:
        model = dynamic_model(form, regressor, seed).fit(data)
        fitted[form], scores[form] = model, form_score(model, data)
    best = forms[0]
    for form in forms[1:]:
        if scores[form] < PREFER_MARGIN * scores[best]:
            best = form
    return fitted[best], best, scores


NOISY_SHARE = 0.2
""":func:`fit_denoised` refits on smoothed states when, for some state, the estimated
measurement variance is more than this share of the measurement and process variances
together.  On a clean log the estimate is sampling noise of about ``1 / sqrt(n)`` of the
residual variance (0.03-0.07 from 200-1,000 transitions)."""


DENOISE_ROUNDS = 3
""":func:`fit_denoised`'s rounds of smoothing the raw log by the latest models and refitting
them.  On 400 random steps of ``InvertedPendulum-v5`` observed with noise of 0.01 the
diagonal of the models' state Jacobian at the origin went from (0.91, 0.87, 0.99, 0.94)
through (0.95, 0.92), (0.97, 0.96) to (0.98, 1.02, 0.98, 0.94) in three rounds (a clean
log's fit: 1.00, 1.02, 1.00, 0.94), and the clean env's return under them from 38 to 211."""


def fit_denoised(dynamics: str, regressor, seed: int, data, fitted):
    """Refit on the log's states smoothed by the models, while the log looks noisy.

    Noise on the logged states is noise in the regressors: least squares then attenuates
    the models (on ``InvertedPendulum-v5`` observed with noise of 0.01, ``x_next = 0.91 x``
    where the env has ``x_next = x + Ts x_dot``).  The fit's residuals tell the noise
    levels (:func:`~symid.control.noise_from_residuals`); while they are material
    (:data:`NOISY_SHARE`), the raw log is smoothed by the latest models
    (:func:`~symid.control.smooth_states`) and the models fitted again on it, at most
    :data:`DENOISE_ROUNDS` times (each round a fit more; an EM-like iteration, each
    smoothing by less attenuated models).

    Parameters
    ----------
    dynamics, regressor, seed, data
        As for :func:`fit_dynamics`.
    fitted : tuple
        What :func:`fit_dynamics` returned on ``data``.

    Returns
    -------
    model, form, scores
        As for :func:`fit_dynamics` (the last refit's, or ``fitted``'s on a clean log).
    noise : NoiseEstimate
        The noise of the raw log under the returned model.
    """
    model, form, scores = fitted
    noise = noise_from_residuals(model, data)
    for _ in range(DENOISE_ROUNDS):
        r, q = noise.measurement_std ** 2, noise.process_std ** 2
        if not np.any(r > NOISY_SHARE * (r + q)):
            break
        model, form, scores = fit_dynamics(dynamics, regressor, seed,
                                           smooth_states(model, data, noise))
        noise = noise_from_residuals(model, data)
    return model, form, scores, noise
