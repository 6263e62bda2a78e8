"""State estimation and prediction with learned models: EKF tracking, trajectory prediction.

The free-flying-object study (Kim & Billard 2012, Sec. 3.2 and 4.3): a learned
second-order model (accelerations of a grasp point) becomes a full state derivative
with its Jacobian (:class:`RigidBodyDynamics`, :class:`SecondOrderDynamics`), which
:func:`predict_trajectory` integrates and :class:`ExtendedKalmanFilter` uses to track
noisy measurements.
"""

from symid.estimation._compiled import CompiledDynamics
from symid.estimation._dynamics import (
    RIGID_BODY_STATE,
    JacobianUnavailable,
    RigidBodyDynamics,
    SecondOrderDynamics,
    quat_times_pure,
)
from symid.estimation._ekf import (
    ExtendedKalmanFilter,
    FilterDiverged,
    FilterResult,
    discrete_process_noise,
    ekf_predict,
    ekf_update,
)
from symid.estimation._trajectory import predict_trajectory

__all__ = ["RIGID_BODY_STATE", "CompiledDynamics", "ExtendedKalmanFilter", "FilterDiverged",
           "FilterResult",
           "JacobianUnavailable", "RigidBodyDynamics", "SecondOrderDynamics",
           "discrete_process_noise", "ekf_predict", "ekf_update", "predict_trajectory",
           "quat_times_pure"]
