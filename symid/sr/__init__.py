"""Symbolic-regression search engines and their scikit-learn estimators."""

from symid.sr._search import SNGPConfig, SNGPResult, run_sngp
from symid.sr._sngp import SNGPRegressor

__all__ = ["SNGPConfig", "SNGPRegressor", "SNGPResult", "run_sngp"]
