"""The feature-size study of Derner et al.: model quality by features and training-set size."""

from symid.experiments import Study
from symid.studies.feature_size._spec import (
    N_FEATURES,
    PENDULUM_TS,
    SIZES,
    feature_size,
)

STUDY = Study("feature-size", feature_size)

__all__ = [
    "N_FEATURES", "PENDULUM_TS", "SIZES", "STUDY", "feature_size",
]
