"""The runner's calibration study: runs that each burn CPU, measuring the runner itself."""

from symid.experiments import Study
from symid.studies.calibration._spec import (
    runner_calibration,
)

STUDY = Study("runner-calibration", runner_calibration)

__all__ = [
    "STUDY", "runner_calibration",
]
