"""Symbolic-regression search engines and their scikit-learn estimators."""

from symid.sr._multi_output import MultiOutputSR
from symid.sr.bosngp._config import BOConfig, BOResult
from symid.sr.bosngp._estimator import BOSNGPRegressor, Candidate
from symid.sr.bosngp._search import run_bosngp
from symid.sr.core._constants import TunedFeatures, tune_constants, tune_model
from symid.sr.core._interrupt import FitInterrupted
from symid.sr.core._memory import InsufficientMemoryError
from symid.sr.core._nsga import pareto_indices
from symid.sr.core._progress import (
    COMPILE_NOTICE,
    compile_message,
    needs_compiling,
    stderr_console,
    while_compiling,
)
from symid.sr.core._space import SearchSpace
from symid.sr.core._units import dimensionless_groups, expression_dimension, parse_unit
from symid.sr.mggp._config import MGGPConfig, MGGPResult
from symid.sr.mggp._estimator import MGGPRegressor
from symid.sr.mggp._search import run_mggp
from symid.sr.sngp._config import SNGPConfig, SNGPResult
from symid.sr.sngp._estimator import SNGPRegressor
from symid.sr.sngp._search import run_sngp

ESTIMATORS = {"sngp": SNGPRegressor, "bosngp": BOSNGPRegressor, "mggp": MGGPRegressor}
"""Registry of the SR estimators (conformance-tested in ``tests/test_common.py``)."""

__all__ = [
    "BOConfig", "BOResult", "BOSNGPRegressor", "COMPILE_NOTICE", "Candidate", "ESTIMATORS",
    "FitInterrupted", "InsufficientMemoryError", "MGGPConfig", "MGGPRegressor", "MGGPResult",
    "MultiOutputSR",
    "SNGPConfig", "SNGPRegressor", "SNGPResult", "SearchSpace", "TunedFeatures",
    "compile_message", "dimensionless_groups", "expression_dimension", "needs_compiling",
    "parse_unit", "pareto_indices", "run_bosngp", "run_mggp",
    "run_sngp", "stderr_console", "tune_constants", "tune_model", "while_compiling",
]
