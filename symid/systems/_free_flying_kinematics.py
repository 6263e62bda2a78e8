"""Rotation helpers of the free-flying objects: quaternions, Euler angles, pose from markers.

Quaternions are scalar first ``(w, x, y, z)`` and rotate body vectors into the world frame;
Euler angles are roll-pitch-yaw in the ZYX convention, ``R = Rz(yaw) Ry(pitch) Rx(roll)``.
Every function is vectorised over leading dimensions.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import brentq
from scipy.special import ndtr, ndtri


def quat_mul(a, b) -> np.ndarray:
    """Hamilton product ``a (x) b`` of quaternions ``(..., 4)``."""
    aw, ax, ay, az = np.moveaxis(np.asarray(a, dtype=float), -1, 0)
    bw, bx, by, bz = np.moveaxis(np.asarray(b, dtype=float), -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def rotation(q) -> np.ndarray:
    """Rotation matrices ``(..., 3, 3)`` of quaternions ``(..., 4)`` (normalised first)."""
    q = np.asarray(q, dtype=float)
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    rows = [[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def quat_from_rotation(R) -> np.ndarray:
    """Unit quaternions ``(..., 4)`` of rotation matrices ``(..., 3, 3)`` (sign: ``w >= 0``)."""
    R = np.asarray(R, dtype=float)
    d0, d1, d2 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    mag = 0.5 * np.sqrt(np.maximum(0.0, np.stack(
        [1 + d0 + d1 + d2, 1 + d0 - d1 - d2, 1 - d0 + d1 - d2, 1 - d0 - d1 + d2], axis=-1)))
    signs = np.stack([np.ones_like(d0), R[..., 2, 1] - R[..., 1, 2],
                      R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], axis=-1)
    q = np.copysign(mag, signs)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def euler_to_quat(angles) -> np.ndarray:
    """Quaternions ``(..., 4)`` of roll-pitch-yaw angles ``(..., 3)`` in radians."""
    half = 0.5 * np.asarray(angles, dtype=float)
    (cr, cp, cy), (sr, sp, sy) = np.moveaxis(np.cos(half), -1, 0), np.moveaxis(np.sin(half), -1, 0)
    return np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=-1)


def quat_to_euler(q) -> np.ndarray:
    """Roll-pitch-yaw angles ``(..., 3)`` (radians) of unit quaternions ``(..., 4)``."""
    w, x, y, z = np.moveaxis(np.asarray(q, dtype=float), -1, 0)
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], axis=-1)


def continuous_sign(q) -> np.ndarray:
    """``q`` ``(n_throws, T, 4)`` with signs flipped so consecutive valid frames agree.

    ``q`` and ``-q`` are the same rotation; each valid (finite) frame is given the sign with a
    positive dot product with the previous valid frame, the first valid frame ``w >= 0``.
    """
    out = np.array(q, dtype=float)
    for throw in out:  # one pass per throw; frames are vectorised
        valid = np.all(np.isfinite(throw), axis=-1)
        qv = throw[valid]
        if not len(qv):
            continue
        flips = np.where(np.sum(qv[1:] * qv[:-1], axis=-1) < 0, -1.0, 1.0)
        start = -1.0 if qv[0, 0] < 0 else 1.0
        throw[valid] = qv * np.cumprod(np.concatenate([[start], flips]))[:, None]
    return out


def fit_pose(M, body) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares rigid pose (Kabsch) of markers ``M`` ``(..., k, 3)`` seen in the world.

    ``body`` ``(k, 3)`` holds the markers in the body frame.  Returns the world position of
    the body origin ``(..., 3)`` and the rotation ``(..., 3, 3)``; NaN where a marker is NaN.
    """
    M = np.asarray(M, dtype=float)
    body = np.asarray(body, dtype=float)
    origin = np.full(M.shape[:-2] + (3,), np.nan)
    R = np.full(M.shape[:-2] + (3, 3), np.nan)
    ok = np.all(np.isfinite(M), axis=(-2, -1))
    m = M[ok]
    mc, bc = m.mean(axis=-2), body.mean(axis=0)
    H = np.einsum("ki,nkj->nij", body - bc, m - mc[:, None, :])
    U, _, Vt = np.linalg.svd(H)
    D = np.ones((len(m), 3))
    D[:, 2] = np.sign(np.linalg.det(np.swapaxes(Vt, -1, -2) @ np.swapaxes(U, -1, -2)))
    rot = np.swapaxes(Vt, -1, -2) @ (D[:, :, None] * np.swapaxes(U, -1, -2))
    R[ok] = rot
    origin[ok] = mc - rot @ bc
    return origin, R


def liquid_shift(R, w, travel: float) -> tuple[np.ndarray, np.ndarray]:
    """Axial position ``s = -travel * R_zz`` of the water and its rate, each ``(...)``.

    ``R_zz`` is the cosine of the bottle's tilt from upright; its rate follows from the world
    vertical seen in the body frame, ``u = R^T e_z``, which turns as ``du/dt = -w x u``.
    """
    u = R[..., 2, :]
    return -travel * u[..., 2], -travel * (w[..., 1] * u[..., 0] - w[..., 0] * u[..., 1])


def _truncated_variance(sigma, half):
    a = half / sigma
    z = 2 * ndtr(a) - 1
    return sigma**2 * (1 - 2 * a * np.exp(-0.5 * a * a) / np.sqrt(2 * np.pi) / z)


def truncated_normal(rng, mean, std, half, n: int) -> np.ndarray:
    """``n`` draws ``(n, k)`` within ``mean +- half`` with standard deviation ``std``.

    A normal truncated symmetrically to ``mean +- half`` whose scale is solved so that the
    truncated distribution's deviation is ``std``; uniform on the interval when ``std`` is at
    least the uniform's ``half / sqrt(3)`` (the most a symmetric truncation can give).
    """
    mean, std, half = (np.asarray(a, dtype=float) for a in (mean, std, half))
    u = rng.random((n, mean.size))
    out = mean + half * (2 * u - 1)
    for j in np.flatnonzero(std < half / np.sqrt(3) * (1 - 1e-9)):
        sigma = brentq(lambda s, j=j: _truncated_variance(s, half[j]) - std[j] ** 2,
                       std[j], 1e6 * half[j], xtol=1e-12 * half[j])
        lo = ndtr(-half[j] / sigma)
        out[:, j] = mean[j] + sigma * ndtri(lo + u[:, j] * (1 - 2 * lo))
    return out
