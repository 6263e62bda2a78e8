"""Final model selection, Algorithm 2 of Kubalik, Derner & Babuska (2021).

Sort the candidate models by validation RMSE_sim; take the first whose validation
constraint violation ``C_c`` is at most the median ``C_c`` of the candidates.  The
chosen model is non-dominated in (RMSE_sim, C_c) among the candidates.

Ours, where the paper is silent: the candidates whose validation RMSE_sim exceeds the
range the variable covers in the validation data (``max - min``) take no part, neither
in the median nor as the choice, unless no candidate is within it.  Such a model
simulates worse than any constant inside that range (a constant's error is never more
than the range): its simulation has in effect diverged.  A bi-objective pool can hold
many of them with a near-zero ``C_c`` (magman: most of the pool, with ``C_c`` of 1e-12,
against 1e-11 for the model that simulates to 3e-3), and the literal median would then
pick one of them.
Ours as well, for real data: with ``tolerance > 0`` (the dynamic models'
``selection_tolerance``, default 0.05) the choice is the *smallest* of the candidates
Algorithm 2 allows whose RMSE_sim is within ``(1 + tolerance)`` of the best one's
(fewest terms, then fewest nodes, then RMSE_sim).  Free-run errors a few per cent
apart are within the noise of one validation record, and without the band the
choice drifts to the largest model on noisy data (a heat exchanger's 9 terms where
6 simulate as well).  ``tolerance=0`` is Algorithm 2 as published.
``select_candidates`` runs it inside ``StateSpaceModel.fit(data, validation)`` on the
candidate models a regressor keeps (``candidates_``, e.g. :class:`symid.BOSNGPRegressor`).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, replace

import numpy as np

from symid.dynamics._angle_encoding import encoded_columns
from symid.dynamics._base import check_dataset
from symid.dynamics._predictor import Predictor
from symid.dynamics._simulation import modelled, sim_score
from symid.expr import LinearModel
from symid.integrate import SimulationDiverged
from symid.prior import PriorKnowledge, data_bounds

DEFAULT_TOLERANCE = 0.05   # selection_tolerance of the dynamic models (module docstring)


@dataclass(frozen=True)
class Selection:
    """The outcome of :func:`select_model`."""

    index: int
    rmse_sim: np.ndarray
    c_c: np.ndarray
    median_c_c: float
    rmse_bound: float = np.inf
    tolerance: float = 0.0

    @property
    def usable(self) -> np.ndarray:
        """Candidates that take part: validation RMSE_sim within ``rmse_bound`` (all of
        them when none is)."""
        return _within(self.rmse_sim, self.rmse_bound)

    @property
    def order(self) -> np.ndarray:
        """Candidates by increasing validation RMSE_sim."""
        return np.argsort(self.rmse_sim, kind="stable")

    def to_dict(self) -> dict:
        """JSON-safe summary (non-finite values are written as text by the JSON writer)."""
        return {"index": self.index, "rmse_sim": [float(v) for v in self.rmse_sim],
                "c_c": [float(v) for v in self.c_c], "median_c_c": float(self.median_c_c),
                "rmse_bound": float(self.rmse_bound), "tolerance": float(self.tolerance)}

    @classmethod
    def from_dict(cls, data: dict) -> Selection:
        return cls(int(data["index"]), np.array(data["rmse_sim"], dtype=float),
                   np.array(data["c_c"], dtype=float), float(data["median_c_c"]),
                   float(data.get("rmse_bound", np.inf)), float(data.get("tolerance", 0.0)))


def _within(rmse_sim: np.ndarray, bound: float) -> np.ndarray:
    within = rmse_sim <= bound
    return within if within.any() else np.ones_like(within)


def _rmse_sim(model, data, variable) -> float:
    try:
        with np.errstate(all="ignore"):
            value = model.rmse_sim(data, variable)
    except SimulationDiverged:
        return np.inf
    return value if np.isfinite(value) else np.inf


def _regressor_frame(model, data):
    """The columns a model's regressors see: the data, or their lags for a NARX model."""
    if hasattr(model, "regressor_names_"):
        return data.lagged(model.ny, model.nu, list(model.outputs_))[0]
    return data.frame


def _violation(model, variable, prior: PriorKnowledge, data, seed) -> float:
    predictor = model.predictors_[variable]
    cols = list(predictor.columns)
    bounds = data_bounds(_regressor_frame(model, data)[cols].to_numpy(), cols)
    samples = prior.samples(cols, bounds, seed=seed)
    return samples.violation(predictor.predict)


