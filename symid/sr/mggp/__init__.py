"""Multi-Gene Genetic Programming: the estimator (``_estimator``), one run's driver
(``_search``) and the compiled gene kernels (``_kernels``)."""

from symid.sr.mggp._config import MGGPConfig, MGGPResult
from symid.sr.mggp._estimator import MGGPRegressor
from symid.sr.mggp._search import run_mggp

__all__ = ["MGGPConfig", "MGGPRegressor", "MGGPResult", "run_mggp"]
