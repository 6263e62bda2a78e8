"""Constants of the five free-flying objects of Kim & Billard (2012) and their throw statistics.

The paper gives no masses, inertias or drag coefficients; the presets below are ours,
estimated from the objects shown in its Fig. 3 (a soft ball, a 0.5 l PET bottle full or
half-filled with water, a hammer, a ping-pong racket) with textbook shapes (sphere,
cylinder, disc, rod) and quadratic drag ``F = 1/2 rho C_d A |v| v`` with ``rho = 1.2 kg/m^3``.
The throw statistics are the paper's Tables 2-4.

Body frame: origin at the *reference point* of the rigid part (the centre of mass of
every object except the half-filled bottle, whose water moves), ``z`` along the long axis
(bottle axis towards the cap, hammer handle towards its end, racket handle towards its
end), ``x`` the hammer head direction / the racket face normal.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.systems._base import param

_OURS = "ours (textbook shape estimate, see symid.systems._free_flying_params)"
_TS = "Kim & Billard 2012, Sec. 4.1.2: markers recorded at 120 Hz"
_G = "standard gravity"


@dataclass(frozen=True)
class FreeFlyingParams:
    """Constants of one free-flying object (defaults: the ball).

    ===============  =========  =============================================================
    field            unit       meaning
    ===============  =========  =============================================================
    Ts               s          sampling period, 1/120 (paper, Sec. 4.1.2)
    gravity          m/s^2      9.81, along ``-z`` of the world frame
    mass             kg         total mass (water included)
    inertia          kg m^2     principal inertia of the rigid part about the reference point
    drag             kg/m       translational drag ``F = -drag |v| v``
    face_normal      -          body-frame unit normal of a flat face (racket)
    face_drag        kg/m       extra drag ``-face_drag (n.v)^2 v / |v|`` for flow onto the face
    rotational_drag  kg m^2     per body axis, ``tau_i = -c_i |w| w_i``
    grasp_offset     m          grasping point in the body frame (from the reference point)
    markers          m          three markers in the body frame, ``((x, y, z),) * 3``
    liquid_mass      kg         mass of the moving water (half-filled bottle, else 0)
    liquid_travel    m          largest axial shift of the water's centre from the reference
    ===============  =========  =============================================================
    """

    Ts: float = param(1 / 120, "s", _TS)
    gravity: float = param(9.81, "m/s^2", _G)
    mass: float = param(0.058, "kg", _OURS)
    inertia: tuple = param((4.2e-5, 4.2e-5, 4.2e-5), "kg m^2", _OURS)
    drag: float = param(1.0e-3, "kg/m", _OURS)
    face_normal: tuple = param((1.0, 0.0, 0.0), "-", _OURS)
    face_drag: float = param(0.0, "kg/m", _OURS)
    rotational_drag: tuple = param((0.0, 0.0, 0.0), "kg m^2", _OURS)
    grasp_offset: tuple = param((0.0, 0.0, 0.0), "m", _OURS)
    markers: tuple = param(((0.033, 0.0, 0.0), (0.0, 0.033, 0.0), (0.0, 0.0, 0.033)), "m",
                           "ours (the paper's ball carries no markers)")
    liquid_mass: float = param(0.0, "kg", _OURS)
    liquid_travel: float = param(0.0, "m", _OURS)

    def __post_init__(self):
        _check(self)


def _vector(params, name, shape):
    value = np.asarray(getattr(params, name), dtype=float)
    if value.shape != shape or not np.all(np.isfinite(value)):
        raise ValueError(f"FreeFlyingParams: parameter {name!r} must be finite of shape "
                         f"{shape}, got {getattr(params, name)!r}")
    return value


def _check(p) -> None:
    """Raise ``ValueError`` naming the first bad constant."""
    positive = {"Ts": p.Ts, "mass": p.mass}
    for name, value in positive.items():
        if not (np.isfinite(value) and value > 0):
            raise ValueError(f"FreeFlyingParams: parameter {name!r} must be > 0, got {value!r}")
    for name in ("gravity", "drag", "face_drag", "liquid_mass", "liquid_travel"):
        value = getattr(p, name)
        if not (np.isfinite(value) and value >= 0):
            raise ValueError(f"FreeFlyingParams: parameter {name!r} must be >= 0, got {value!r}")
    inertia = _vector(p, "inertia", (3,))
    if np.any(inertia <= 0) or 2 * inertia.max() > inertia.sum() * (1 + 1e-9):
        raise ValueError("FreeFlyingParams: parameter 'inertia' must be positive and satisfy "
                         f"the triangle inequality I_i <= I_j + I_k, got {p.inertia!r}")
    if np.linalg.norm(_vector(p, "face_normal", (3,))) < 1e-9:
        raise ValueError(f"FreeFlyingParams: parameter 'face_normal' must be non-zero, "
                         f"got {p.face_normal!r}")
    if np.any(_vector(p, "rotational_drag", (3,)) < 0):
        raise ValueError(f"FreeFlyingParams: parameter 'rotational_drag' must be >= 0, "
                         f"got {p.rotational_drag!r}")
    _vector(p, "grasp_offset", (3,))
    m = _vector(p, "markers", (3, 3))
    if np.linalg.norm(np.cross(m[1] - m[0], m[2] - m[0])) < 1e-6:
        raise ValueError(f"FreeFlyingParams: parameter 'markers' must not be collinear, "
                         f"got {p.markers!r}")
    if p.liquid_mass >= p.mass:
        raise ValueError(f"FreeFlyingParams: parameter 'liquid_mass' must be < mass "
                         f"({p.mass}), got {p.liquid_mass!r}")


# Bottle: 0.5 l PET, length L = 0.21 m, radius r = 0.033 m; solid water cylinder
# I_xx = m (3 r^2 + L^2) / 12, I_zz = m r^2 / 2; drag with C_d ~ 0.8 on the mean projected
# area ~0.01 m^2; rotational drag of a rod spun end over end, rho C_d d L^4 / 64.
# Half bottle: 0.025 kg shell (thin cylinder) + 0.25 kg water slug of length L/2 whose centre
# slides +-L/4 along the axis; ``inertia`` is the shell plus the slug about its own centre.
# Hammer: 0.6 kg, handle 0.30 m, head 0.1 m along x at the top; centre of mass near the head,
# grasp at the middle of the handle 0.10 m below it (paper: "the measuring point ... at the
# center of the handle, is noticeably removed from the center of mass").
# Racket: 0.17 kg, blade radius 0.075 m in the y-z plane, handle 0.10 m; flat plate
# (I_xx = I_yy + I_zz); face drag C_d = 1.17 on pi r^2, edge drag ~10 % of it.
PRESETS: dict[str, dict] = {
    "ball": {},
    "bottle": dict(mass=0.52, inertia=(2.05e-3, 2.05e-3, 2.83e-4), drag=4.8e-3,
                   rotational_drag=(2.4e-6, 2.4e-6, 1.0e-8), grasp_offset=(0.0, 0.0, 0.03),
                   markers=((0.033, 0.0, 0.06), (-0.033, 0.0, 0.0), (0.0, 0.033, -0.06))),
    "half-bottle": dict(mass=0.275, inertia=(4.0e-4, 4.0e-4, 1.63e-4), drag=4.8e-3,
                        rotational_drag=(2.4e-6, 2.4e-6, 1.0e-8),
                        grasp_offset=(0.0, 0.0, 0.03), liquid_mass=0.25, liquid_travel=0.0525,
                        markers=((0.033, 0.0, 0.06), (-0.033, 0.0, 0.0),
                                 (0.0, 0.033, -0.06))),
    "hammer": dict(mass=0.6, inertia=(4.0e-3, 4.5e-3, 5.0e-4), drag=2.0e-3,
                   rotational_drag=(5.0e-6, 5.0e-6, 2.0e-7), grasp_offset=(0.0, 0.0, -0.10),
                   markers=((0.05, 0.0, 0.04), (-0.04, 0.0, 0.04), (0.0, 0.015, -0.12))),
    "racket": dict(mass=0.17, inertia=(6.7e-4, 4.5e-4, 2.2e-4), drag=1.2e-3,
                   face_normal=(1.0, 0.0, 0.0), face_drag=1.1e-2,
                   rotational_drag=(1.0e-7, 1.0e-5, 1.0e-5), grasp_offset=(0.0, 0.0, -0.12),
                   markers=((0.0, 0.05, 0.05), (0.0, -0.05, 0.05), (0.0, 0.0, -0.12))),
}

_DEG, _KDEG = np.pi / 180 * 100, np.pi / 180 * 1000  # the tables' 10^2 deg, 10^3 deg/s

#: per object: (mean, std, range) of x, y, z [m], vx, vy, vz [m/s], roll, pitch, yaw [rad],
#: w1, w2, w3 [rad/s]; Kim & Billard 2012 Tables 2 (position, velocity), 3 (angles, angular
#: velocity) and 4 (ranges, read as max - min).  The ball has no orientation data: it takes the
#: full bottle's Table 3/4 rows (ours).
_SCALE = np.array([1, 1, 1, 1, 1, 1, _DEG, _DEG, _DEG, _KDEG, _KDEG, _KDEG])
_ROT_BOTTLE = ([0.27, -0.05, 0.00, -0.19, -0.06, 0.27], [1.37, 0.30, 1.23, 0.36, 0.50, 0.33],
               [4.63, 1.29, 5.88, 1.53, 1.61, 1.07])
_TABLES = {
    "ball": ([1.20, 0.71, 1.08, -3.84, -0.31, 3.53], [0.32, 0.05, 0.36, 1.26, 0.24, 0.83],
             [0.90, 0.15, 0.98, 4.16, 0.66, 2.89], _ROT_BOTTLE),
    "bottle": ([0.84, 0.77, 0.99, -3.15, -0.19, 3.88], [0.19, 0.03, 0.19, 0.77, 0.64, 0.91],
               [0.69, 0.13, 0.69, 2.78, 2.56, 3.81], _ROT_BOTTLE),
    "half-bottle": ([0.89, 0.78, 0.95, -3.56, -0.33, 3.84], [0.13, 0.06, 0.12, 0.74, 0.88, 0.60],
                    [0.51, 0.20, 0.51, 3.49, 3.60, 2.19],
                    ([-0.14, -0.03, 0.13, -0.28, 0.27, 0.24], [1.57, 0.31, 0.64, 0.21, 0.39, 0.31],
                     [5.10, 1.29, 3.04, 0.74, 1.29, 1.22])),
    "hammer": ([0.85, 0.70, 0.94, -3.07, -0.43, 3.26], [0.19, 0.05, 0.10, 0.59, 0.22, 0.69],
               [0.62, 0.17, 0.31, 2.18, 0.82, 2.87],
               ([0.05, 0.03, -0.36, -0.56, 0.19, 0.08], [1.12, 0.51, 1.38, 0.38, 0.28, 0.25],
                [3.59, 1.48, 5.97, 1.78, 1.24, 1.05])),
    "racket": ([0.90, 0.69, 0.96, -3.12, -0.37, 3.47], [0.18, 0.08, 0.23, 0.93, 0.55, 0.86],
               [0.74, 0.29, 1.01, 3.75, 1.82, 3.21],
               ([0.31, 0.07, -0.13, -0.43, 0.23, 0.25], [1.05, 0.35, 1.17, 0.21, 0.34, 0.29],
                [3.12, 1.30, 3.42, 0.74, 1.18, 0.95])),
}


def throw_statistics(obj: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(mean, std, range)`` of the 12 initial values of the object's throws (SI units)."""
    mean, std, rng, rot = _TABLES[obj]
    cat = [np.concatenate([a, b]) * _SCALE for a, b in zip((mean, std, rng), rot, strict=True)]
    return cat[0], cat[1], cat[2]