def check_validation(validation, columns=()):
    """``validation`` as a Dataset whose every sequence is long enough for RMSE_sim.

    Parameters
    ----------
    validation : symid.data.Dataset
    columns : sequence of str, optional
        Columns the models need (their states and inputs).
    """
    validation = check_dataset(validation, "validation")
    short = [sid for sid, a, b in validation._bounds() if b - a < 3]
    if short:
        raise ValueError(f"validation sequence(s) {short[:5]} have fewer than 3 samples: too "
                         "short for RMSE_sim")
    missing = [c for c in columns if c not in validation.frame.columns]
    if missing:
        raise ValueError(f"validation data lack the column(s) {missing} of the training data")
    return validation


def size(model, variable: str) -> tuple[int, int]:
    """``(terms, nodes)`` of ``variable``'s model in ``model`` (``(0, 0)`` when it has no
    symbolic form)."""
    m = model.predictors_[variable].model
    return (int(m.n_features), int(m.complexity)) if model.predictors_[variable].is_symbolic \
        else (0, 0)


def smallest_within(scores: dict, sizes: dict, tolerance: float) -> int:
    """The key of ``scores`` with the smallest size among those within ``(1 + tolerance)``
    of the best score (ties: the lower score, then the lower key)."""
    best = min(scores.values())
    band = [i for i, v in scores.items() if v <= best * (1.0 + tolerance)]   # holds the best
    return min(band, key=lambda i: (sizes[i], scores[i], i))


def select_model(candidates, validation, variable: str, prior: PriorKnowledge | None = None,
                 seed: int = 0, tolerance: float = 0.0) -> Selection:
    """Choose one of ``candidates`` (fitted state-space models of ``variable``).

    Parameters
    ----------
    candidates : sequence of StateSpaceModel
    validation : symid.data.Dataset
        Validation sequence(s), each with at least two transitions.
    variable : str
    prior : PriorKnowledge, optional
        Its constraint samples are drawn in the validation data's bounds (``seed``; the
        same samples judge every candidate).  Without one every ``C_c`` is 0 and the
        candidate with the lowest validation RMSE_sim wins.
    tolerance : float, default=0
        With ``tolerance > 0``, the smallest allowed candidate whose RMSE_sim is within
        ``(1 + tolerance)`` of the best allowed one (module docstring); 0 is Algorithm 2.

    Returns
    -------
    Selection
        ``index`` of the chosen candidate, every candidate's RMSE_sim and C_c, the median
        C_c of the candidates that take part and the RMSE_sim bound that decides which do
        (the variable's range in ``validation``; see the module docstring).

    References
    ----------
    Kubalik, Derner & Babuska (2021), Sec. 4.2, Algorithm 2.
    """
    validation = check_validation(validation)
    if not candidates:
        raise ValueError("select_model needs at least one candidate")
    prior = prior if prior is not None else PriorKnowledge([])
    rmse = np.array([_rmse_sim(m, validation, variable) for m in candidates])
    cc = np.array([_violation(m, variable, prior, validation, seed) for m in candidates])
    bound = float(np.ptp(validation.frame[variable].to_numpy(dtype=float)))
    usable = _within(rmse, bound)
    median = float(np.median(cc[usable]))
    allowed = [int(i) for i in np.flatnonzero(usable & (cc <= median))]
    if tolerance > 0 and np.isfinite(rmse[allowed]).any():
        finite = [i for i in allowed if np.isfinite(rmse[i])]
        index = smallest_within({i: float(rmse[i]) for i in finite},
                                {i: size(candidates[i], variable) for i in finite}, tolerance)
    else:
        index = next(int(i) for i in np.argsort(rmse, kind="stable") if int(i) in allowed)
    return Selection(index, rmse, cc, median, bound, float(tolerance))


def candidate_predictor(model, variable: str, index: int) -> Predictor:
    """A new predictor of candidate ``index`` of ``variable``'s fitted regressor; the
    regressor is left as it is.

    A candidate that is a :class:`~symid.expr.LinearModel`, or holds one as ``.model``
    (a BOSNGP candidate), is wrapped directly; any other candidate is read from a
    shallow copy of the regressor on which ``use_candidate(index)`` was called.
    """
    estimator = model.models_[variable]
    columns = model.predictors_[variable].columns
    candidate = estimator.candidates_[index]
    linear = candidate if isinstance(candidate, LinearModel) else getattr(candidate, "model",
                                                                           None)
    searched = encoded_columns(columns, model._encoding_of(columns))
    if isinstance(linear, LinearModel) and len(linear.variables) == len(searched):
        return model._predictor(estimator, columns, linear)
    chosen = copy.copy(estimator)
    chosen.use_candidate(index)
    return model._predictor(chosen, columns)


def with_predictor(model, variable: str, predictor: Predictor):
    """A shallow copy of ``model`` whose ``variable`` is predicted by ``predictor`` (its
    other predictors shared)."""
    view = copy.copy(model)
    view.predictors_ = {**model.predictors_, variable: predictor}
    return view


