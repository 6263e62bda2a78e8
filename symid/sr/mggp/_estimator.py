"""``MGGPRegressor``: scikit-learn estimator around the multi-gene GP engine."""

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
from symid.sr.core._stopping import MGGP_PATIENCE, check_patience
from symid.sr.core._working_set import SEARCH_SAMPLES
from symid.sr.mggp._config import MGGPConfig, MGGPResult
from symid.sr.mggp._search import run_mggp

MAX_DEPTH = 10
"""Largest ``max_depth``: a gene is stored in ``2**max_depth - 1`` slots."""


N_GENERATIONS = 1000
"""Default ``n_generations``: an upper bound; the stall rule (``patience``) ends a run."""


@shared_docs
class MGGPRegressor(RestartFitMixin, LinearModelEstimatorMixin, RegressorMixin,
                    BaseEstimator):
    """Symbolic regression by Multi-Gene Genetic Programming (MGGP).

    An individual is a set of up to ``max_genes`` trees (*genes*); its model is
    ``y = b0 + sum_i b_i * gene_i(x)`` with the weights from least squares, as in
    Searson's GPTIPS [1]_ and the MGGP models of Derner et al. [2]_.  A
    generation keeps the elites and breeds the rest from tournament-selected
    parents by high-level crossover (whole genes exchanged), low-level crossover
    (subtrees of two genes swapped), subtree mutation and point mutation (a
    function, variable or constant replaced).  Fitness is the training RMSE,
    ties (differences below ``1e-10`` of the target's standard deviation) going to
    the model with fewer nodes; a Pareto tournament instead picks at random
    among the tournament's models that no other one beats in both RMSE and node
    count.

    Parameters
    ----------
    .. shared:: functions
    max_genes : int or "auto", default=4
        Most genes of an individual.  ``"auto"`` chooses it on held-out data, as
        ``n_features="auto"`` of :class:`SNGPRegressor` does.
    max_depth : int, default=4
        Maximum depth of a gene (a variable has depth 1); at most 10.
    population_size : int, default=500
        Individuals per generation.
    n_generations : int, default=1000
        Most generations of a run.  A run stops earlier, 10 generations after it first
        fits the data exactly (those generations can only simplify the model), at
        ``time_limit``, or when its front stalls (``patience``); after 25 generations
        without a 5 % better RMSE it goes on from a new random population, keeping the
        best model found so far.
    tournament_size : int, default=3
        Individuals drawn per tournament.
    p_pareto : float, default=0.0
        Probability that a selection is a Pareto tournament (error vs complexity).
    elite_fraction : float, default=0.02
        Share of the best individuals copied unchanged into the next generation.
    p_crossover : float, default=0.84
        Probability that a child comes from crossover; otherwise from mutation.
    p_high_level : float, default=0.2
        Share of the crossovers that exchange whole genes.
    constants : sequence of float, default=(0.5, 1.0, 2.0)
        Constant terminals available inside genes; scale and offset come from
        least squares.
    .. shared:: n_restarts, n_jobs
    time_limit : float or None, default=None
        Wall-time budget in seconds of the whole ``fit`` (all restarts, all sizes of
        ``max_genes="auto"``, the final refit); a generation starts only when its
        measured cost fits in the time left.
    max_search_samples : int or None, default=20000
        Most rows the search works on; a larger data set is searched on that many
        rows drawn at random and the final model refitted on all rows, as for
        :class:`SNGPRegressor` (the column cache holds at most
        ``2 * population_size * max_genes`` rows of that length).  ``None``: all rows.
    .. shared:: random_state, verbose
    prior_features : sequence of PriorFeature or str, optional
        Expressions placed in every model besides the evolved genes (a decomposed
        feature adds one per term); least squares still tunes their coefficients,
        and genes may build on them.
    validation_fraction : float, default=0.25
        Share of the rows held out (drawn with ``random_state``) to choose the model
        from the accuracy--complexity front: the search runs on the other rows, the
        feature subsets of its model along the stepwise paths are scored on the held-out
        rows, and ``model_`` is the smallest one within the noise of the best
        (:mod:`symid.sr.core._front`); it is then refitted on all rows.  ``max_genes`` is thus
        an upper bound.  ``0`` (or fewer than 8 rows) keeps the papers' rule: the search
        sees every row and the model is its whole model.
    tune_constants : bool, default=True
        When a run ends, tune the constants inside the genes of its best individual, of
        its small submodels and of two restarts' best individuals, and keep the best tuned
        model, as :class:`SNGPRegressor` does (:func:`symid.sr.tune_constants`).
    .. shared:: domain_margin
    patience : int or None, default=50
        The run stops when the front of its best individuals (complexity against
        training RMSE) has not improved (as :class:`SNGPRegressor`'s) in the last
        ``patience`` generations,
        nor in the last half of its generations (:mod:`symid.sr.core._stopping`).
        ``None``: all ``n_generations`` are run (unless the fit is exact or the time is
        up).
    .. shared:: round_constants, target_transforms

    Attributes
    ----------
    model_ : LinearModel
        The selected model (its features are the genes that help).
    .. shared:: front_, front_models_, selected_, equation_, complexity_, rmse_
    history_ : ndarray of shape (n_generations_run,)
        Best training RMSE after each generation of the winning run.
    auto_selection_ : dict or None
        With ``max_genes="auto"``: the sizes tried, their held-out RMSEs, the size chosen
        and the number of held-out rows; None otherwise.
    .. shared:: n_features_in_, feature_names_in_
    results_ : list of MGGPResult
        What every restart found.

    Notes
    -----
    Genes are flat prefix arrays; every gene a variation operator changes is
    looked up by its structure hash in a column cache and only evaluated when it
    is new, by compiled code that calls the same opcode kernel as every other
    symid model, so training columns and ``predict`` agree to the last bit.

    The final model is the best individual refitted: identical genes merged,
    genes whose removal does not change the quantised RMSE dropped.

    References
    ----------
    .. [1] D. P. Searson, "GPTIPS 2: an open-source software platform for symbolic
       data mining", in Handbook of Genetic Programming Applications, Springer,
       2015; D. P. Searson, D. E. Leahy, M. J. Willis, "GPTIPS: an open source
       genetic programming toolbox for multigene symbolic regression", IMECS 2010.
    .. [2] E. Derner, J. Kubalik, R. Babuska, "Data-driven construction of symbolic
       process models for reinforcement learning", ICRA 2018, pp. 5105-5112; and
       E. Derner, "Data-efficient methods for model learning and control in
       robotics" (symbolic regression algorithms: SNGP and MGGP).
    .. [3] M. Hinchliffe, H. Hiden, B. McKay, M. Willis, M. Tham, G. Barton,
       "Modelling chemical process systems using a multi-gene genetic programming
       algorithm", Genetic Programming Conference, 1996.

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> X = rng.uniform(-1, 1, size=(30, 2))
    >>> y = 3.0 * X[:, 0] * np.cos(X[:, 1]) + 0.5 * X[:, 1]
    >>> est = MGGPRegressor(population_size=200, random_state=0).fit(X, y)
    >>> bool(est.score(X, y) > 0.999)
    True
    """

    _terms_param = "max_genes"
    _result_type = MGGPResult
    _search = staticmethod(run_mggp)
    _progress = ("MGGP", "generations", "n_generations")

    _parameter_constraints = {
        "functions": check_functions,
        "max_genes": check_terms,
        "max_depth": Interval(int, 1, MAX_DEPTH),
        "population_size": Interval(int, 2, None),
        "n_generations": Interval(int, 1, None),
        "patience": check_patience,
        "tournament_size": Interval(int, 1, None),
        "p_pareto": Interval(float, 0, 1),
        "elite_fraction": Interval(float, 0, 1),
        "p_crossover": Interval(float, 0, 1),
        "p_high_level": Interval(float, 0, 1),
        **RESTART_CONSTRAINTS,
    }

    def __init__(self, functions=DEFAULT_FUNCTIONS, max_genes=4, max_depth=4,
                 population_size=500, n_generations=N_GENERATIONS, tournament_size=3,
                 p_pareto=0.0,
                 elite_fraction=0.02, p_crossover=0.84, p_high_level=0.2,
                 constants=(0.5, 1.0, 2.0), n_restarts=1, n_jobs=None, time_limit=None,
                 random_state=None, verbose=0, prior_features=None,
                 max_search_samples=SEARCH_SAMPLES,
                 validation_fraction=VALIDATION_FRACTION, tune_constants=True,
                 domain_margin=0.1, patience=MGGP_PATIENCE, round_constants=False,
                 target_transforms=()):
        self.functions = functions
        self.max_genes = max_genes
        self.max_depth = max_depth
        self.population_size = population_size
        self.n_generations = n_generations
        self.tournament_size = tournament_size
        self.p_pareto = p_pareto
        self.elite_fraction = elite_fraction
        self.p_crossover = p_crossover
        self.p_high_level = p_high_level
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

    def _config(self, n_samples: int, n_prior: int = 0) -> MGGPConfig:
        return MGGPConfig(
            space=self._space(n_prior),
            max_genes=self._capped_terms("max_genes", "gene", n_samples, n_prior),
            population_size=self.population_size, n_generations=self.n_generations,
            tournament_size=self.tournament_size, p_pareto=float(self.p_pareto),
            elite_fraction=float(self.elite_fraction), p_crossover=float(self.p_crossover),
            p_high_level=float(self.p_high_level), time_limit=self.time_limit,
            tune_constants=bool(self.tune_constants), patience=self.patience,
        )

    @staticmethod
    def _sized(config: MGGPConfig, k: int | None) -> MGGPConfig:
        """``config`` for a search of at most ``k`` genes (None: as it is)."""
        return config if k is None else replace(config, max_genes=k)

    @staticmethod
    def _search_bytes(config: MGGPConfig, n_rows: int, n_vars: int) -> tuple[float, str]:
        """Estimated bytes of one run on ``n_rows`` rows (the column cache at its
        largest), and what they are."""
        genes = config.space.n_fixed + 2 * config.population_size * config.max_genes
        slots = 2 ** config.space.max_depth - 1
        rows = genes + len(config.space.constants) + n_vars + slots + 2 * config.max_genes + 8
        code = 2 * config.population_size * config.max_genes * 2 * slots * 4
        return 8.0 * n_rows * rows + code, f"column cache of up to {genes} genes"
