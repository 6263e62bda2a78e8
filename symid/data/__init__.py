"""Trajectory data: ``Dataset``, transitions, derivatives, NARX lags, splits, CSV/Parquet I/O."""

from symid.data._dataset import Dataset, lag_names, read_parquet, wrap_angle
from symid.data._normalizer import Normalizer

__all__ = ["Dataset", "Normalizer", "lag_names", "read_parquet", "wrap_angle"]
