"""symid: analytic models of robot dynamics from small data sets.

symid learns interpretable models ``b0 + sum_i b_i * F_i(x)`` by symbolic
regression (Single Node Genetic Programming) and puts them to work in
simulation, control and estimation.
"""

__version__ = "0.1.0"

from symid.expr import LinearModel, load  # noqa: E402
from symid.sr import SNGPRegressor  # noqa: E402

__all__ = ["LinearModel", "SNGPRegressor", "__version__", "load"]
