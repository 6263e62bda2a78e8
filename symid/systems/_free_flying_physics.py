"""Pure physics of the free-flying objects: ``dynamics(x, u, params)`` and body-point kinematics.

Every function is vectorised over leading dimensions of the 13-dimensional state
``(x, y, z, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz)`` (see :mod:`symid.systems._free_flying`).
"""

from __future__ import annotations

import numpy as np

from symid.systems._free_flying_kinematics import liquid_shift, quat_mul, rotation
from symid.systems._free_flying_params import FreeFlyingParams

_TRANSVERSE = np.array([1.0, 1.0, 0.0])


def acceleration(v, R, params: FreeFlyingParams) -> np.ndarray:
    """Linear acceleration ``(..., 3)`` of the centre of mass: gravity, drag, face drag."""
    p = params
    v = np.asarray(v, dtype=float)
    speed = np.linalg.norm(v, axis=-1, keepdims=True)
    force = -p.drag * speed * v
    if p.face_drag:
        n = R @ (np.asarray(p.face_normal, dtype=float) / np.linalg.norm(p.face_normal))
        nv = np.sum(n * v, axis=-1, keepdims=True)
        force = force - p.face_drag * nv**2 * v / np.where(speed > 0, speed, 1.0)
    acc = force / p.mass
    acc[..., 2] -= p.gravity
    return acc


def inertia(R, w, params: FreeFlyingParams) -> tuple[np.ndarray, np.ndarray]:
    """Body-frame principal inertia about the centre of mass and its rate, each ``(..., 3)``.

    Constant for a rigid object; for the half-filled bottle the water slug at ``s`` adds
    ``mu s^2`` about the transverse axes, ``mu`` the reduced mass of shell and water.
    """
    p = params
    w = np.asarray(w, dtype=float)
    base = np.broadcast_to(np.asarray(p.inertia, dtype=float), w.shape)
    if not p.liquid_mass:
        return base, np.zeros_like(w)
    s, sdot = liquid_shift(R, w, p.liquid_travel)
    mu = (p.mass - p.liquid_mass) * p.liquid_mass / p.mass
    return base + mu * s[..., None] ** 2 * _TRANSVERSE, 2 * mu * (s * sdot)[..., None] * _TRANSVERSE


def angular_acceleration(R, w, params: FreeFlyingParams) -> np.ndarray:
    """Body-frame ``dw/dt`` ``(..., 3)`` from ``d(I w)/dt = -w x (I w) + tau`` (Euler)."""
    inert, rate = inertia(R, w, params)
    tau = -np.asarray(params.rotational_drag, dtype=float) * np.linalg.norm(
        w, axis=-1, keepdims=True) * w
    return (tau - np.cross(w, inert * w) - rate * w) / inert


def dynamics(x, u, params: FreeFlyingParams) -> np.ndarray:
    """``xdot`` ``(..., 13)`` of states ``x`` ``(..., 13)``; ``u`` is ignored (no inputs).

    ``qdot = q (x) (0, w) / 2`` keeps ``|q|``, so states with a non-unit quaternion (the
    rotation uses ``q / |q|``) are integrated consistently.
    """
    x = np.asarray(x, dtype=float)
    v, q, w = x[..., 3:6], x[..., 6:10], x[..., 10:13]
    R = rotation(q)
    qdot = 0.5 * quat_mul(q, np.concatenate([np.zeros_like(w[..., :1]), w], axis=-1))
    return np.concatenate([v, acceleration(v, R, params), qdot,
                           angular_acceleration(R, w, params)], axis=-1)


def body_offset(X, point, params: FreeFlyingParams) -> np.ndarray:
    """Body-frame vector ``(..., 3)`` from the centre of mass to a point of the rigid part.

    ``point`` is given from the reference point (e.g. ``params.grasp_offset``); the water of
    the half-filled bottle moves the centre of mass by ``liquid_mass / mass * s`` along ``z``.
    """
    X = np.asarray(X, dtype=float)
    r = np.broadcast_to(np.asarray(point, dtype=float), X.shape[:-1] + (3,)).copy()
    if params.liquid_mass:
        s, _ = liquid_shift(rotation(X[..., 6:10]), X[..., 10:13], params.liquid_travel)
        r[..., 2] -= params.liquid_mass / params.mass * s
    return r


def _offset_rates(X, xdot, R, params):
    """Body-frame rate and second rate of :func:`body_offset` (zero for a rigid object)."""
    w, wdot = X[..., 10:13], xdot[..., 10:13]
    rdot, rddot = np.zeros_like(w), np.zeros_like(w)
    if params.liquid_mass:
        u = R[..., 2, :]
        udot = -np.cross(w, u)
        sdot = -params.liquid_travel * (w[..., 1] * u[..., 0] - w[..., 0] * u[..., 1])
        sddot = -params.liquid_travel * (wdot[..., 1] * u[..., 0] - wdot[..., 0] * u[..., 1]
                                         + w[..., 1] * udot[..., 0] - w[..., 0] * udot[..., 1])
        share = params.liquid_mass / params.mass
        rdot[..., 2], rddot[..., 2] = -share * sdot, -share * sddot
    return rdot, rddot


def point_kinematics(X, point, params: FreeFlyingParams):
    """World position, velocity and acceleration ``(..., 3)`` of a point of the rigid part.

    ``p + R r``, ``v + R (w x r + r')`` and
    ``a + R (w' x r + w x (w x r) + 2 w x r' + r'')`` with ``r`` from :func:`body_offset`.
    """
    X = np.asarray(X, dtype=float)
    R = rotation(X[..., 6:10])
    xdot = dynamics(X, None, params)
    w, wdot = X[..., 10:13], xdot[..., 10:13]
    r = body_offset(X, point, params)
    rdot, rddot = _offset_rates(X, xdot, R, params)

    def world(b):
        return (R @ b[..., None])[..., 0]

    body_acc = np.cross(wdot, r) + np.cross(w, np.cross(w, r)) + 2 * np.cross(w, rdot) + rddot
    return (X[..., :3] + world(r), X[..., 3:6] + world(np.cross(w, r) + rdot),
            xdot[..., 3:6] + world(body_acc))