def candidate_views(model, variable: str) -> list:
    """One view of ``model`` per candidate of ``variable``'s fitted regressor
    (:func:`with_predictor` of :func:`candidate_predictor`); ``model`` is not changed."""
    return [with_predictor(model, variable, candidate_predictor(model, variable, i))
            for i in range(len(model.models_[variable].candidates_))]


def select_candidates(model, validation, priors: dict, seed: int = 0,
                      tolerance: float = 0.0) -> dict:
    """Algorithm 2 for every modelled variable whose regressor kept ``candidates_``.

    Installs the chosen candidate in ``model`` (``use_candidate`` on its regressor, a
    new predictor) and returns ``{variable: Selection}``.

    Parameters
    ----------
    model : StateSpaceModel
        Fitted; its ``models_`` are the per-variable regressors.
    validation : symid.data.Dataset
    priors : dict of str to PriorKnowledge or None
        The prior of each variable; for ``None`` the regressor's own ``prior`` if it
        has one, else selection by RMSE_sim alone.
    seed : int
        Seed of the validation constraint samples.
    tolerance : float
        Of :func:`select_model` (0: Algorithm 2).
    """
    selections = {}
    for name, estimator in model.models_.items():
        if not getattr(estimator, "candidates_", None):
            continue
        prior = priors.get(name)
        if prior is None and isinstance(getattr(estimator, "prior", None), PriorKnowledge):
            prior = estimator.prior  # the regressor's own prior (StateSpaceModel prior=None)
        sel = select_model(candidate_views(model, name), validation, name, prior, seed,
                           tolerance)
        estimator.use_candidate(sel.index)
        model.predictors_[name] = model._predictor(estimator, model.predictors_[name].columns)
        selections[name] = sel
    return selections


JOINT_CANDIDATES = 20   # most candidates of a variable tried in the joint sweep
JOINT_SWEEPS = 2


def _install(model, variable: str, index: int) -> None:
    """Let candidate ``index`` predict ``variable`` in ``model`` (the regressor unchanged;
    the final choice is installed by ``use_candidate``)."""
    model.predictors_[variable] = candidate_predictor(model, variable, index)


def _eligible(sel: Selection) -> list[int]:
    """Candidates that Algorithm 2 could choose, best RMSE_sim first (at most
    ``JOINT_CANDIDATES``)."""
    ok = sel.usable & (sel.c_c <= sel.median_c_c)
    return [int(i) for i in sel.order if ok[i]][:JOINT_CANDIDATES]


def couples(model) -> bool:
    """Whether the model simulates several variables fed back together."""
    if hasattr(model, "regressor_names_"):
        return len(model.outputs_) > 1
    return len(model.states_) > 1 and len(modelled(model)) == len(model.states_)


def select_jointly(model, validation, selections: dict, tolerance: float = 0.0) -> dict:
    """Coordinate-wise choice of the candidates by the joint free-run score.

    Starting from the per-variable choices of :func:`select_candidates` (each judged
    with the other variables taken from the data), every variable in turn gets the
    candidate that minimises :func:`symid.dynamics._simulation.sim_score` on
    ``validation`` with all variables fed back and the others' current choice in the
    loop -- with ``tolerance > 0`` the smallest candidate whose score is within
    ``(1 + tolerance)`` of that minimum; at most ``JOINT_SWEEPS`` sweeps over the
    variables, fewer when one changes nothing.  Only candidates that Algorithm 2 could
    choose take part (RMSE_sim within the variable's range, ``C_c`` at most the
    median), at most ``JOINT_CANDIDATES`` per variable.  Installs the choice; returns
    the updated ``{variable: Selection}``.
    """
    if not couples(model) or not selections:
        return selections
    chosen = {v: sel.index for v, sel in selections.items()}
    for _ in range(JOINT_SWEEPS):
        changed = False
        for v, sel in selections.items():
            scores, sizes = {}, {}
            for i in dict.fromkeys([chosen[v], *_eligible(sel)]):
                _install(model, v, i)
                scores[i], sizes[i] = sim_score(model, validation)[0], size(model, v)
            finite = {i: x for i, x in scores.items() if np.isfinite(x)}
            if not finite:
                pick = chosen[v]
            elif tolerance > 0:
                pick = smallest_within(finite, sizes, tolerance)
            else:   # the current choice, then the eligible order, on ties (as published)
                pick = min(finite, key=finite.__getitem__)
            changed |= pick != chosen[v]
            chosen[v] = pick
            _install(model, v, pick)
        if not changed:
            break
    for v, i in chosen.items():
        model.models_[v].use_candidate(i)
        model.predictors_[v] = model._predictor(model.models_[v], model.predictors_[v].columns)
    return {v: replace(sel, index=chosen[v]) for v, sel in selections.items()}
