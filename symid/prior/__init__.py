"""Prior knowledge: constraints on the sought model, their samples and ``C_c``, prior features.

``Invariant``, ``Equality``, ``Inequality``, ``Monotonic`` and ``Symmetric`` state what
a model must satisfy; a ``PriorKnowledge`` set draws constraint samples in the training
domain and measures the violation ``C_c``; a ``PriorFeature`` is an expression placed in
every model.  Specs are written in Python or TOML (``load_prior``; ``load_target_priors``
when one file serves every state of a model, with ``target`` keys); the papers' specs ship
as ``turtlebot_prior``, ``drone_prior`` and ``magman_prior``.
"""

from symid.prior._constraints import (
    Constraint,
    Equality,
    Inequality,
    Invariant,
    Monotonic,
    Symmetric,
)
from symid.prior._features import PriorFeature, evaluate_expression
from symid.prior._knowledge import ConstraintSamples, PriorKnowledge, data_bounds
from symid.prior._papers import (
    PAPER_PRIORS,
    drone_prior,
    magman_prior,
    paper_prior,
    pendulum_prior,
    turtlebot_prior,
)
from symid.prior._spec import load_prior, load_target_priors, parse_prior, parse_target_priors

__all__ = [
    "PAPER_PRIORS", "Constraint", "ConstraintSamples", "Equality", "Inequality", "Invariant",
    "Monotonic", "PriorFeature", "PriorKnowledge", "Symmetric", "data_bounds", "drone_prior",
    "evaluate_expression", "load_prior", "load_target_priors", "magman_prior", "paper_prior",
    "parse_prior", "parse_target_priors", "pendulum_prior", "turtlebot_prior",
]
