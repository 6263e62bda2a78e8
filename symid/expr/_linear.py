"""Linear-in-parameters models ``b0 + sum_i b_i * F_i(x)``."""

from __future__ import annotations

import numbers
from typing import TYPE_CHECKING

import numpy as np
import sympy

from symid.expr._casadi import casadi_function
from symid.expr._diff import add, derivative, mul
from symid.expr._export import NumpyFunction, model_source
from symid.expr._honest import check_plan, plan_printing, plan_to_json, print_digits
from symid.expr._io import (
    get_mapping,
    get_number,
    get_numbers,
    get_string,
    get_strings,
    register_kind,
    write_json,
)
from symid.expr._jax import jax_function
from symid.expr._names import sanitize_names
from symid.expr._parse import parse
from symid.expr._tree import (
    Const,
    Expr,
    check_depth,
    compile_trees,
    distinct_nodes,
    substitute,
)

if TYPE_CHECKING:  # the class's sympy() method hides the module in its body
    from sympy import Expr as SympyExpr

DEBRIS_MAX = 1e-12


class LinearModel:
    """A model ``b0 + sum_i b_i * F_i(x)`` with analytic features ``F_i``.

    This is the form of every SR model in symid (Eq. (3) of Kubalik et al.,
    2021): nonlinear features found by the search, coefficients by least
    squares.

    Parameters
    ----------
    intercept : float
        ``b0``.
    coefficients : array-like of shape (n_features,)
        ``b_1 .. b_n``.
    features : sequence of Expr or str
        The feature trees ``F_i`` (text is parsed).
    variables : sequence of str
        Input variable names, in the column order ``predict`` expects.
    target : str, default="y"
        Name of the modelled quantity, used when printing.
    units : dict of str to str, optional
        Units of the variables and the target.
    metadata : dict, optional
        JSON-serialisable training information (settings, errors, timings).
    printing : dict, optional
        The printing plan chosen on the training rows by
        :func:`symid.expr.plan_printing` (terms the printed form may leave out,
        significant digits it needs); without one, no term with a nonzero
        coefficient is left out.

    Examples
    --------
    >>> m = LinearModel(0.0, [1.0, 0.05], ["x", "vf * cos(phi)"], ["x", "vf", "phi"],
    ...                 target="x_next")
    >>> print(m.to_string(precision=3))
    x_next = 0.05*vf*cos(phi) + x
    >>> float(m.predict([[1.0, 2.0, 0.0]])[0])
    1.1
    """

    def __init__(self, intercept, coefficients, features, variables, target="y",
                 units=None, metadata=None, printing=None):
        self.variables = tuple(str(v) for v in variables)
        self.features = tuple(
            check_depth(f, f"feature {i + 1}") if isinstance(f, Expr)
            else parse(str(f), self.variables, what=f"feature {i + 1}")
            for i, f in enumerate(features)
        )
        self.coefficients = np.asarray(coefficients, dtype=float).reshape(-1)
        if self.coefficients.shape[0] != len(self.features):
            raise ValueError(
                f"{len(self.features)} features but {self.coefficients.shape[0]} coefficients"
            )
        if not isinstance(intercept, numbers.Real):
            intercept = float(np.asarray(intercept).reshape(()))
        self.intercept = float(intercept)
        self.target = str(target)
        self.units = dict(units) if units else None
        self.metadata = dict(metadata) if metadata else {}
        self._plan_rows = None
        self.printing = printing
        self._program = None
        self._gradient = None

    # ---------------------------------------------------------------- basics
    @property
    def printing(self) -> dict | None:
        """The printing plan (see :func:`symid.expr.plan_printing`), or None.

        A plan deferred with ``plan_printing(..., lazy=True)`` is chosen here, on first use.
        """
        if self._printing is None and self._plan_rows is not None:
            X, y = self._plan_rows
            self._plan_rows = None
            plan_printing(self, X, y)
        return self._printing

    @printing.setter
    def printing(self, plan: dict | None) -> None:
        self._printing = check_plan(plan, len(self.features))

    @property
    def n_features(self) -> int:
        """Number of features (without the intercept)."""
        return len(self.features)

    @property
    def complexity(self) -> int:
        """Total number of nodes of the feature trees."""
        return int(sum(f.size for f in self.features))

    def __repr__(self) -> str:
        return f"LinearModel({self.to_string(precision=6)!r})"

    def __str__(self) -> str:
        return self.to_string(precision=6)

    def to_string(self, precision: int | None = 6, lhs: bool = True) -> str:
        """Readable equation, e.g. ``"x_next = x + 0.05*vf*cos(phi)"``.

        The text is SymPy's rendering of :meth:`sympy` with ``precision``
        significant digits (``None`` keeps full precision).  A fitted model prints
        more digits when ``precision`` cannot carry it within ``1e-5`` of the target's
        range on its training rows, and leaves out only terms that small there (its
        :attr:`printing` plan).
        """
        text = sympy.sstr(self._rounded(precision), full_prec=False)
        return f"{self.target} = {text}" if lhs else text

    # ------------------------------------------------------------ numerics
    def predict(self, X) -> np.ndarray:
        """Evaluate the model.

        Parameters
        ----------
        X : array-like of shape (n_samples, n_variables) or DataFrame
            Columns in the order of ``variables``; a DataFrame is matched by
            column name.

        Returns
        -------
        ndarray of shape (n_samples,)
        """
        X = self._as_matrix(X)
        out = np.full(X.shape[0], self.intercept)
        if self.features:
            if self._program is None:
                self._program = compile_trees(self.features, self.variables)
            out += self.coefficients @ self._program.evaluate(X)
        return out

    def feature_values(self, X) -> np.ndarray:
        """Values of each feature, shape ``(n_samples, n_features)``."""
        X = self._as_matrix(X)
        if not self.features:
            return np.empty((X.shape[0], 0))
        if self._program is None:
            self._program = compile_trees(self.features, self.variables)
        return self._program.evaluate(X).T

    def gradient(self, X) -> np.ndarray:
        """Exact partial derivatives ``d model / d v`` of every variable ``v`` at each row.

        The derivative trees of the features (:func:`symid.expr.derivative`) run in
        the compiled evaluator, so a gradient costs about as much as a prediction.

        Returns
        -------
        ndarray of shape (n_samples, n_variables)
        """
        X = self._as_matrix(X)
        if self._gradient is None:
            self._gradient = compile_trees(self.gradient_trees(), self.variables)
        return self._gradient.evaluate(X).T

    def gradient_trees(self) -> list[Expr]:
        """``d model / d v`` as one expression tree per variable (in ``variables`` order)."""
        trees = []
        for v in self.variables:
            total: Expr = Const(0.0)
            for b, f in zip(self.coefficients, self.features, strict=True):
                total = add(total, mul(Const(float(b)), derivative(f, v)))
            trees.append(total)
        return trees

    def _as_matrix(self, X) -> np.ndarray:
        if hasattr(X, "columns"):
            X = X[self._columns_of(X)].to_numpy(dtype=float)
        X = np.asarray(X, dtype=float)
        if X.ndim == 1:
            X = X.reshape(1, -1) if X.shape[0] == len(self.variables) else X.reshape(-1, 1)
        if X.ndim != 2 or X.shape[1] != len(self.variables):
            raise ValueError(
                f"X must have shape (n_samples, {len(self.variables)}) for variables "
                f"{list(self.variables)}, got {X.shape}"
            )
        return X

    def _columns_of(self, frame) -> list:
        """The frame's columns for the model's variables, by name or by sanitised name."""
        columns = list(frame.columns)
        by_name = {str(c): c for c in columns}
        by_name.update({s: c for s, c in zip(sanitize_names(columns), columns, strict=True)
                        if s not in by_name})
        missing = [v for v in self.variables if v not in by_name]
        if missing:
            raise ValueError(f"the data lack the model's variable column(s) {missing}; "
                             f"columns are {[str(c) for c in columns]}")
        return [by_name[v] for v in self.variables]

    # -------------------------------------------------------------- export
    def sympy(self) -> sympy.Expr:
        """The model as one SymPy expression over real symbols named like the variables."""
        symbols = {v: sympy.Symbol(v, real=True) for v in self.variables}
        expr = sympy.Float(self.intercept)
        for b, f in zip(self.coefficients, self.features, strict=True):
            expr = expr + sympy.Float(float(b)) * f.sympy(symbols)
        return expr

    def _rounded(self, precision: int | None) -> SympyExpr:
        if precision is None:
            return self.sympy()
        plan = self.printing
        digits = print_digits(plan, precision)
        omit = set(plan["omit"]) if plan else set()
        symbols = {v: sympy.Symbol(v, real=True) for v in self.variables}
        expr = sympy.Float(self.intercept)
        for i, (b, f) in enumerate(zip(self.coefficients, self.features, strict=True)):
            if i not in omit:
                expr = expr + sympy.Float(float(b)) * f.sympy(symbols)
        floats = expr.atoms(sympy.Float)
        largest = max((abs(float(f)) for f in floats), default=0.0)
        # a number 1e-12 times the largest one is rounding debris (0.025 - 0.025); the
        # absolute cap keeps an ill-conditioned model (coefficients of 1e15 on tiny
        # features) from printing without its ordinary terms.  With a plan, zeroing it
        # was checked on the training rows; without one, the model's own coefficients
        # and constants are never zeroed (their scale is unknown)
        negligible = min(largest * 10.0 ** -(digits + 6), DEBRIS_MAX)
        if plan is not None and not plan["debris"]:
            negligible = -1.0
        kept = self._own_numbers() if plan is None else set()
        expr = expr.xreplace({f: (sympy.Integer(0) if abs(float(f)) <= negligible
                                  and abs(float(f)) not in kept
                                  else sympy.Float(float(f), digits)) for f in floats})
        return _simplify_unit_floats(expr, digits)

    def _own_numbers(self) -> set[float]:
        """Magnitudes of the coefficients and of the feature trees' constants."""
        own = {abs(float(b)) for b in self.coefficients}
        for f in self.features:
            own.update(abs(c.value) for c in distinct_nodes(f) if isinstance(c, Const))
        return own

    def substituted(self, variables, mapping: dict[str, Expr]) -> LinearModel:
        """The same model over ``variables``, each variable named in ``mapping`` replaced
        by its tree in every feature (:func:`symid.expr.substitute`); the constants, the
        metadata and the printing plan (its terms are the same) are kept."""
        return LinearModel(self.intercept, self.coefficients,
                           [substitute(f, mapping) for f in self.features], variables,
                           target=self.target, metadata=self.metadata, printing=self.printing)

    def to_numpy(self):
        """The model as a plain NumPy callable ``f(X) -> y`` (see
        :class:`symid.expr.NumpyFunction`)."""
        return NumpyFunction(self)

    def to_source(self, language: str = "python", name: str | None = None) -> str:
        """Self-contained source of a function computing :meth:`predict`: ``"python"``
        (NumPy, vectorised over rows) or ``"c"`` (C99, one sample); see
        :func:`symid.expr.model_source`."""
        return model_source(self, language, name)

    def to_casadi(self, name: str | None = None):
        """The model as a ``casadi.Function`` ``NAME(z) -> y`` (see
        :func:`symid.expr.casadi_function`; needs the ``export`` extra)."""
        return casadi_function(self, name)

    def to_jax(self):
        """The model as a JAX function ``f(z) -> y`` of one sample or rows, jit-able and
        differentiable (see :class:`symid.expr.JaxFunction`; needs ``jax``)."""
        return jax_function(self)

    def latex(self, precision: int | None = 6) -> str:
        """LaTeX of the model (right-hand side)."""
        return sympy.latex(self._rounded(precision))

    def to_dict(self) -> dict:
        """JSON-ready description (expressions as text, numbers as numbers)."""
        return {
            "target": self.target,
            "variables": list(self.variables),
            "units": self.units,
            "intercept": self.intercept,
            "coefficients": [float(c) for c in self.coefficients],
            "features": [f.to_string() for f in self.features],
            "equation": self.to_string(precision=6),
            "metadata": self.metadata,
            "printing": plan_to_json(self.printing),
        }

    @classmethod
    def from_dict(cls, data: dict, where: str = "") -> LinearModel:
        """Inverse of :meth:`to_dict`, checked: finite numbers, lists of names and
        expressions; an error names the key (prefixed by ``where``, its path in a file)."""
        features = get_strings(data, "features", where)
        coefficients = get_numbers(data, "coefficients", where)
        if len(coefficients) != len(features):
            raise ValueError(f"{where}coefficients has {len(coefficients)} number(s) but "
                             f"{where}features has {len(features)} feature(s)")
        return cls(get_number(data, "intercept", where), coefficients, features,
                   get_strings(data, "variables", where),
                   target=get_string(data, "target", where, "y"),
                   units=get_mapping(data, "units", where, None),
                   metadata=get_mapping(data, "metadata", where, None),
                   printing=check_plan(data.get("printing"), len(features), where))

    def save(self, path) -> None:
        """Write the model to a JSON file (read it back with :func:`symid.load`)."""
        write_json(path, "LinearModel", self.to_dict())


def _simplify_unit_floats(expr: sympy.Expr, precision: int) -> sympy.Expr:
    """Print ``1.0*x`` as ``x`` and ``-1.0*x`` as ``-x`` (to the printed precision)."""
    tol = 0.5 * 10.0 ** (1 - precision)
    reps = {}
    for f in expr.atoms(sympy.Float):
        if abs(float(f) - 1.0) <= tol:
            reps[f] = sympy.Integer(1)
        elif abs(float(f) + 1.0) <= tol:
            reps[f] = sympy.Integer(-1)
    return expr.xreplace(reps) if reps else expr


register_kind("LinearModel", LinearModel.from_dict)
