"""Dynamic models assembled from per-variable regressors: state-space and NARX.

``StateSpaceModel`` learns ``x_{k+1} = f(x_k, u_k)`` one state at a time (or the
change, or the derivative, integrated); ``NARXModel`` learns input-output models.
Both simulate, compute the papers' RMSE_sim, give Jacobians and save as JSON.
``Dataset``, ``lag_names`` and ``wrap_angle`` of :mod:`symid.data` are re-exported: the
layers above use the models' data vocabulary from here.
"""

from symid.data import Dataset, lag_names, wrap_angle
from symid.dynamics._base import offers_candidates, takes_prior
from symid.dynamics._export import (
    JaxStep,
    state_space_casadi,
    state_space_jax,
    state_space_source,
)
from symid.dynamics._gym import model_env
from symid.dynamics._narx import NARXModel
from symid.dynamics._predictor import Predictor
from symid.dynamics._selection import Selection, select_model
from symid.dynamics._state_space import StateSpaceModel

__all__ = ["Dataset", "JaxStep", "NARXModel", "Predictor", "Selection", "StateSpaceModel",
           "lag_names", "model_env", "offers_candidates", "select_model", "state_space_casadi",
           "state_space_jax", "state_space_source", "takes_prior", "wrap_angle"]
