"""Prior knowledge as constraints evaluated on synthetic constraint samples.

Each constraint generates its own samples in the training domain (some variables
pinned) and turns a model's predictions on them into violations; ``C_c`` is the RMSE
of all violations (Kubalik, Derner & Babuska 2021, Sec. 3.3).  The base class owns
the ritual (domain resolution, checks, sampling); each type fills two hooks:
``samples`` (where to evaluate) and ``violations`` (how far from satisfied), and says
in ``linear`` how its violations follow from the predictions: every violation is
``g = wp f(P) + wq f(Q) - c`` over one or two point sets, or its positive part for an
inequality.  That form is what lets a search evaluate ``C_c`` from cached feature values
and tune coefficients against the constraints by least squares.
"""

from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from symid.prior._features import evaluate_expression, expression_variables, parse_expression

if TYPE_CHECKING:
    import sympy

Domain = dict[str, tuple[float, float]]


def _check_known(names, variables, what: str) -> None:
    unknown = [n for n in names if n not in variables]
    if unknown:
        raise ValueError(f"{what} names unknown variable(s) {unknown}; the model's inputs are "
                         f"{list(variables)}")


@dataclass(frozen=True)
class Constraint:
    """Base: ``pinned`` values, an optional ``domain`` and ``n_samples`` samples."""

    pinned: dict = field(default_factory=dict)
    domain: dict = field(default_factory=dict)
    n_samples: int = 50

    @property
    def label(self) -> str:
        return type(self).__name__

    def variables_used(self) -> set[str]:
        return set(self.pinned) | set(self.domain)

    def check(self, variables) -> None:
        """Raise when the constraint names unknown variables or contradicts itself."""
        _check_known(self.variables_used(), variables, self.label)
        for name, value in self.pinned.items():
            lo, hi = self.domain.get(name, (-np.inf, np.inf))
            if not lo <= float(value) <= hi:
                raise ValueError(f"{self.label}: {name} is pinned to {value} outside its "
                                 f"domain [{lo}, {hi}]")
        if not (isinstance(self.n_samples, int | np.integer) and self.n_samples >= 1):
            raise ValueError(f"{self.label}: n_samples must be an integer >= 1, "
                             f"got {self.n_samples!r}")

    def points(self, variables, bounds: Domain, rng: np.random.Generator) -> np.ndarray:
        """``(n_samples, n_variables)`` samples: pinned values, the rest uniform."""
        self.check(variables)
        X = np.empty((self.n_samples, len(variables)))
        for j, name in enumerate(variables):
            if name in self.pinned:
                X[:, j] = float(self.pinned[name])
            else:
                lo, hi = self.domain.get(name, bounds[name])
                X[:, j] = rng.uniform(lo, hi, self.n_samples)
        return X

    def samples(self, variables, bounds: Domain, rng) -> dict:
        """Everything :meth:`violations` needs (the points and any reference values)."""
        return {"X": self.points(variables, bounds, rng)}

    def violations(self, predict, samples: dict, variables) -> np.ndarray:
        """Each sample's violation under ``predict`` (the hook every constraint implements)."""
        raise NotImplementedError(f"{self.label} does not define violations()")

    def linear(self, samples: dict, variables) -> Linear:
        """The violations as ``wp f(P) + wq f(Q) - c`` (the hook every constraint implements)."""
        raise NotImplementedError(f"{self.label} does not define linear()")


@dataclass(frozen=True)
class Linear:
    """One constraint's violations in linear form.

    ``g = wp * f(P) + wq * f(Q) - c`` per sample (``Q`` absent: ``wq = 0``); the
    violation is ``g``, or ``max(g, 0)`` when ``positive``.
    """

    P: np.ndarray
    Q: np.ndarray | None
    wp: np.ndarray
    wq: np.ndarray
    c: np.ndarray
    positive: bool

    @classmethod
    def single(cls, P, wp: float, c, positive: bool = False) -> Linear:
        n = len(P)
        return cls(P, None, np.full(n, float(wp)), np.zeros(n),
                   np.broadcast_to(np.asarray(c, dtype=float), (n,)).copy(), positive)


