"""The engines study of Derner et al.: SNGP against MGGP on the same dynamic systems."""

from symid.experiments import Study
from symid.studies.engines._report import (
    QUANTITIES,
    comparison_table,
    engine_frame,
    engines_report,
    plot_comparison,
)
from symid.studies.engines._spec import (
    HOPPER_FUNCTIONS,
    MGGP_DEPTH,
    MGGP_GENES,
    sngp_vs_mggp,
)

STUDY = Study("sngp-vs-mggp", sngp_vs_mggp, engines_report)

__all__ = [
    "HOPPER_FUNCTIONS", "MGGP_DEPTH", "MGGP_GENES", "QUANTITIES", "STUDY", "comparison_table",
    "engine_frame", "engines_report", "plot_comparison", "sngp_vs_mggp",
]
