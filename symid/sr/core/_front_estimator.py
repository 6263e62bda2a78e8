"""What an SR estimator with an accuracy--complexity front offers: ``front_``,
``select`` and the candidate protocol of :mod:`symid.dynamics` (``candidates_``,
``use_candidate``)."""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd
from sklearn.utils.validation import check_is_fitted

from symid.expr import LinearModel, Var, plan_printing, training_box
from symid.sr.core._final import QUANTUM_REL
from symid.sr.core._front import build_front, front_row, split_rows

LINEAR_GROUP_MAX = 64
"""Most input variables for which the linear models on the raw variables (their
stepwise paths) join the front's candidates."""


class FrontMixin:
    """The front of a fit whose ``model_`` is one of its models (see :mod:`symid.sr.core._front`).

    The estimator provides ``validation_fraction``, ``random_state`` and
    ``_set_model(result, variables, target, X, y)``.
    """

    validation_fraction: float
    random_state: object
    model_: LinearModel

    if TYPE_CHECKING:
        def _set_model(self, result, variables, target, X, y) -> None: ...

    def _split(self, n_samples: int):
        """``(fit rows, held-out rows)`` of a fit on ``n_samples`` rows, or None."""
        return split_rows(n_samples, float(self.validation_fraction), self.random_state)

    def _set_front(self, found, variables, target, X, y, split, prior_trees,
                   max_terms: int, deadline=None, checked=()) -> None:
        """Build the front of the searches' results ``found`` (the first is the search
        at the parameters' size; all on the fit rows of ``split``) and install its chosen
        model (the first result's model itself without a split).  Features in
        ``checked`` were checked for safety by their maker (transformed-target searches)."""
        quantum = QUANTUM_REL * max(float(np.std(y)), 1e-300)
        result = found[0]
        groups = [tuple(r.features) + (tuple(getattr(r, "library", ())) if split else ())
                  for r in found]
        if split is not None and len(variables) <= LINEAR_GROUP_MAX:
            groups.append(tuple(Var(v) for v in variables))   # the linear models
        margin = getattr(self, "domain_margin", None)
        box = None if margin is None else training_box(X, margin)
        entries, chosen = build_front(groups, X, y, variables, split, set(prior_trees),
                                      quantum, self.random_state, max_terms,
                                      bool(getattr(self, "tune_constants", False)), box,
                                      getattr(self, "max_depth", None), deadline,
                                      bool(getattr(self, "round_constants", False)),
                                      frozenset(checked))
        if chosen is None:
            self._set_model(result, variables, target, X, y)
        else:
            e = entries[chosen]
            self._set_model(dataclasses.replace(
                result, features=e.features, coefficients=e.coefficients,
                intercept=e.intercept, rmse=e.train_rmse, complexity=e.complexity),
                variables, target, X, y)
        self._front_entries = entries
        self.front_models_ = [self.model_ if i == chosen else
                              self._front_model(e, variables, target, X, y)
                              for i, e in enumerate(entries)]
        self.selected_ = chosen
        self.n_validation_ = 0 if split is None else int(split[1].shape[0])

    def _front_model(self, entry, variables, target, X, y) -> LinearModel:
        meta = {**self.model_.metadata, "train_rmse": entry.train_rmse}
        model = LinearModel(entry.intercept, entry.coefficients, entry.features, variables,
                            target=target, metadata=meta)
        plan_printing(model, X, y, lazy=True)   # chosen when first printed
        return model

    @property
    def front_(self) -> pd.DataFrame:
        """The accuracy--complexity front: one row per model, by complexity.

        Columns ``n_terms``, ``complexity`` (nodes), ``train_rmse`` (all rows),
        ``val_rmse`` (held-out rows, coefficients fitted without them; NaN without a
        held-out split), ``equation`` and ``selected`` (the model ``predict`` uses).
        """
        check_is_fitted(self, "front_models_")
        rows = [{"n_terms": len(e.features), "complexity": e.complexity,
                 "train_rmse": e.train_rmse, "val_rmse": e.val_rmse,
                 "equation": m.to_string(precision=6), "selected": m is self.model_}
                for e, m in zip(self._front_entries, self.front_models_, strict=True)]
        return pd.DataFrame(rows, columns=["n_terms", "complexity", "train_rmse", "val_rmse",
                                           "equation", "selected"])

    @property
    def candidates_(self) -> list:
        """The models of the front with at least one term (the candidates
        :class:`symid.StateSpaceModel` and :class:`symid.NARXModel` choose from by
        simulation error: a constant is no model of a dynamic variable, and on a drifting
        plant its bounded error would beat every real model on a short free run); none
        when the fit kept the papers' rule (no held-out rows), whose model is the
        searched one."""
        check_is_fitted(self, "front_models_")
        return [self.front_models_[i] for i in self._candidate_rows()]

    def _candidate_rows(self) -> list[int]:
        if self.selected_ is None:
            return []
        rows = [i for i, m in enumerate(self.front_models_) if m.n_features > 0]
        return rows or list(range(len(self.front_models_)))

    def select(self, index: int):
        """Make model ``index`` of ``front_`` the one ``predict`` uses.

        Returns
        -------
        self
        """
        check_is_fitted(self, "front_models_")
        index = front_row(index, len(self.front_models_))
        model = self.front_models_[index]
        self.model_ = model
        self.selected_ = index
        self.equation_ = model.to_string(precision=6)
        self.complexity_ = model.complexity
        self.rmse_ = self._front_entries[index].train_rmse
        self.n_features_used_ = model.n_features
        return self

    def use_candidate(self, index: int):
        """Make ``candidates_[index]`` the model ``predict`` uses (the dynamic models'
        candidate protocol).

        Returns
        -------
        self
        """
        rows = self._candidate_rows()
        if isinstance(index, bool) or not isinstance(index, int | np.integer) or not (
                0 <= index < len(rows)):
            raise IndexError(f"candidate index {index!r} out of range: the fit has "
                             f"{len(rows)} candidates")
        return self.select(rows[int(index)])
