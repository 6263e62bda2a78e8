"""What state-space and NARX models share: per-variable fitting, equations, JSON."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from sklearn.base import BaseEstimator, clone

from symid.data import Dataset, wrap_angle
from symid.dynamics._angle_encoding import decode, encoded_columns
from symid.dynamics._predictor import Predictor
from symid.dynamics._settings import check_meta
from symid.expr import check_keys, get_mapping, write_json
from symid.prior import PriorKnowledge
from symid.sr import SNGPRegressor


def default_regressor():
    """symid's default learner: an :class:`symid.SNGPRegressor` with default settings."""
    return SNGPRegressor()


def check_dataset(data, what: str = "data") -> Dataset:
    if not isinstance(data, Dataset):
        raise TypeError(f"{what} must be a symid.data.Dataset, got {type(data).__name__}; "
                        "build one with Dataset(frame, states=..., inputs=..., Ts=...)")
    return data


def resolve_priors(prior, modelled, columns) -> dict:
    """``{variable: PriorKnowledge or None}`` from a model's ``prior`` parameter.

    Parameters
    ----------
    prior : PriorKnowledge, dict of str to PriorKnowledge, or None
        One prior for every modelled variable, or one per variable (missing ones get none).
    modelled : sequence of str
    columns : dict of str to sequence of str
        Each variable's model inputs; every constraint must name only these.
    """
    if prior is None or isinstance(prior, PriorKnowledge):
        priors = dict.fromkeys(modelled, prior)
    elif isinstance(prior, Mapping):
        unknown = [k for k in prior if k not in modelled]
        if unknown:
            raise ValueError(f"prior names variable(s) {unknown} that are not modelled; "
                             f"modelled: {list(modelled)}")
        priors = {name: prior.get(name) for name in modelled}
    else:
        raise TypeError("prior must be a PriorKnowledge, a dict {variable: PriorKnowledge} or "
                        f"None, got {type(prior).__name__}")
    for name, pk in priors.items():
        if pk is not None and not isinstance(pk, PriorKnowledge):
            raise TypeError(f"prior[{name!r}] must be a PriorKnowledge, got {type(pk).__name__}")
        if pk is None:
            continue
        try:
            pk.check(list(columns[name]))
        except ValueError as exc:
            raise ValueError(f"prior of the model of {name!r}: {exc}") from None
    return priors


def takes_prior(regressor) -> bool:
    """Whether ``regressor`` has a ``prior`` parameter (e.g. :class:`symid.BOSNGPRegressor`)."""
    return "prior" in regressor.get_params(deep=False)


def offers_candidates(regressor) -> bool:
    """Whether ``regressor`` keeps candidate models (``candidates_`` and ``use_candidate``);
    an SR regressor under the papers' rule (``validation_fraction=0``) keeps one model."""
    if not callable(getattr(regressor, "use_candidate", None)):
        return False
    return getattr(regressor, "validation_fraction", None) != 0


