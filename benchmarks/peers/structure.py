"""Scores of a model on a noisy problem: its additive terms and whether it has the true
structure.

On noisy or measured data no learner recovers the true *coefficients*, so the exact
(SRBench) solution is the wrong measure there.  A model *has the true structure* when it
is ``c0 + sum_j c_j t_j`` over exactly the true additive terms ``t_j``, every ``c_j`` non
zero, whatever the coefficients: the coefficients are taken from the model itself (least
squares of the model's values on ``1, t_1 .. t_k`` at the test rows), and the model must
then be a symbolic solution (:func:`symid.metrics.symbolic_solution`, 3 significant
digits, a constant offset or factor allowed) of that combination.  A missing term (its
fitted share of the model's spread below :data:`PRESENT`), a spurious one or a changed
inner constant (``cos(0.998*phi)`` for ``cos(phi)``, at 3 digits) makes it not.
"""

from __future__ import annotations

import numpy as np
import sympy

from symid.metrics import symbolic_solution

#: smallest share of the model's RMS spread a true term must carry to count as present
PRESENT = 1e-6


def _symbols(variables):
    return {v: sympy.Symbol(v, real=True) for v in variables}


def _parse(text, variables) -> sympy.Expr:
    return sympy.sympify(str(text), locals=_symbols(variables))


def additive_terms(features, variables) -> list[sympy.Expr]:
    """The distinct additive terms of ``features``, numeric factors dropped
    (``"a*x + sin(y)"`` gives ``x`` and ``sin(y)``)."""
    out = []
    for text in features:
        for arg in sympy.Add.make_args(_parse(text, variables)):
            term = arg.as_coeff_Mul()[1]
            if term.free_symbols and term not in out:
                out.append(term)
    return out


def n_terms(model, variables) -> int:
    """Non-constant additive terms of a model after distributing its top-level products
    over sums (``2*(x + y) + 1`` has two)."""
    expr = sympy.expand(_parse(model, variables), deep=False, power_exp=False,
                        power_base=False, log=False, multinomial=False)
    return sum(1 for arg in sympy.Add.make_args(expr) if arg.free_symbols)


def _values(expr, variables, X) -> np.ndarray:
    syms = _symbols(variables)
    fn = sympy.lambdify([syms[v] for v in variables], expr, "numpy")
    with np.errstate(all="ignore"):
        out = fn(*np.asarray(X, dtype=float).T)
    return np.broadcast_to(np.asarray(out, dtype=float), (len(X),)).copy()


def structure_solution(model, structure, variables, X, r2: float) -> bool:
    """Whether ``model`` is a combination of exactly the additive terms of the true
    ``structure`` (feature texts over ``variables``), judged on the rows ``X``."""
    m = _parse(model, variables)
    terms = additive_terms(structure, variables)
    values = _values(m, variables, X)
    T = np.column_stack([np.ones(len(X))] + [_values(t, variables, X) for t in terms])
    if not (np.all(np.isfinite(values)) and np.all(np.isfinite(T))):
        return False
    coef = np.linalg.lstsq(T, values, rcond=None)[0]
    spread = float(np.sqrt(np.mean((values - values.mean()) ** 2)))
    shares = np.abs(coef[1:]) * np.sqrt(np.mean(T[:, 1:] ** 2, axis=0))
    if spread == 0.0 or np.any(shares <= PRESENT * spread):
        return False
    candidate = sympy.Float(coef[0]) + sympy.Add(
        *[sympy.Float(c) * t for c, t in zip(coef[1:], terms, strict=True)])
    return bool(symbolic_solution(m, candidate, r2, variables=variables))
