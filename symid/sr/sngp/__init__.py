"""Single Node Genetic Programming: the estimator (``_estimator``), one run's driver
(``_search``), the compiled local search -- mutation, re-evaluation and undo of nodes
(``_kernels``) -- and the forward selection of the final population's nodes (``_library``)."""

from symid.sr.sngp._config import SNGPConfig, SNGPResult
from symid.sr.sngp._estimator import SNGPRegressor
from symid.sr.sngp._search import run_sngp

__all__ = ["SNGPConfig", "SNGPRegressor", "SNGPResult", "run_sngp"]
