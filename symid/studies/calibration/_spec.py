"""The runner's calibration: runs that burn CPU and measure the runner itself."""

from __future__ import annotations

from symid.experiments import Experiment, Method, Problem


def runner_calibration() -> Experiment:
    """Runs that each burn one second of CPU: the runner's own overhead and scaling."""
    problem = Problem(name="mobile-robot/n=24", system="mobile-robot", protocol="uniform",
                      options={"n_samples": 24}, variables=("x",))
    return Experiment(name="runner-calibration", problems=(problem,),
                      methods=(Method(name="busy/1s", estimator="busy",
                                      params={"seconds": 1.0}),),
                      runs=16, description=runner_calibration.__doc__.split("\n")[0],
                      smoke={"runs": 4, "method_params": {"seconds": 0.2}})
