"""Experiments: specs, a resumable parallel runner, the SQLite run store and reports.

The papers' experiments ship as specs (``symid reproduce --list``); ``symid.experiments``
also holds the main job (``symid demo``).
"""

from symid.experiments._demo import DemoResult, PendulumDemoResult, run_demo, run_pendulum_demo
from symid.experiments._execute import execute
from symid.experiments._grid import grid_report
from symid.experiments._library import EXPERIMENTS, get_experiment, list_experiments, study_report
from symid.experiments._record import RunRecord
from symid.experiments._report import markdown_report, summary_table, write_report
from symid.experiments._runner import RunSummary, run_experiment
from symid.experiments._spec import Experiment, Method, Problem, RunSpec, load_spec
from symid.experiments._store import RunStore, StoreError
from symid.experiments._swing_up_demo import run_swing_up_demo
from symid.experiments._traces import trace_plots

__all__ = [
    "EXPERIMENTS", "DemoResult", "Experiment", "Method", "PendulumDemoResult", "Problem",
    "RunRecord", "RunSpec", "RunStore", "RunSummary", "StoreError", "execute",
    "get_experiment", "grid_report", "list_experiments", "load_spec", "markdown_report",
    "run_demo", "run_experiment", "run_pendulum_demo", "run_swing_up_demo", "study_report",
    "summary_table", "trace_plots", "write_report",
]