@dataclass(frozen=True)
class Invariant(Constraint):
    """The output equals the current value of ``variable`` (e.g. ``x_next = x`` at rest).

    Examples
    --------
    >>> Invariant("x", pinned={"vf": 0.0, "va": 0.0}).label
    'Invariant(x)'
    """

    variable: str = ""

    def __init__(self, variable: str, pinned=None, domain=None, n_samples: int = 50):
        object.__setattr__(self, "variable", variable)
        object.__setattr__(self, "pinned", dict(pinned or {}))
        object.__setattr__(self, "domain", dict(domain or {}))
        object.__setattr__(self, "n_samples", n_samples)

    @property
    def label(self) -> str:
        return f"Invariant({self.variable})"

    def variables_used(self) -> set[str]:
        return super().variables_used() | {self.variable}

    def violations(self, predict, samples, variables) -> np.ndarray:
        X = samples["X"]
        return predict(X) - X[:, list(variables).index(self.variable)]

    def linear(self, samples, variables) -> Linear:
        X = samples["X"]
        return Linear.single(X, 1.0, X[:, list(variables).index(self.variable)])


@dataclass(frozen=True)
class Equality(Constraint):
    """The output equals ``value`` at the pinned point(s) (unpinned variables sampled)."""

    value: float = 0.0

    def __init__(self, value: float, at=None, domain=None, n_samples: int = 1):
        object.__setattr__(self, "value", float(value))
        object.__setattr__(self, "pinned", dict(at or {}))
        object.__setattr__(self, "domain", dict(domain or {}))
        object.__setattr__(self, "n_samples", n_samples)

    @property
    def label(self) -> str:
        return f"Equality({self.value:g})"

    def violations(self, predict, samples, variables) -> np.ndarray:
        return predict(samples["X"]) - self.value

    def linear(self, samples, variables) -> Linear:
        return Linear.single(samples["X"], 1.0, self.value)


_OPS = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge}


def _bound_expression(bound):
    """None for a number; the parsed expression of a text bound (never evaluated)."""
    if isinstance(bound, int | float | np.number) and not isinstance(bound, bool):
        if not np.isfinite(float(bound)):
            raise ValueError(f"Inequality: bound must be finite, got {bound!r}")
        return None
    if not isinstance(bound, str):
        raise ValueError(f"Inequality: bound must be a number or an expression of the inputs "
                         f"(text), got {type(bound).__name__} {bound!r}"[:200])
    return parse_expression(bound, "Inequality bound")


@dataclass(frozen=True)
class Inequality(Constraint):
    """The output is ``<``, ``<=``, ``>`` or ``>=`` a value or an expression of the inputs."""

    op: str = "<="
    bound: float | str = 0.0
    if TYPE_CHECKING:  # set by __init__, not a field (not compared, shown or hashed)
        _bound_expr: sympy.Expr | None = None

    def __init__(self, op: str, bound, domain=None, pinned=None, n_samples: int = 50):
        if op not in _OPS:
            raise ValueError(f"Inequality: op must be one of {list(_OPS)}, got {op!r}")
        object.__setattr__(self, "op", op)
        object.__setattr__(self, "bound", bound)
        object.__setattr__(self, "pinned", dict(pinned or {}))
        object.__setattr__(self, "domain", dict(domain or {}))
        object.__setattr__(self, "n_samples", n_samples)
        object.__setattr__(self, "_bound_expr", _bound_expression(bound))

    @property
    def label(self) -> str:
        return f"Inequality({self.op} {self.bound})"

    def _bound_values(self, X, variables) -> np.ndarray:
        if self._bound_expr is None:
            return np.full(len(X), float(self.bound))
        return evaluate_expression(self._bound_expr, X, variables, what=self.label)

    def check(self, variables) -> None:
        super().check(variables)
        if self._bound_expr is not None:
            _check_known(expression_variables(self._bound_expr), variables, self.label)

    def violations(self, predict, samples, variables) -> np.ndarray:
        X = samples["X"]
        gap = predict(X) - self._bound_values(X, variables)
        return np.maximum(gap, 0.0) if self.op in ("<", "<=") else np.maximum(-gap, 0.0)

    def linear(self, samples, variables) -> Linear:
        X = samples["X"]
        bound = self._bound_values(X, variables)
        if self.op in ("<", "<="):
            return Linear.single(X, 1.0, bound, positive=True)
        return Linear.single(X, -1.0, -bound, positive=True)


