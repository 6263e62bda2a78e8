"""The sample-selection study of Derner et al.: PERMIT and others against uninformed selection.

The problems and their learners (``_problems``), their buffers (``_data``), one run
(``_run``, the runner's ``selection`` run kind), the curves and tables (``_report``) and
the control check on selected samples (``_control_check``).
"""

from symid.experiments import Study
from symid.studies.sample_selection._control_check import (
    control_check,
    selected_dataset,
)
from symid.studies.sample_selection._data import (
    lap_inputs,
    problem_data,
    repetitive_task,
    teleoperation,
)
from symid.studies.sample_selection._problems import (
    LEARNERS,
    METHOD_LABELS,
    PROBLEMS,
    SNGP_GENERATIONS_PER_MGGP_GENERATION,
    STUDY_SR,
    SelectionProblem,
    drone_problem,
    get_problem,
    mggp_settings,
    mobile_robot_problem,
    thresholds,
)
from symid.studies.sample_selection._report import (
    REFERENCES,
    curves_table,
    plot_selection_curves,
    ratio_table,
    samples_needed,
    samples_ratio,
    samples_table,
    sampling_report,
    selection_curves,
    selection_markdown,
)
from symid.studies.sample_selection._run import (
    method_key,
    method_label,
    run_selection,
    selection_metrics,
)
from symid.studies.sample_selection._spec import (
    sample_selection,
)

STUDY = Study("sample-selection", sample_selection, sampling_report,
              run_kinds={"selection": selection_metrics})

__all__ = [
    "LEARNERS", "METHOD_LABELS", "PROBLEMS", "REFERENCES",
    "SNGP_GENERATIONS_PER_MGGP_GENERATION", "STUDY", "STUDY_SR", "SelectionProblem",
    "control_check", "curves_table", "drone_problem", "get_problem", "lap_inputs",
    "method_key", "method_label", "mggp_settings", "mobile_robot_problem",
    "plot_selection_curves", "problem_data", "ratio_table", "repetitive_task", "run_selection",
    "sample_selection", "samples_needed", "samples_ratio", "samples_table", "sampling_report",
    "selected_dataset", "selection_curves", "selection_markdown", "selection_metrics",
    "teleoperation", "thresholds",
]
