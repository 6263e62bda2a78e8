"""The free-flight study of Kim & Billard (2012): Tables 6-12 as experiments."""

from __future__ import annotations

from symid.experiments import Experiment, Method, Problem
from symid.studies.free_flight import GRID, LABELS, OBJECTS, grid_points, point_name


def free_flight() -> Experiment:
    """Kim & Billard 2012: SVR, GMR, ESN, LWPR and SR models of thrown objects (Tables 7-12).

    The five simulated objects (``make("free-flying", object=...)``), 20 throws of 1.5 s at
    120 Hz each from three markers with 0.1 mm noise (the paper's measured error is
    0.14 mm); one run = one (object, method, fold) of the 10-fold cross-validation over
    throws (:mod:`symid.studies.free_flight`): acceleration errors, trajectory
    prediction 0.1-1.0 s ahead, EKF tracking at 120/60/30 Hz and prediction time.
    Parameters: the paper's Table-6 optima; "SR (GP)" is SNGP, "SR (MGGP)" multi-gene GP
    with the same prior features.
    """
    problems = tuple(Problem(name=o, system="free-flying", protocol="throws",
                             variables=("all",), options={"noise_std": 1e-4, "n_throws": 20},
                             model={"kind": "free-flight", "object": o}) for o in OBJECTS)
    methods = tuple(Method(LABELS[m], "free-flight", {"method": m})
                    for m in ("svr-rbf", "svr-poly", "gmr", "esn", "lwpr", "sr", "sr-mggp"))
    return Experiment(
        name="free-flight", problems=problems, methods=methods, runs=10,
        description=(free_flight.__doc__ or "").split("\n")[0],
        smoke={"runs": 1, "problems": ["ball", "hammer"],
               "estimator_params": {"free-flight": {"n_throws": 4,
                                                    "measures": ["acc", "pred", "time"]}}},
        report={"study": "free-flight",
                "metrics": ["acc_nrmse", "acc_rmse_trans", "acc_rmse_rot_deg", "pred_pos_cm@0.5",
                            "ekf_pos_cm@30", "traj_ms"]})


def free_flight_grid() -> Experiment:
    """Kim & Billard 2012, Table 6: grid search of every method's parameters, 10-fold CV.

    The problems of ``free-flight``; one method per grid point of
    :data:`symid.studies.free_flight.GRID` (inside Table 6's ranges); one run =
    one (object, point, fold), measuring only the accelerations' normalised RMSE.
    """
    base = free_flight()
    methods = tuple(Method(point_name(m, p), "free-flight",
                           {"method": m, "measures": ["acc"], **p})
                    for m in GRID for p in grid_points(m))
    return Experiment(
        name="free-flight-grid", problems=base.problems, methods=methods, runs=10,
        description=(free_flight_grid.__doc__ or "").split("\n")[0],
        smoke={"runs": 1, "problems": ["hammer"],
               "methods": [m.name for m in methods if m.name.startswith(("SVR-RBF", "ESN"))],
               "estimator_params": {"free-flight": {"n_throws": 4}}},
        report={"study": "free-flight-grid", "metrics": ["acc_nrmse"]})
