"""The BOSNGP study: Kubalik, Derner & Babuska (2021), Tables 1-4 and Figs. 8-10.

Baseline SNGP against BOSNGP-1p/-2p (and the gray box, prior features) on the TurtleBot,
the drone and magman: the protocols and methods (``_spec``), the pools of final models
(``_pools``), the tables and report (``_report``) and the figures (``_figures``).
"""

from symid.experiments import Study
from symid.studies.bosngp._figures import (
    offset_plots,
    pool_plots,
    trace_figures,
)
from symid.studies.bosngp._pools import (
    ONE_PHASE,
    TWO_PHASE,
    pool_frame,
)
from symid.studies.bosngp._report import (
    BASE_METRICS,
    DOUBLE_DAGGER,
    MARKS,
    NOT_INCLUDED,
    TABLE_NUMBERS,
    bosngp_report,
    comparison_table,
    fmt,
    markdown,
    pool_table,
    problem_metrics,
    provenance_table,
    results_summary,
)
from symid.studies.bosngp._spec import (
    BASELINE_BUDGET,
    DRONE_FUNCTIONS,
    DRONE_NOISE,
    MAGMAN_COILS,
    MAGMAN_FUNCTIONS,
    MAGMAN_SETTLE_SAMPLES,
    MAGMAN_TEST,
    TEST,
    TURTLEBOT_FUNCTIONS,
    VALIDATION,
    bosngp,
)

STUDY = Study("bosngp", bosngp, bosngp_report)

__all__ = [
    "BASELINE_BUDGET", "BASE_METRICS", "DOUBLE_DAGGER", "DRONE_FUNCTIONS", "DRONE_NOISE",
    "MAGMAN_COILS", "MAGMAN_FUNCTIONS", "MAGMAN_SETTLE_SAMPLES", "MAGMAN_TEST", "MARKS",
    "NOT_INCLUDED", "ONE_PHASE", "STUDY", "TABLE_NUMBERS", "TEST", "TURTLEBOT_FUNCTIONS",
    "TWO_PHASE", "VALIDATION", "bosngp", "bosngp_report", "comparison_table", "fmt",
    "markdown", "offset_plots", "pool_frame", "pool_plots", "pool_table", "problem_metrics",
    "provenance_table", "results_summary", "trace_figures",
]