@dataclass(frozen=True)
class Monotonic(Constraint):
    """Increasing (or decreasing) in ``variable``: checked on pairs of nearby samples.

    Each pair differs by ``step`` times the variable's range in that variable only.
    """

    variable: str = ""
    increasing: bool = True
    step: float = 0.01

    def __init__(self, variable: str, increasing: bool = True, domain=None, pinned=None,
                 n_samples: int = 50, step: float = 0.01):
        object.__setattr__(self, "variable", variable)
        object.__setattr__(self, "increasing", bool(increasing))
        object.__setattr__(self, "step", float(step))
        object.__setattr__(self, "pinned", dict(pinned or {}))
        object.__setattr__(self, "domain", dict(domain or {}))
        object.__setattr__(self, "n_samples", n_samples)

    @property
    def label(self) -> str:
        return f"Monotonic({self.variable}, {'increasing' if self.increasing else 'decreasing'})"

    def variables_used(self) -> set[str]:
        return super().variables_used() | {self.variable}

    def check(self, variables) -> None:
        super().check(variables)
        if self.variable in self.pinned:
            raise ValueError(f"{self.label}: {self.variable} cannot be pinned and varied")

    def samples(self, variables, bounds, rng) -> dict:
        X = self.points(variables, bounds, rng)
        j = list(variables).index(self.variable)
        lo, hi = self.domain.get(self.variable, bounds[self.variable])
        X2 = X.copy()
        X2[:, j] = np.minimum(X[:, j] + self.step * (hi - lo), hi)
        return {"X": X, "X2": X2}

    def violations(self, predict, samples, variables) -> np.ndarray:
        rise = predict(samples["X2"]) - predict(samples["X"])
        return np.maximum(-rise, 0.0) if self.increasing else np.maximum(rise, 0.0)

    def linear(self, samples, variables) -> Linear:
        n = len(samples["X"])
        sign = 1.0 if self.increasing else -1.0
        # increasing: violated by f(X) - f(X2) > 0
        return Linear(samples["X"], samples["X2"], np.full(n, sign), np.full(n, -sign),
                      np.zeros(n), True)


@dataclass(frozen=True)
class Symmetric(Constraint):
    """Even (``f(v) = f(-v)``) or odd (``f(-v) = -f(v)``) in ``variable`` about ``center``."""

    variable: str = ""
    kind: str = "even"
    center: float = 0.0

    def __init__(self, variable: str, kind: str = "even", center: float = 0.0, domain=None,
                 pinned=None, n_samples: int = 50):
        if kind not in ("even", "odd"):
            raise ValueError(f"Symmetric: kind must be 'even' or 'odd', got {kind!r}")
        object.__setattr__(self, "variable", variable)
        object.__setattr__(self, "kind", kind)
        object.__setattr__(self, "center", float(center))
        object.__setattr__(self, "pinned", dict(pinned or {}))
        object.__setattr__(self, "domain", dict(domain or {}))
        object.__setattr__(self, "n_samples", n_samples)

    @property
    def label(self) -> str:
        return f"Symmetric({self.variable}, {self.kind})"

    def variables_used(self) -> set[str]:
        return super().variables_used() | {self.variable}

    def samples(self, variables, bounds, rng) -> dict:
        X = self.points(variables, bounds, rng)
        j = list(variables).index(self.variable)
        mirror = X.copy()
        mirror[:, j] = 2.0 * self.center - X[:, j]
        return {"X": X, "mirror": mirror}

    def violations(self, predict, samples, variables) -> np.ndarray:
        a, b = predict(samples["X"]), predict(samples["mirror"])
        return a - b if self.kind == "even" else a + b

    def linear(self, samples, variables) -> Linear:
        n = len(samples["X"])
        wq = -1.0 if self.kind == "even" else 1.0
        return Linear(samples["X"], samples["mirror"], np.ones(n), np.full(n, wq), np.zeros(n),
                      False)
