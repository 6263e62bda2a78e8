"""Symbolic-regression search engines and their scikit-learn estimators."""

from symid.sr._search import SNGPConfig, SNGPResult, run_sngp
from symid.sr._sngp import SNGPRegressor

ESTIMATORS = {"sngp": SNGPRegressor}
"""Registry of the SR estimators (conformance-tested in ``tests/test_common.py``)."""

__all__ = ["ESTIMATORS", "SNGPConfig", "SNGPRegressor", "SNGPResult", "run_sngp"]
