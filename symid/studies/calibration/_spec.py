"""The runner's calibration: runs that burn CPU and measure the runner itself.

The study is only a grid of settings, so it is the spec file ``runner-calibration.toml``
beside this module, read with :func:`symid.experiments.load_spec`.
"""

from __future__ import annotations

from pathlib import Path

from symid.experiments import Experiment, load_spec

SPEC = Path(__file__).with_name("runner-calibration.toml")


def runner_calibration() -> Experiment:
    """Runs that each burn one second of CPU: the runner's own overhead and scaling."""
    return load_spec(SPEC)
