"""``PriorKnowledge``: a set of constraints, their samples and the violation ``C_c``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.prior._constraints import Constraint


@dataclass(frozen=True)
class ConstraintSamples:
    """Constraint samples drawn for one model's input variables (one entry per constraint)."""

    variables: tuple[str, ...]
    constraints: tuple[Constraint, ...]
    samples: tuple[dict, ...]

    @property
    def n_samples(self) -> int:
        return int(sum(len(s["X"]) for s in self.samples))

    def violations(self, predict) -> np.ndarray:
        """Every sample's violation under ``predict(X) -> y`` (0 where satisfied)."""
        parts = [c.violations(predict, s, self.variables)
                 for c, s in zip(self.constraints, self.samples, strict=True)]
        return np.concatenate(parts) if parts else np.zeros(0)

    def violation(self, predict) -> float:
        """``C_c``: the RMSE of the violations (Kubalik et al. 2021, Sec. 3.3)."""
        v = self.violations(predict)
        if v.size == 0:
            return 0.0
        with np.errstate(all="ignore"):
            value = float(np.sqrt(np.mean(np.square(v))))
        return value if np.isfinite(value) else float("inf")

    def linear(self) -> StackedConstraints:
        """Every constraint's linear form stacked over one array of evaluation points."""
        blocks, rows = [], 0
        p, q, wp, wq, c, positive = [], [], [], [], [], []
        for constraint, samples in zip(self.constraints, self.samples, strict=True):
            lin = constraint.linear(samples, self.variables)
            n = len(lin.P)
            blocks.append(lin.P)
            p.append(rows + np.arange(n))
            rows += n
            if lin.Q is None:
                q.append(np.full(n, -1))
            else:
                blocks.append(lin.Q)
                q.append(rows + np.arange(n))
                rows += n
            wp.append(lin.wp)
            wq.append(lin.wq)
            c.append(lin.c)
            positive.append(np.full(n, lin.positive))
        if not blocks:
            empty = np.zeros(0)
            return StackedConstraints(np.zeros((0, len(self.variables))), empty.astype(np.int64),
                                      empty.astype(np.int64), empty, empty, empty,
                                      empty.astype(bool))
        cat = np.concatenate
        return StackedConstraints(np.vstack(blocks), cat(p).astype(np.int64),
                                  cat(q).astype(np.int64), cat(wp), cat(wq), cat(c),
                                  cat(positive))

    def per_constraint(self, predict) -> dict[str, float]:
        """``C_c`` of each constraint alone, by label."""
        return {c.label: float(np.sqrt(np.mean(np.square(c.violations(predict, s,
                                                                       self.variables)))))
                for c, s in zip(self.constraints, self.samples, strict=True)}


@dataclass(frozen=True)
class StackedConstraints:
    """All constraint samples in linear form over one point array.

    Violation ``i`` is ``g_i = wp[i] f(points[p[i]]) + wq[i] f(points[q[i]]) - c[i]``
    (``q[i] = -1``: no second point), or ``max(g_i, 0)`` where ``positive[i]``.
    """

    points: np.ndarray
    p: np.ndarray
    q: np.ndarray
    wp: np.ndarray
    wq: np.ndarray
    c: np.ndarray
    positive: np.ndarray

    @property
    def n_samples(self) -> int:
        return int(self.p.shape[0])

    def violations(self, values: np.ndarray) -> np.ndarray:
        """Violations given the model's predictions ``values`` at ``points``."""
        second = np.where(self.q >= 0, values[np.maximum(self.q, 0)], 0.0)
        g = self.wp * values[self.p] + self.wq * second - self.c
        return np.where(self.positive, np.maximum(g, 0.0), g)


class PriorKnowledge:
    """What a user knows about the sought model, as constraints.

    Parameters
    ----------
    constraints : sequence of Constraint
    domain : dict of str to (float, float), optional
        Sampling ranges of variables that a constraint leaves free; unlisted
        variables use the training data's bounds.

    Examples
    --------
    >>> import numpy as np
    >>> from symid.prior import Invariant
    >>> pk = PriorKnowledge([Invariant("x", pinned={"vf": 0.0})])
    >>> cs = pk.samples(["x", "vf"], {"x": (-1, 1), "vf": (0, 1)}, seed=0)
    >>> cs.violation(lambda X: X[:, 0] + 0.05 * X[:, 1])      # x_next = x + 0.05 vf
    0.0
    """

    def __init__(self, constraints, domain=None):
        self.constraints = tuple(constraints)
        bad = [c for c in self.constraints if not isinstance(c, Constraint)]
        if bad:
            raise TypeError(f"PriorKnowledge takes constraints (Invariant, Equality, ...), got "
                            f"{type(bad[0]).__name__}")
        self.domain = dict(domain or {})

    def __repr__(self) -> str:
        return f"PriorKnowledge([{', '.join(c.label for c in self.constraints)}])"

    def __len__(self) -> int:
        return len(self.constraints)

    def check(self, variables) -> None:
        """Every constraint names only ``variables`` and is consistent."""
        unknown = [v for v in self.domain if v not in variables]
        if unknown:
            raise ValueError(f"PriorKnowledge domain names unknown variable(s) {unknown}; the "
                             f"model's inputs are {list(variables)}")
        for c in self.constraints:
            c.check(variables)

    def samples(self, variables, bounds, seed=None) -> ConstraintSamples:
        """Draw every constraint's samples.

        Parameters
        ----------
        variables : sequence of str
            The model's inputs, in column order.
        bounds : dict of str to (float, float)
            Data bounds, used for variables without a given domain.
        seed : int or numpy Generator, optional
        """
        variables = tuple(variables)
        self.check(variables)
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        merged = {v: tuple(self.domain.get(v, bounds[v])) for v in variables}
        return ConstraintSamples(variables, self.constraints,
                                 tuple(c.samples(variables, merged, rng)
                                       for c in self.constraints))


def data_bounds(X, variables) -> dict[str, tuple[float, float]]:
    """``{variable: (min, max)}`` of the columns of ``X``."""
    X = np.asarray(X, dtype=float)
    return {v: (float(np.min(X[:, j])), float(np.max(X[:, j])))
            for j, v in enumerate(variables)}
