"""Bi-objective SNGP (BOSNGP-1p/2p): the estimator (``_estimator``), one run's two phases
(``_search``) and the compiled constraint-aware tuning and node search (``_kernels``, on
SNGP's kernels)."""

from symid.sr.bosngp._config import BOConfig, BOResult
from symid.sr.bosngp._estimator import BOSNGPRegressor, Candidate
from symid.sr.bosngp._search import run_bosngp

__all__ = ["BOConfig", "BOResult", "BOSNGPRegressor", "Candidate", "run_bosngp"]
