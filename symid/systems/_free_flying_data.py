"""Regression data of the free-flying objects' second-order model (Kim & Billard 2012, 4.1.2).

From the recorded grasp-point pose of each throw (``gx, gy, gz, gqw, gqx, gqy, gqz``, as made by
:meth:`symid.systems.FreeFlyingObject.record_throws` from three markers at 120 Hz) to the data
of ``xi_ddot = f(xi, xi_dot)``:

1. gaps (frames with NaN, a lost marker) of at most ``max_gap`` frames are filled by cubic
   spline (or linear) interpolation, the quaternion renormalised; NaN frames at the start or
   the end are cut off; a throw with a longer gap is rejected with a warning;
2. the quaternion is made sign-continuous (``q`` and ``-q`` are one rotation);
3. all seven signals pass a zero-phase Butterworth filter at ``cutoff`` Hz and the quaternion
   is renormalised;
4. velocities and accelerations are derivatives of interpolating cubic splines
   (:func:`symid.data.derivative`, ``method="spline"``), the acceleration the
   spline derivative of the spline velocity;
5. the angular velocity is in the **body frame**, ``(0, w) = 2 q* (x) q_dot`` (the simulator's
   ``wx, wy, wz``), and the angular acceleration is its spline derivative ``dw/dt`` (also the
   body-frame components of the world-frame angular acceleration, since ``d(R w)/dt = R dw/dt``).

Outputs are normalised to ``[-0.5, 0.5]`` with :class:`symid.data._normalizer.Normalizer`
(fitted on the training throws only); orientation is learnt as a quaternion and reported in
roll-pitch-yaw angles by :func:`euler_angles`.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from symid.data import Dataset, butterworth, derivative
from symid.systems import _free_flying_kinematics as kin

POSE = ("gx", "gy", "gz", "gqw", "gqx", "gqy", "gqz")
VELOCITY = ("gvx", "gvy", "gvz", "gwx", "gwy", "gwz")
INPUTS = POSE + VELOCITY
GAP_FILLS = ("cubic", "linear")
TARGETS = ("gax", "gay", "gaz", "gdwx", "gdwy", "gdwz")
MIN_FRAMES = 10  # shortest throw kept: the spline needs 5 points, the filter's edges a few more


def second_order_data(data, *, Ts: float | None = None, cutoff: float = 25.0, order: int = 2,
                      max_gap: int = 5, gap_fill: str = "cubic"):
    """Inputs ``(xi, xi_dot)`` and targets ``xi_ddot`` of every throw.

    Parameters
    ----------
    data : Dataset, ndarray of shape (n_throws, n_frames, >= 7) or list of (n_frames, >= 7)
        A dataset with the states ``gx .. gqz`` (one sequence per throw, as the ``"throws"``
        protocol makes; its ``Ts`` is used) or raw frames whose first seven columns are
        ``gx, gy, gz, gqw, gqx, gqy, gqz`` (the ``recorded`` array of ``record_throws``, NaN
        where a marker was lost).
    Ts : float, optional
        Sampling period (s); required for arrays (1/120 for the paper's 120 Hz).
    cutoff : float, default=25.0
        Cut-off (Hz) of the zero-phase Butterworth filter (paper: 25 Hz).
    order : int, default=2
        Order of the Butterworth filter (applied forwards and backwards).
    max_gap : int, default=5
        Longest run of NaN frames that is interpolated (5 frames = 42 ms at 120 Hz, ours).
    gap_fill : {"cubic", "linear"}, default="cubic"
        How a gap is filled from the valid frames of its throw: an interpolating cubic spline
        (not-a-knot) or straight lines; the quaternion is renormalised after either (for
        ``"linear"`` this is the normalised lerp).  Cubic is the default because a grasp
        point off the centre of mass turns fast: a one-frame linear fill of the hammer
        (18 rad/s at 0.1 m) is 1.4 mm off and puts ~3 m/s^2 into the acceleration nearby.

    Returns
    -------
    X : DataFrame of shape (n_samples, 13)
        Columns ``gx, gy, gz`` (m), ``gqw, gqx, gqy, gqz`` (unit quaternion, body to world),
        ``gvx, gvy, gvz`` (m/s, world) and ``gwx, gwy, gwz`` (rad/s, body frame); index
        ``(sequence, k)``, the throw id and the frame number within the recording.
    Y : DataFrame of shape (n_samples, 6)
        ``gax, gay, gaz`` (m/s^2, world) and ``gdwx, gdwy, gdwz`` (rad/s^2, body frame).

    Warns
    -----
    UserWarning
        For each rejected throw, naming it and its longest gap.

    Raises
    ------
    ValueError
        When every throw is rejected.

    References
    ----------
    S. Kim, A. Billard, Robotics and Autonomous Systems 60 (2012) 1108-1122, Sec. 4.1.2.

    Examples
    --------
    >>> from symid.systems import FreeFlyingObject
    >>> _, recorded = FreeFlyingObject("hammer").record_throws(0, n_throws=2, duration=0.5)
    >>> X, Y = second_order_data(recorded, Ts=1 / 120)
    >>> X.shape, Y.shape
    ((122, 13), (122, 6))
    """
    throws, Ts = _throws(data, Ts)
    if not (isinstance(max_gap, int | np.integer) and max_gap >= 0):
        raise ValueError(f"max_gap must be an integer >= 0, got {max_gap!r}")
    if gap_fill not in GAP_FILLS:
        raise ValueError(f"gap_fill must be one of {list(GAP_FILLS)}, got {gap_fill!r}")
    xs, ys, index, rejected = [], [], [], []
    for sid, pose in throws:
        frames, why = _fill_gaps(pose, max_gap, Ts, gap_fill)
        if why:
            rejected.append(f"throw {sid!r}: {why}")
            warnings.warn(f"throw {sid!r} rejected: {why}", UserWarning, stacklevel=2)
            continue
        k, pose = frames
        X, Y = _derive(pose, Ts, cutoff, order)
        xs.append(X)
        ys.append(Y)
        index.append(pd.MultiIndex.from_arrays(
            [np.full(len(k), sid, dtype=object), k], names=["sequence", "k"]))
    if not xs:
        raise ValueError("every throw was rejected: " + "; ".join(rejected))
    idx = index[0].append(index[1:]) if len(index) > 1 else index[0]
    return (pd.DataFrame(np.vstack(xs), columns=list(INPUTS), index=idx),
            pd.DataFrame(np.vstack(ys), columns=list(TARGETS), index=idx))


def euler_angles(X) -> pd.DataFrame:
    """Roll, pitch, yaw (ZYX, rad) of the quaternion columns ``gqw .. gqz`` of ``X``."""
    q = X[list(POSE[3:])].to_numpy(dtype=float)
    return pd.DataFrame(kin.quat_to_euler(q), columns=["roll", "pitch", "yaw"], index=X.index)


# ------------------------------------------------------------------ steps
def _throws(data, Ts):
    """``[(id, (n_frames, 7) array)]`` and the sampling period."""
    if isinstance(data, Dataset):
        missing = [c for c in POSE if c not in data.states]
        if missing:
            raise ValueError(f"the dataset has no state column(s) {missing}; it needs {POSE}")
        return list(zip(data.sequence_ids, data.arrays(POSE), strict=True)), data.Ts
    if Ts is None or not (np.isfinite(Ts) and Ts > 0):
        raise ValueError(f"Ts must be a sampling period > 0 for array input, got {Ts!r}")
    out = []
    for i, throw in enumerate(data):
        throw = np.asarray(throw, dtype=float)
        if throw.ndim != 2 or throw.shape[1] < 7:
            raise ValueError(f"throw {i}: expected frames of shape (n_frames, >= 7) with "
                             f"columns {POSE}, got {throw.shape}")
        out.append((i, throw[:, :7]))
    return out, float(Ts)


def _fill_gaps(pose, max_gap, Ts, gap_fill):
    """``((frame numbers, gap-free pose), None)`` or ``(None, why the throw is rejected)``."""
    valid = np.all(np.isfinite(pose), axis=1)
    if valid.sum() < MIN_FRAMES:
        return None, f"{int(valid.sum())} valid frame(s), at least {MIN_FRAMES} needed"
    first, last = np.flatnonzero(valid)[[0, -1]]
    k = np.arange(first, last + 1)
    valid, pose = valid[first:last + 1], pose[first:last + 1].copy()
    gaps = _runs(~valid)
    if gaps:
        start, length = max(gaps, key=lambda g: g[1])
        if length > max_gap:
            return None, (f"a gap of {length} frame(s) ({1e3 * length * Ts:.0f} ms) at frame "
                          f"{int(k[start])} is longer than max_gap={max_gap}")
    pose[valid, 3:] = kin.continuous_sign(pose[None, valid, 3:])[0]
    if gaps:
        good, bad = np.flatnonzero(valid), np.flatnonzero(~valid)
        if gap_fill == "cubic":
            from scipy.interpolate import CubicSpline

            pose[bad] = CubicSpline(good, pose[valid], axis=0)(bad)
        else:
            for j in range(7):
                pose[bad, j] = np.interp(bad, good, pose[valid, j])
        pose[:, 3:] /= np.linalg.norm(pose[:, 3:], axis=1, keepdims=True)
    return (k, pose), None


def _runs(mask) -> list[tuple[int, int]]:
    """``(start, length)`` of each run of ``True`` in a 1-D boolean array."""
    edges = np.diff(np.r_[0, mask.astype(int), 0])
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(int(a), int(b - a)) for a, b in zip(starts, ends, strict=True)]


def _derive(pose, Ts, cutoff, order):
    """Filtered pose and its spline derivatives: ``X (n, 13)`` and ``Y (n, 6)``."""
    pose = butterworth(pose, Ts, cutoff, order)
    q = pose[:, 3:] / np.linalg.norm(pose[:, 3:], axis=1, keepdims=True)
    v = derivative(pose[:, :3], Ts, "spline")
    a = derivative(v, Ts, "spline")
    qdot = derivative(q, Ts, "spline")
    w = 2.0 * kin.quat_mul(q * [1.0, -1.0, -1.0, -1.0], qdot)[:, 1:]
    wdot = derivative(w, Ts, "spline")
    return np.hstack([pose[:, :3], q, v, w]), np.hstack([a, wdot])