class DynamicModelBase(BaseEstimator):
    """Shared ritual; subclasses say which variables they model and from which columns.

    A subclass supplies ``_setup(data)`` (check the settings against the data, set the
    fitted names, return ``{variable: its model's input columns}``), ``_data_columns()``
    (the columns validation data must have) and ``_regression_data(data)`` (the design
    matrix and the targets); ``symid.dynamics._fitting.fit_model`` does the rest.
    """

    def _base_regressor(self):
        return self.regressor if self.regressor is not None else default_regressor()

    def _fit_variables(self, X, Y, columns: dict[str, list[str]], params=None) -> None:
        """Fit one clone of ``regressor`` per target column of ``Y``.

        ``params`` maps a variable to the ``set_params`` keywords of its clone.
        """
        base = self._base_regressor()
        self.models_ = {}
        self.predictors_ = {}
        for name in Y.columns:
            est = clone(base)
            if (params or {}).get(name):
                est.set_params(**params[name])
            cols = columns[name]
            est.fit(X[encoded_columns(cols, self._encoding_of(cols))], Y[name].to_numpy())
            self.models_[name] = est
            self.predictors_[name] = self._predictor(est, cols)

    def _encoding_of(self, columns) -> dict[str, tuple[str, str]]:
        """The encoded angles among ``columns`` (``{angle: (sine, cosine) column}``, set
        by ``_setup``; see ``symid.dynamics._angle_encoding``)."""
        names = getattr(self, "_encoding", None) or {}
        return {a: pair for a, pair in names.items() if a in columns}

    def _predictor(self, estimator, columns, linear=None) -> Predictor:
        """The predictor over ``columns`` of ``estimator``'s fitted model (or of its
        candidate ``linear``), its expressions rewritten in the angles they encode."""
        names = self._encoding_of(columns)
        if linear is None and not names:
            return Predictor.from_estimator(estimator, columns)
        if linear is None:
            linear = estimator.model_
        return Predictor(decode(linear, columns, names) if names else linear, columns,
                         estimator)

    def _check_fitted(self) -> None:
        if not hasattr(self, "predictors_"):
            raise AttributeError(f"this {type(self).__name__} is not fitted yet; call fit(data) "
                                 "or load a saved model")

    def equations(self, precision: int | None = 6) -> dict[str, str]:
        """Each modelled variable's equation, e.g. ``{"x": "x_next = x + 0.05*vf*cos(phi)"}``."""
        self._check_fitted()
        return {name: p.equation(self._lhs(name), precision)
                for name, p in self.predictors_.items()}

    def latex(self, precision: int | None = 6) -> dict[str, str]:
        """LaTeX of each modelled variable's right-hand side."""
        self._check_fitted()
        return {name: p.latex(precision) for name, p in self.predictors_.items()}

    def _wrap(self, values: np.ndarray, names) -> np.ndarray:
        for j, name in enumerate(names):
            if name in self.angles_:
                values[..., j] = wrap_angle(values[..., j])
        return values

    def _error(self, pred: np.ndarray, true: np.ndarray, name: str) -> np.ndarray:
        err = np.asarray(pred, dtype=float) - np.asarray(true, dtype=float)
        return wrap_angle(err) if name in self.angles_ else err

    # ------------------------------------------------------------ persistence
    def save(self, path) -> None:
        """Write the fitted model as JSON (read it back with :func:`symid.load`)."""
        self._check_fitted()
        write_json(path, type(self).__name__, self.to_dict())

    def to_dict(self) -> dict:
        self._check_fitted()
        params = {k: v for k, v in self.get_params(deep=False).items()
                  if k not in ("regressor", "prior")}
        return {"params": params, "meta": self._meta(),
                "models": {n: p.to_dict() for n, p in self.predictors_.items()}}

    # the saved fitted attributes that hold names (subclasses), the modelled ones first
    _META_NAMES: tuple[str, ...] = ()

    @classmethod
    def from_dict(cls, data: dict):
        """Inverse of :meth:`to_dict`, checked: known ``params`` with valid values, known
        ``meta`` keys, and a model per modelled variable over known columns."""
        params = get_mapping(data, "params")
        check_keys(params, set(cls().get_params(deep=False)) - {"regressor", "prior"},
                   "params")
        model = cls(**params)
        model._check_settings("params.")
        meta = get_mapping(data, "meta")
        check_meta(meta, cls._META_NAMES)
        model._set_meta(meta)
        models = get_mapping(data, "models")
        model.predictors_ = {n: Predictor.from_dict(get_mapping(models, n, "models."),
                                                    f"models.{n}.") for n in models}
        model._check_predictors()
        model.models_ = {n: p.model for n, p in model.predictors_.items()}
        return model

    def _check_settings(self, where: str = "") -> None:
        """Raise a ``ValueError`` naming a setting with a bad value (subclasses)."""

    def _regressor_pool(self) -> tuple[str, ...]:
        """The columns a loaded variable's model may use (subclasses)."""
        return ()

    def _check_predictors(self) -> None:
        modelled = getattr(self, self._META_NAMES[0])
        pool = set(self._regressor_pool())
        for name, p in self.predictors_.items():
            if name not in modelled:
                raise ValueError(f"models.{name} is not a modelled variable "
                                 f"{list(modelled)} (meta.{self._META_NAMES[0]})")
            unknown = [c for c in p.columns if c not in pool]
            if unknown:
                raise ValueError(f"models.{name}.columns has unknown column(s) {unknown}; "
                                 f"known: {sorted(pool)}")

    def _meta(self) -> dict:
        return {k: list(v) if isinstance(v, tuple) else v for k, v in self._meta_items()}

    def _set_meta(self, meta: dict) -> None:
        for k, v in meta.items():
            setattr(self, k, tuple(v) if isinstance(v, list) else v)


def check_prior_use(regressor, priors: dict, validation, uses_validation: bool) -> None:
    """Refuse validation data or a prior that the regressor cannot use.

    ``uses_validation``: whether the fit has a use for validation data (selection
    among candidates, or the simulation-error refinement of a symbolic model).
    """
    name = type(regressor).__name__
    if validation is not None and not uses_validation:
        raise ValueError(f"validation data serve final model selection among a regressor's "
                         f"candidate models and judge a refinement, and {name} keeps none "
                         "(no use_candidate) and is not refined; fit without validation and "
                         "judge the model with rmse_sim(validation)")
    if validation is None and any(p is not None for p in priors.values()) and not takes_prior(
            regressor):
        raise ValueError(f"a prior is given but {name} has no 'prior' parameter; use a "
                         "regressor that takes prior knowledge (symid.BOSNGPRegressor), or "
                         "give validation data to a regressor that keeps candidate models to "
                         "use the prior in final model selection only")
