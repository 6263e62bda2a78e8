"""Symbolic-regression search engines and their scikit-learn estimators."""

from symid.sr._bosngp import BOSNGPRegressor, Candidate
from symid.sr._bosngp_search import BOConfig, BOResult, run_bosngp
from symid.sr._constants import TunedFeatures, tune_constants, tune_model
from symid.sr._interrupt import FitInterrupted
from symid.sr._memory import InsufficientMemoryError
from symid.sr._mggp import MGGPRegressor
from symid.sr._mggp_search import MGGPConfig, MGGPResult, run_mggp
from symid.sr._multi_output import MultiOutputSR
from symid.sr._nsga import pareto_indices
from symid.sr._progress import compile_message, needs_compiling, stderr_console
from symid.sr._search import SNGPConfig, SNGPResult, run_sngp
from symid.sr._sngp import SNGPRegressor

ESTIMATORS = {"sngp": SNGPRegressor, "bosngp": BOSNGPRegressor, "mggp": MGGPRegressor}
"""Registry of the SR estimators (conformance-tested in ``tests/test_common.py``)."""

__all__ = ["BOConfig", "BOResult", "BOSNGPRegressor", "Candidate", "ESTIMATORS", "FitInterrupted",
           "InsufficientMemoryError", "MGGPConfig", "MGGPRegressor", "MGGPResult",
           "MultiOutputSR", "SNGPConfig", "SNGPRegressor", "SNGPResult", "run_bosngp",
           "run_mggp", "run_sngp", "TunedFeatures", "compile_message", "needs_compiling",
           "pareto_indices", "stderr_console", "tune_constants", "tune_model"]
