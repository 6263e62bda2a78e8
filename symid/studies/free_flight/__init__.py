"""The free-flight study: Kim & Billard (2012), Tables 6-12, on simulated thrown objects.

The objects' throws and folds (``_protocol``), the learners with Table 6's optima
(``_methods``), the measures (``_measures``), one run (``_run``), the report of Tables
7-12 and Fig. 5 (``_report``) and Table 6's grid search (``_grid``).
"""

from symid.experiments import Study
from symid.studies.free_flight._grid import (
    grid_markdown,
    grid_points,
    grid_report,
    point_name,
)
from symid.studies.free_flight._measures import (
    acceleration_errors,
    prediction_errors,
    tracking_errors,
    trajectory_time_ms,
)
from symid.studies.free_flight._methods import (
    Standardized,
    fit_method,
    make_method,
    method_params,
)
from symid.studies.free_flight._protocol import (
    ESN_FIXED,
    ESN_HISTORY,
    EXTRA_GRID,
    GRID,
    HORIZONS,
    LABELS,
    MGGP_BUDGET,
    N_FOLDS,
    OBJECTS,
    PRECISION,
    RATES,
    SR_BUDGET,
    SR_METHODS,
    TABLE6,
    folds,
    object_data,
    throw_lengths,
)
from symid.studies.free_flight._report import (
    cell,
    free_flight_markdown,
    free_flight_report,
    plot_prediction_errors,
)
from symid.studies.free_flight._run import (
    free_flight_metrics,
    free_flight_run,
)
from symid.studies.free_flight._spec import (
    free_flight,
    free_flight_grid,
)

STUDIES = (Study("free-flight", free_flight, free_flight_report,
                 run_kinds={"free-flight": free_flight_metrics}),
           Study("free-flight-grid", free_flight_grid, grid_report,
                 run_kinds={"free-flight": free_flight_metrics}))

__all__ = [
    "ESN_FIXED", "ESN_HISTORY", "EXTRA_GRID", "GRID", "HORIZONS", "LABELS", "MGGP_BUDGET",
    "N_FOLDS", "OBJECTS", "PRECISION", "RATES", "SR_BUDGET", "SR_METHODS", "STUDIES",
    "Standardized", "TABLE6", "acceleration_errors", "cell", "fit_method", "folds",
    "free_flight", "free_flight_grid", "free_flight_markdown", "free_flight_metrics",
    "free_flight_report", "free_flight_run", "grid_markdown", "grid_points", "grid_report",
    "make_method", "method_params", "object_data", "plot_prediction_errors", "point_name",
    "prediction_errors", "throw_lengths", "tracking_errors", "trajectory_time_ms",
]
