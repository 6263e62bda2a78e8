"""numpydoc entries the SR estimators share, written once so that they cannot drift apart.

A line ``    .. shared:: NAME, OTHER`` in an estimator's docstring stands for the entries
``NAME`` and ``OTHER`` (:func:`shared_docs` puts them in when the class is defined).
"""

from __future__ import annotations

import re

ENTRIES = {
    "functions": """\
    functions : sequence of str or str, default=("+", "-", "*", "/", "sin", "cos", "sign")
        The function set (see :data:`symid.expr.FUNCTIONS`).""",
    "n_restarts": """\
    n_restarts : int, default=1
        Independent runs; the best model (training RMSE, then complexity) wins.  With a
        ``time_limit``, the time the runs leave when they stop early (an exact fit, a
        stalled front) goes to further runs while their best models keep improving
        (:mod:`symid.sr.core._stopping`): ``n_restarts`` is then the least number.""",
    "n_jobs": """\
    n_jobs : int or None, default=None
        Threads running restarts in parallel (``-1``: all cores).  The result
        does not depend on it.""",
    "random_state": """\
    random_state : int, Generator or None, default=None
        Seed; the same seed gives the same model whatever ``n_jobs`` is.""",
    "verbose": """\
    verbose : int, default=0
        If positive, show a progress bar.""",
    "domain_margin": """\
    domain_margin : float or None, default=0.1
        Every feature of the model is safe on the box spanned by the training inputs
        plus this fraction of each input's range on each side (an input of one sign
        keeps it): no pole, overflow or protected-operator switch there.  The search
        treats an unsafe candidate feature as invalid, by interval arithmetic
        (:mod:`symid.expr._domain`).  ``None``: no check.""",
    "round_constants": """\
    round_constants : bool, default=False
        Round the constants of the front's models (intercept, coefficients and the
        constants inside the features) to the fewest significant digits, at most 3, that
        the training rows support: a constant is fixed at its rounding when refitting the
        others does not raise the Bayesian information criterion
        (:mod:`symid.sr.core._rounding`).  A noisy fit then reads ``-0.05*v**2 -
        sin(theta)`` rather than ``-0.0501*v**2 - 0.9995*sin(theta) + 0.0015``; an exact
        fit keeps its exact constants.  For recovering laws; the default keeps the
        least-squares values, the better predictor on data without round constants.
        Without held-out rows (``validation_fraction=0``) the model is the search's own and
        is not rounded.""",
    "target_transforms": """\
    target_transforms : sequence of str, default=()
        Transformed targets searched too when the fit is not exact, each with an even
        share of the time: ``"square"`` (``y**2``), ``"inverse"`` (``1/y``),
        ``"inverse_square"`` (``1/y**2``), ``"log"`` (``log|y|``); the model ``g(y) = S``
        found joins the front as the feature ``g^-1(S)`` (``sqrt(S)``, ``1/S``,
        ``1/sqrt(S)``, ``exp(S)``), judged on ``y`` like the others
        (:mod:`symid.sr.core._transforms`).  ``y = m/sqrt(1 - v**2/c**2)`` is then the
        two-term ``1/y**2 = 1/m**2 - v**2/(m**2 c**2)``.  A transform is searched only
        when ``y`` keeps one sign away from 0, and only with held-out rows.  Not with
        ``prior_features`` or an ``"auto"`` size.""",
    "front_": """\
    front_ : DataFrame
        The accuracy--complexity front: ``n_terms``, ``complexity``, ``train_rmse``,
        ``val_rmse``, ``equation`` and ``selected``, one row per model by complexity;
        :meth:`select` switches ``model_`` to another row.""",
    "front_models_": """\
    front_models_ : list of LinearModel
        Its models (refitted on all rows), in the same order.""",
    "selected_": """\
    selected_ : int or None
        Row of ``front_`` that ``model_`` is (None under the papers' rule).""",
    "equation_": """\
    equation_ : str
        The readable equation of ``model_``.""",
    "complexity_": """\
    complexity_ : int
        Total number of nodes of its feature trees.""",
    "rmse_": """\
    rmse_ : float
        Its training RMSE.""",
    "n_features_in_": """\
    n_features_in_ : int
        Number of input variables.""",
    "feature_names_in_": """\
    feature_names_in_ : ndarray of str
        Input column names (only when ``X`` was a DataFrame with string names).""",
}
"""Entry text by parameter or attribute name, indented as in a class docstring."""

_MARKER = re.compile(r"^    \.\. shared:: ([\w, ]+)$", re.M)


def shared_docs(cls):
    """Class decorator: every ``.. shared:: NAMES`` line of the docstring becomes the entries."""
    def entry(match):
        names = [n.strip() for n in match.group(1).split(",")]
        unknown = [n for n in names if n not in ENTRIES]
        if unknown:
            raise KeyError(f"{cls.__name__}: no shared docstring entry {unknown}")
        return "\n".join(ENTRIES[n] for n in names)

    cls.__doc__ = _MARKER.sub(entry, cls.__doc__)
    return cls
