"""SRBench's solution criteria: is a found model the true one, or only accurate?

:func:`symbolic_solution` is SRBench's *symbolic solution* test (the difference from
the true model is a constant, or the ratio a non-zero constant, once the model is
rounded and simplified), :func:`accuracy_solution` its *accuracy solution* test
(test R^2 > 0.999), and :func:`solution_metrics` the two together with the test
R^2 and the size of a model (La Cava et al., 2021).
"""

from symid.metrics._solution import (
    R2_ACCURACY,
    R2_SYMBOLIC,
    accuracy_solution,
    solution_metrics,
    symbolic_solution,
)
from symid.metrics._sympy_tools import expression_size

__all__ = ["R2_ACCURACY", "R2_SYMBOLIC", "accuracy_solution", "expression_size",
           "solution_metrics", "symbolic_solution"]
