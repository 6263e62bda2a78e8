"""``SNGPRegressor``: scikit-learn estimator around the SNGP engine."""

from __future__ import annotations

from dataclasses import replace

from sklearn.base import BaseEstimator, RegressorMixin

from symid._utils._model_estimator import LinearModelEstimatorMixin
from symid._utils._params import Interval
from symid.expr import DEFAULT_FUNCTIONS
from symid.sr.core._auto_terms import check_terms
from symid.sr.core._checks import check_functions
from symid.sr.core._docs import shared_docs
from symid.sr.core._front import VALIDATION_FRACTION
from symid.sr.core._restart_fit import RESTART_CONSTRAINTS, RestartFitMixin
from symid.sr.core._stopping import PATIENCE, check_patience
from symid.sr.core._working_set import SEARCH_SAMPLES
from symid.sr.sngp._config import SNGPConfig, SNGPResult
from symid.sr.sngp._search import run_sngp

N_EPOCHS = 1000
"""Default ``n_epochs``: an upper bound; the stall rule (``patience``) ends a run."""


@shared_docs
class SNGPRegressor(RestartFitMixin, LinearModelEstimatorMixin, RegressorMixin,
                    BaseEstimator):
    """Symbolic regression by Single Node Genetic Programming.

    Learns a model ``y = b0 + sum_i b_i * F_i(x)`` whose nonlinear features
    ``F_i`` are evolved by SNGP and whose coefficients come from least squares
    (Kubalik et al., 2021, Sec. 3.4; Derner et al.).

    Parameters
    ----------
    .. shared:: functions
    n_features : int or "auto", default=10
        Maximum number of features ``n_f``.  ``"auto"`` chooses it on held-out data
        (sizes 1, 2, 3, 5, 10; the smallest within 10 % of the best held-out RMSE),
        which keeps noisy small data sets from being fitted with extra features; it
        costs six searches (see :mod:`symid.sr.core._auto_terms`).
    max_depth : int, default=7
        Maximum depth ``delta`` of a feature tree (a variable has depth 1).
    population_size : int, default=400
        Number of function nodes of the SNGP population.
    n_epochs : int, default=1000
        Most epochs a run lasts; at each epoch boundary the nodes the model does not
        use are re-randomised, and a run that stalled restarts.  A run normally ends
        before: at an exact fit, at ``time_limit``, or when its front stalls
        (``patience``).
    epoch_length : int, default=1000
        Generations (mutations) per epoch.
    constants : sequence of float, default=(0.5, 1.0, 2.0)
        Constant terminals available inside nonlinear functions.  Scale and
        offset constants are not needed: least squares supplies them.
    .. shared:: n_restarts, n_jobs
    time_limit : float or None, default=None
        Wall-time budget in seconds of the whole ``fit`` (all restarts, all sizes of
        ``n_features="auto"``, the final refit).  The search reads the clock at a
        cadence adapted to the measured cost of a generation and stops within a small
        slice of the budget (see :mod:`symid.sr.core._budget`); the model is the best one
        found by then.
    max_search_samples : int or None, default=20000
        Most rows the search works on.  A larger data set is searched on that many
        rows drawn at random (with ``random_state``), and the final model is refitted
        on all the rows (:mod:`symid.sr.core._working_set`); this bounds the memory of the
        search (about ``8 * (population_size + 140) * max_search_samples`` bytes) and
        the time of a generation.  ``None``: always search all the rows.  Before it
        allocates, the fit checks that its estimated memory is available and raises
        ``MemoryError`` naming the numbers otherwise.
    .. shared:: random_state, verbose
    prior_features : sequence of PriorFeature or str, optional
        Expressions placed in every model besides the ``n_features`` evolved ones
        (a decomposed feature adds one per term); least squares still tunes their
        coefficients, and evolved features may build on them.
    validation_fraction : float, default=0.25
        Share of the rows held out (drawn with ``random_state``) to choose the model
        from the accuracy--complexity front: the search runs on the other rows, the
        feature subsets of its model along the stepwise paths are scored on the held-out
        rows, and ``model_`` is the smallest one within the noise of the best
        (:mod:`symid.sr.core._front`); it is then refitted on all rows.  ``n_features`` is thus
        an upper bound.  ``0`` (or fewer than 8 rows) keeps the papers' rule: the search
        sees every row and the model is its whole model.
    tune_constants : bool, default=True
        When a run ends, tune the constants inside the features (nonlinear least squares
        by variable projection, :func:`symid.sr.tune_constants`) of its best model, of each
        of that model's features alone and its 2- and 3-feature stepwise submodels, and of
        the best two models other restarts ended with; the best tuned one (training RMSE,
        then size) is the run's model: ``exp(-0.73*t)``, ``x*y/(1 + 0.37*x**2)`` or
        ``a*x/(x**2 + 1.75)**3`` are reachable from the constant set (0.5, 1, 2).  A
        tuning never raises the training RMSE, never moves a protected operator to another
        branch on the training rows and never makes terms that cancel.  An exact fit is not
        tuned (no cost); otherwise it costs about 0.5-1.5 s a fit on 200 rows on a loaded
        machine (``benchmarks/constants.py``), within ``time_limit``.
    .. shared:: domain_margin
    patience : int or None, default=10
        The run stops when the front of the models it held at its epoch ends
        (complexity against training RMSE) has not improved (the criterion
        ``n log(rmse**2) + k log n`` of the model held has not fallen by ``log(n) / 2``)
        in the last ``patience`` epochs, nor in the last half of its epochs: it goes on while it
        keeps finding better or simpler models, and a run that still improved at epoch
        200 gets 200 more (:mod:`symid.sr.core._stopping`).  ``None`` keeps the papers'
        rule: all ``n_epochs`` epochs are run (unless the fit is exact or the time is
        up).
    .. shared:: round_constants, target_transforms

    Attributes
    ----------
    model_ : LinearModel
        The selected model.
    .. shared:: front_, front_models_, selected_, equation_, complexity_, rmse_
    history_ : ndarray of shape (n_epochs_run,)
        Best training RMSE after each epoch of the winning run.
    auto_selection_ : dict or None
        With ``n_features="auto"``: the sizes tried, their held-out RMSEs, the size chosen
        and the number of held-out rows; None otherwise.
    .. shared:: n_features_in_, feature_names_in_
    results_ : list of SNGPResult
        What every restart found.

    References
    ----------
    .. [1] J. Kubalik, E. Derner, R. Babuska, "Multi-objective symbolic
       regression for physics-aware dynamic modeling", Expert Systems with
       Applications, 2021, Sec. 3.4.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(30, 2))
    >>> y = 3.0 * X[:, 0] * np.cos(X[:, 1])
    >>> est = SNGPRegressor(population_size=100, random_state=0).fit(X, y)
    >>> bool(est.score(X, y) > 0.999)
    True
    """

    _terms_param = "n_features"
    _result_type = SNGPResult
    _search = staticmethod(run_sngp)
    _progress = ("SNGP", "epochs", "n_epochs")

    _parameter_constraints = {
        "functions": check_functions,
        "n_features": check_terms,
        "max_depth": Interval(int, 1, 64),
        "population_size": Interval(int, 1, None),
        "n_epochs": Interval(int, 1, None),
        "patience": check_patience,
        "epoch_length": Interval(int, 0, None),
        **RESTART_CONSTRAINTS,
    }

    def __init__(self, functions=DEFAULT_FUNCTIONS, n_features=10, max_depth=7,
                 population_size=400, n_epochs=N_EPOCHS, epoch_length=1000,
                 constants=(0.5, 1.0, 2.0), n_restarts=1, n_jobs=None, time_limit=None,
                 random_state=None, verbose=0, prior_features=None,
                 max_search_samples=SEARCH_SAMPLES,
                 validation_fraction=VALIDATION_FRACTION, tune_constants=True,
                 domain_margin=0.1, patience=PATIENCE, round_constants=False,
                 target_transforms=()):
        self.functions = functions
        self.n_features = n_features
        self.max_depth = max_depth
        self.population_size = population_size
        self.n_epochs = n_epochs
        self.epoch_length = epoch_length
        self.constants = constants
        self.n_restarts = n_restarts
        self.n_jobs = n_jobs
        self.time_limit = time_limit
        self.random_state = random_state
        self.verbose = verbose
        self.prior_features = prior_features
        self.max_search_samples = max_search_samples
        self.validation_fraction = validation_fraction
        self.tune_constants = tune_constants
        self.domain_margin = domain_margin
        self.patience = patience
        self.round_constants = round_constants
        self.target_transforms = target_transforms

    def _config(self, n_samples: int, n_prior: int = 0) -> SNGPConfig:
        n_features = self._capped_terms("n_features", "feature", n_samples, n_prior)
        return SNGPConfig(
            space=self._space(n_prior), n_features=n_features + n_prior,
            population_size=self.population_size,
            n_epochs=self.n_epochs, epoch_length=self.epoch_length, time_limit=self.time_limit,
            patience=self.patience,
            tune_constants=bool(self.tune_constants),
        )

    @staticmethod
    def _sized(config: SNGPConfig, k: int | None) -> SNGPConfig:
        """``config`` for a search of ``k`` evolved features (None: as it is) that also
        returns as many forward-selected nodes of its population (for the front)."""
        k = config.n_features - config.space.n_fixed if k is None else k
        return replace(config, n_features=k + config.space.n_fixed, n_library=k)

    @staticmethod
    def _search_bytes(config: SNGPConfig, n_rows: int, n_vars: int) -> tuple[float, str]:
        """Estimated bytes of one run on ``n_rows`` rows, and what they are."""
        n_nodes = n_vars + len(config.space.constants) + (config.population_size
                                                    if config.space.max_depth > 1 else 0)
        rows = n_nodes + min(n_nodes, 128) + n_vars + 2 * config.n_features + 3
        return 8.0 * n_rows * rows, f"value cache of {n_nodes} nodes"
