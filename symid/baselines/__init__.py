"""Baseline regressors beside SR: the gray-box model (least squares on physical features),
and the free-flight study's regressors with analytic Jacobians (SVR, GMR, ESN, LWPR)."""

from symid.baselines._esn import ESNModel
from symid.baselines._gmr import GMRModel
from symid.baselines._gray_box import GrayBoxRegressor
from symid.baselines._lwpr import LWPRModel
from symid.baselines._svr import SVRModel

__all__ = ["ESNModel", "GMRModel", "GrayBoxRegressor", "LWPRModel", "SVRModel"]
