"""The papers' studies, one subpackage each, registered with the experiment runner.

- ``feature_size``: features against training-set size (Derner et al.);
- ``bosngp``: BOSNGP against SNGP with prior knowledge (Kubalik, Derner & Babuska 2021,
  Tables 1-4);
- ``sample_selection``: PERMIT and other informed sample selection (Derner et al.);
- ``free_flight``: thrown objects, SVR/GMR/ESN/LWPR/SR with an EKF (Kim & Billard 2012,
  Tables 6-12);
- ``engines``: SNGP against MGGP;
- ``control``: the robots' control tasks and studies, the pendulum swing-up;
- ``demos``: the main job, ``symid demo``;
- ``calibration``: the runner's own overhead.

Importing this package registers every study (:func:`symid.experiments.register_study`);
the runner imports it through the ``symid.studies`` entry point, so a study is found by
name in any worker process.
"""

from symid.experiments import register_study
from symid.studies import (
    bosngp,
    calibration,
    control,
    demos,
    engines,
    feature_size,
    free_flight,
    sample_selection,
)

STUDIES = (bosngp.STUDY, calibration.STUDY, engines.STUDY, feature_size.STUDY,
           *free_flight.STUDIES, sample_selection.STUDY)
"""Every shipped study, in the order ``symid reproduce --list`` does not depend on."""

for _study in STUDIES:
    register_study(_study)

__all__ = ["STUDIES", "bosngp", "calibration", "control", "demos", "engines", "feature_size",
           "free_flight", "sample_selection"]
