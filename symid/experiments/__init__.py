"""Experiments: specs, a resumable parallel runner, the SQLite run store and reports.

The generic machinery only: the papers' studies live in :mod:`symid.studies` and
register with the runner (:class:`Study`, :func:`register_study`, found through the
``symid.studies`` entry points); ``symid reproduce --list`` names them.
"""

from symid.experiments._execute import (
    estimator_params,
    execute,
    make_data,
    make_estimator,
    make_model,
    metrics_of,
    settle_offset,
)
from symid.experiments._grid import grid_report
from symid.experiments._plots import (
    new_figure,
    plot_distributions,
    plot_heatmap,
    plot_pool_scatter,
    plot_trace_grid,
    plot_traces,
    save_figure,
    slug,
    spans_decades,
)
from symid.experiments._record import RunRecord
from symid.experiments._registry import (
    Study,
    get_experiment,
    list_experiments,
    load_studies,
    register_study,
    studies,
    study_report,
)
from symid.experiments._report import (
    DAGGER,
    DASH,
    done_runs,
    markdown_report,
    markdown_table,
    pairwise_tests,
    quartiles,
    summary_table,
)
from symid.experiments._report_files import write_report
from symid.experiments._runner import RunSummary, run_experiment
from symid.experiments._spec import (
    Experiment,
    Method,
    Problem,
    RunSpec,
    experiment_from_dict,
    load_spec,
)
from symid.experiments._store import RunStore, StoreError
from symid.experiments._traces import model_from_doc, trace_plots

__all__ = [
    "DAGGER", "DASH", "Experiment", "Method", "Problem", "RunRecord", "RunSpec", "RunStore",
    "RunSummary", "StoreError", "Study", "done_runs", "estimator_params", "execute",
    "experiment_from_dict", "get_experiment", "grid_report", "list_experiments", "load_spec",
    "load_studies", "make_data", "make_estimator", "make_model", "markdown_report",
    "markdown_table", "metrics_of", "model_from_doc", "new_figure", "pairwise_tests",
    "plot_distributions", "plot_heatmap", "plot_pool_scatter", "plot_trace_grid",
    "plot_traces", "quartiles", "register_study", "run_experiment", "save_figure",
    "settle_offset", "slug", "spans_decades", "studies", "study_report", "summary_table",
    "trace_plots", "write_report",
]
