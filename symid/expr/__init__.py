"""Expressions: the function set, expression trees and linear-in-parameters models.

The engines' compiled building blocks are public submodules: :mod:`symid.expr.opcodes`
(the opcode of every function and terminal) and :mod:`symid.expr.kernels` (the one numeric
definition of every opcode, node programs); ``interval_op`` and ``unsafe_trees`` are the
interval arithmetic of the domain checks.
"""

from symid.expr._jit_cache import ensure_fresh_cache

ensure_fresh_cache()

# ruff: noqa: E402 -- the cache check must run before any kernel module is imported

from symid.expr._backend import integrate_step
from symid.expr._casadi import casadi_expression, casadi_function
from symid.expr._diff import derivative
from symid.expr._domain import (
    MARGIN as DOMAIN_MARGIN,
)
from symid.expr._domain import (
    feature_safe,
    interval_op,
    model_safe,
    training_box,
    unsafe_features,
    unsafe_trees,
)
from symid.expr._export import (
    C_PRELUDE,
    LANGUAGES,
    PYTHON_PRELUDE,
    NumpyFunction,
    comment_safe,
    identifier,
    model_source,
)
from symid.expr._functions import (
    BY_OPCODE,
    DEFAULT_FUNCTIONS,
    DIV_EPS,
    EXP_MAX,
    FUNCTIONS,
    Function,
    get_function,
    resolve_functions,
)
from symid.expr._honest import plan_printing, printing_error
from symid.expr._io import check_keys, get_mapping, get_strings, load, register_kind, write_json
from symid.expr._jax import JaxFunction, jax_expression, jax_function
from symid.expr._linear import LinearModel
from symid.expr._names import sanitize_names
from symid.expr._parse import MAX_DEPTH, MAX_LENGTH, parse, parse_sympy
from symid.expr._plain import plain_values, resolve_abs
from symid.expr._tree import (
    Call,
    Const,
    Expr,
    Program,
    Var,
    check_depth,
    compile_trees,
    distinct_nodes,
    substitute,
    tree_from_nodes,
)

__all__ = [
    "C_PRELUDE",
    "JaxFunction",
    "casadi_expression",
    "casadi_function",
    "integrate_step",
    "jax_expression",
    "jax_function",
    "LANGUAGES",
    "PYTHON_PRELUDE",
    "comment_safe",
    "NumpyFunction",
    "identifier",
    "model_source",
    "BY_OPCODE",
    "DOMAIN_MARGIN",
    "interval_op",
    "unsafe_trees",
    "check_keys",
    "derivative",
    "distinct_nodes",
    "get_mapping",
    "get_strings",
    "feature_safe",
    "model_safe",
    "training_box",
    "unsafe_features",
    "write_json",
    "DEFAULT_FUNCTIONS",
    "DIV_EPS",
    "EXP_MAX",
    "FUNCTIONS",
    "Call",
    "Const",
    "Expr",
    "Function",
    "LinearModel",
    "MAX_DEPTH",
    "MAX_LENGTH",
    "Program",
    "Var",
    "check_depth",
    "compile_trees",
    "get_function",
    "load",
    "parse",
    "parse_sympy",
    "plain_values",
    "resolve_abs",
    "plan_printing",
    "printing_error",
    "register_kind",
    "resolve_functions",
    "sanitize_names",
    "substitute",
    "tree_from_nodes",
]
