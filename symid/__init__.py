"""symid: analytic models of robot dynamics from small data sets.

symid learns interpretable models ``b0 + sum_i b_i * F_i(x)`` by symbolic
regression (Single Node Genetic Programming) and puts them to work in
simulation, control and estimation.
"""

from symid._version import __version__
from symid.data import Dataset
from symid.dynamics import NARXModel, StateSpaceModel
from symid.expr import LinearModel, load
from symid.sr import BOSNGPRegressor, MGGPRegressor, SNGPRegressor

__all__ = ["BOSNGPRegressor", "Dataset", "LinearModel", "MGGPRegressor", "NARXModel",
           "SNGPRegressor", "StateSpaceModel", "__version__", "load"]
