"""Models as code that runs without symid: a NumPy callable, Python source and C99 source.

*Ours*, written from symid's own trees rather than through SymPy's code printers: SymPy's
form of a model drops the protections the models are fitted and predicted with (division
by ``|b| < DIV_EPS`` is 1, ``exp`` saturates at ``EXP_MAX``, ``log`` and ``sqrt`` take the
absolute value, ``log(0)`` is 0), and exported code must compute what ``predict`` computes.
Each distinct node of the features becomes one temporary (shared subtrees once, any depth
without recursion), in the order :func:`~symid.expr.distinct_nodes` gives.

Variable and function names are the user's and are never trusted as code: the generated
function reads its inputs by position (``x[j]`` in C, ``X[:, j]`` in Python), its name is
reduced to an identifier, and the variable names appear only in comments, escaped.
"""

from __future__ import annotations

import json
import keyword
import re

import numpy as np

from symid.expr._functions import DIV_EPS, EXP_MAX, FUNCTIONS
from symid.expr._tree import Call, Const, Var, distinct_nodes

LANGUAGES = ("python", "c")
"""The languages :func:`model_source` writes."""

_C_KEYWORDS = frozenset(
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary".split())

_PY_CODE = {"+": "{0} + {1}", "-": "{0} - {1}", "*": "{0} * {1}", "/": "_div({0}, {1})",
            "square": "{0} * {0}", "cube": "{0} * {0} * {0}", "sin": "np.sin({0})",
            "cos": "np.cos({0})", "tan": "np.tan({0})", "sign": "_sign({0})",
            "exp": "np.exp(np.minimum({0}, EXP_MAX))", "log": "_log({0})",
            "sqrt": "np.sqrt(np.abs({0}))", "tanh": "np.tanh({0})"}

_C_CODE = {"+": "{0} + {1}", "-": "{0} - {1}", "*": "{0} * {1}", "/": "symid_div({0}, {1})",
           "square": "{0} * {0}", "cube": "{0} * {0} * {0}", "sin": "sin({0})",
           "cos": "cos({0})", "tan": "tan({0})", "sign": "symid_sign({0})",
           "exp": "exp(fmin({0}, SYMID_EXP_MAX))", "log": "symid_log({0})",
           "sqrt": "sqrt(fabs({0}))", "tanh": "tanh({0})"}

assert set(_PY_CODE) == set(FUNCTIONS) == set(_C_CODE)   # every function has its code

PYTHON_PRELUDE = f'''import numpy as np

DIV_EPS = {DIV_EPS!r}
EXP_MAX = {EXP_MAX!r}


def _div(a, b):
    ok = np.abs(b) >= DIV_EPS
    return np.where(ok, a / np.where(ok, b, 1.0), 1.0)


def _log(a):
    v = np.abs(a)
    return np.where(v != 0.0, np.log(np.where(v != 0.0, v, 1.0)), 0.0)


def _sign(a):
    return np.where(a > 0.0, 1.0, np.where(a < 0.0, -1.0, 0.0))
'''
"""What every exported Python function needs: NumPy and the protected operations."""

C_PRELUDE = f'''#include <math.h>

#ifndef SYMID_HELPERS
#define SYMID_HELPERS
#define SYMID_DIV_EPS {DIV_EPS!r}
#define SYMID_EXP_MAX {EXP_MAX!r}
static double symid_div(double a, double b) {{ return fabs(b) >= SYMID_DIV_EPS ? a / b : 1.0; }}
static double symid_log(double a) {{ double v = fabs(a); return v != 0.0 ? log(v) : 0.0; }}
static double symid_sign(double a) {{ return a > 0.0 ? 1.0 : (a < 0.0 ? -1.0 : 0.0); }}
#endif
'''
"""What every exported C function needs (guarded by ``SYMID_HELPERS``, so several
models can share one file)."""


_C_TAKEN = _C_KEYWORDS | frozenset(
    "sin cos tan exp log sqrt fabs fmin fmod tanh symid_div symid_log symid_sign".split())
"""What an exported C function may not be called: C's keywords, the ``math.h`` functions
the code calls and the helpers of :data:`C_PRELUDE`."""

_PY_TAKEN = frozenset(keyword.kwlist) | {"np", "DIV_EPS", "EXP_MAX", "_div", "_log", "_sign"}
"""What an exported Python function may not be called: keywords and the names of
:data:`PYTHON_PRELUDE`."""


def identifier(name: str, language: str = "python") -> str:
    """``name`` reduced to an identifier of ``language`` (letters, digits and ``_``; a
    keyword, a name the exported code uses itself or a leading digit gets a prefix)."""
    ident = re.sub(r"\W", "_", str(name), flags=re.ASCII) or "model"
    taken = _C_TAKEN if language == "c" else _PY_TAKEN
    if ident[0].isdigit() or ident in taken:
        ident = "f_" + ident
    return ident


def comment_safe(text: str) -> str:
    """``text`` safe inside a comment of either language (one line, no ``*/``)."""
    return json.dumps(str(text))[1:-1].replace("*/", "* /")


def _number(value: float, language: str) -> str:
    """A float exactly as written (17 significant digits); non-finite values spelled out."""
    v = float(value)
    if np.isfinite(v):
        text = repr(v)
        return f"({text})" if v < 0 else text
    if language == "c":
        return "NAN" if np.isnan(v) else ("INFINITY" if v > 0 else "(-INFINITY)")
    return "np.nan" if np.isnan(v) else ("np.inf" if v > 0 else "(-np.inf)")


def _statements(model, language: str) -> tuple[list[str], str]:
    """Assignments of every distinct feature node to a temporary, and the output's
    expression ``b0 + sum b_i * t_i``."""
    code = _C_CODE if language == "c" else _PY_CODE
    column = {v: j for j, v in enumerate(model.variables)}
    names: dict[int, str] = {}
    lines: list[str] = []
    nodes = []
    for feature in model.features:
        nodes.extend(distinct_nodes(feature))
    for node in nodes:
        if id(node) in names:
            continue
        if isinstance(node, Var):
            names[id(node)] = f"x[{column[node.name]}]" if language == "c" else \
                f"X[:, {column[node.name]}]"
        elif isinstance(node, Const):
            names[id(node)] = _number(node.value, language)
        elif isinstance(node, Call):
            temp = f"t{len(lines)}"
            value = code[node.function].format(*(names[id(a)] for a in node.args))
            lines.append(f"double {temp} = {value};" if language == "c" else
                         f"{temp} = {value}")
            names[id(node)] = temp
    terms = [_number(model.intercept, language)]
    for b, feature in zip(model.coefficients, model.features, strict=True):
        term = names[id(feature)]
        if language == "python" and not isinstance(feature, Call):
            term = f"({term})"
        terms.append(f"{_number(b, language)} * {term}")
    return lines, " + ".join(terms)


def model_source(model, language: str = "python", name: str | None = None,
                 helpers: bool = True) -> str:
    """Self-contained source of a function computing ``model.predict``.

    Parameters
    ----------
    model : LinearModel
    language : {"python", "c"}
        ``"python"``: ``def NAME(X)`` on an array of shape ``(n_samples, n_variables)``,
        NumPy only, returning shape ``(n_samples,)``.  ``"c"``: a C99 function
        ``double NAME(const double *x)`` of one sample (``x`` in the model's variable
        order), ``math.h`` only (link with ``-lm``).
    name : str, optional
        The function's name (reduced to an identifier); default the model's target.
    helpers : bool, default=True
        Start with the imports and the protected operations (several models in one file
        need them once; the C helpers are guarded by ``SYMID_HELPERS`` either way).

    Returns
    -------
    str
    """
    if language not in LANGUAGES:
        raise ValueError(f"language must be one of {list(LANGUAGES)}, got {language!r}")
    fname = identifier(name if name is not None else model.target, language)
    lines, output = _statements(model, language)
    order = ", ".join(comment_safe(v) for v in model.variables)
    if language == "c":
        body = "\n".join(f"    {line}" for line in lines)
        text = (f"/* {comment_safe(model.target)} of x = ({order}), one sample; generated by "
                f"symid */\ndouble {fname}(const double *x)\n{{\n"
                + (body + "\n" if body else "") + f"    return {output};\n}}\n")
        return (C_PRELUDE + "\n" if helpers else "") + text
    body = "".join(f"    {line}\n" for line in lines)
    text = (f"def {fname}(X):\n"
            f'    """{comment_safe(model.target)} of the columns ({order}) of X, shape '
            f'(n_samples, {len(model.variables)}); generated by symid."""\n'
            f"    X = np.asarray(X, dtype=float).reshape(-1, {len(model.variables)})\n"
            + body + f"    return np.broadcast_to({output}, X.shape[:1]).astype(float)\n")
    return (PYTHON_PRELUDE + "\n\n" if helpers else "") + text


class NumpyFunction:
    """A fitted model as a plain NumPy callable: ``f(X) -> y``, NumPy only at call time.

    The features' distinct nodes are evaluated in order with the function set's NumPy
    definitions (the protected ones included), no compiled kernels and no input checks:
    for embedding a model in code that should not depend on symid's machinery, or for
    calling it on a few rows at once.

    Parameters
    ----------
    model : LinearModel
    """

    def __init__(self, model):
        self.variables = tuple(model.variables)
        self.intercept = float(model.intercept)
        self.coefficients = np.array(model.coefficients, dtype=float)
        column = {v: j for j, v in enumerate(self.variables)}
        slot: dict[int, int] = {}
        steps: list[tuple] = []
        for feature in model.features:
            for node in distinct_nodes(feature):
                if id(node) in slot:
                    continue
                slot[id(node)] = len(steps)
                if isinstance(node, Var):
                    steps.append(("var", column[node.name]))
                elif isinstance(node, Const):
                    steps.append(("const", float(node.value)))
                else:
                    assert isinstance(node, Call)
                    steps.append(("call", FUNCTIONS[node.function].numpy,
                                  tuple(slot[id(a)] for a in node.args)))
        self._steps = tuple(steps)
        self._outputs = tuple(slot[id(f)] for f in model.features)

    def __call__(self, X) -> np.ndarray:
        X = np.asarray(X, dtype=float).reshape(-1, len(self.variables))
        values: list = []
        with np.errstate(all="ignore"):
            for step in self._steps:
                if step[0] == "var":
                    values.append(X[:, step[1]])
                elif step[0] == "const":
                    values.append(np.full(X.shape[0], step[1]))
                else:
                    values.append(step[1](*(values[k] for k in step[2])))
            y = np.full(X.shape[0], self.intercept)
            for b, k in zip(self.coefficients, self._outputs, strict=True):
                y = y + b * np.broadcast_to(values[k], y.shape)
        return y
