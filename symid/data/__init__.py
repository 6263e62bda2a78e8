"""Trajectory data: ``Dataset``, transitions, derivatives, NARX lags, splits, CSV/Parquet I/O,
robot logs (MCAP, ROS bags)."""

from symid.data._dataset import Dataset, lag_names, read_parquet, wrap_angle
from symid.data._derivatives import DERIVATIVES, butterworth, derivative
from symid.data._logs import LogResampling
from symid.data._normalizer import Normalizer

__all__ = ["DERIVATIVES", "Dataset", "LogResampling", "Normalizer", "butterworth", "derivative",
           "lag_names", "read_parquet", "wrap_angle"]
