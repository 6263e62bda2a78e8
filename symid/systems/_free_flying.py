"""Objects thrown through the air (Kim & Billard 2012): a Newton-Euler rigid body with drag.

State (13), world frame ``z`` up, body frame as in :mod:`symid.systems._free_flying_params`:

=========================  =========  ==========================================================
state                      unit       meaning
=========================  =========  ==========================================================
``x, y, z``                m          centre of mass (of the whole object, water included)
``vx, vy, vz``             m/s        its velocity
``qw, qx, qy, qz``         -          unit quaternion, scalar first, body to world
``wx, wy, wz``             rad/s      angular velocity in the body frame
=========================  =========  ==========================================================

No inputs.  ``m a = m g - drag |v| v - face_drag (n.v)^2 v/|v|`` (``n`` the racket face normal in
the world frame), ``qdot = q (x) (0, w) / 2`` and ``d(I w)/dt = -w x (I w) + tau`` with
``tau_i = -c_i |w| w_i``.  For the half-filled bottle ``I`` depends on the orientation: the
water, a slug of mass ``m_l``, sits on the bottle axis at ``s = -liquid_travel * cos(tilt)``
(the low end when upright, the cap end upside down; ours) and adds ``mu s^2`` (``mu`` the
reduced mass of shell and water) to the inertia about the two transverse axes; the form
``d(I w)/dt`` keeps the angular momentum, not the energy (the water's shift does work).  The
water is placed quasi-statically as if gravity held it (in real free fall it is weightless and
sloshes); the model only has to make the inertia, and the centre of mass relative to the
bottle, depend smoothly on the orientation, as the paper describes (Sec. 4.1.1).  Drag acts at
the centre of mass.  RK4 with 4 substeps per ``Ts = 1/120 s``, the quaternion renormalised
after each step.  There is no floor: a 1.5 s throw ends a few metres below its release.

Recording (protocol ``"throws"``): three markers fixed to the rigid part, Gaussian noise
(``noise_std``, default 1 mm, ours), optionally missing (``dropout``: probability that a marker
is lost in a frame, NaN).  The pose of the rigid part is fitted to the markers (Kabsch) and the
grasping point's position ``gx, gy, gz`` and quaternion ``gqw..gqz`` are the recorded states;
the markers ``m1x..m3z`` are the outputs.  Recorded quaternions are sign-continuous (``q`` and
``-q`` are the same rotation; each is flipped to have a positive dot product with the previous
valid frame, the first has ``qw >= 0``).

References
----------
S. Kim, A. Billard, "Estimating the non-linear dynamics of free-flying objects", Robotics and
Autonomous Systems 60 (2012) 1108-1122, Sec. 4.1 and Tables 2-4.
"""

from __future__ import annotations

import numpy as np

from symid import integrate
from symid._utils._params import Interval, check_params
from symid.data import Dataset
from symid.systems import _free_flying_kinematics as kin
from symid.systems import _free_flying_physics as physics
from symid.systems._base import System
from symid.systems._free_flying_params import PRESETS, FreeFlyingParams, throw_statistics
from symid.systems._registry import register

_MARKERS = tuple(f"m{i}{a}" for i in (1, 2, 3) for a in "xyz")
_GRASP = ("gx", "gy", "gz", "gqw", "gqx", "gqy", "gqz")
_OPTIONS = {"n_throws": Interval(int, 1), "duration": Interval(float, 0.0, closed="neither"),
            "noise_std": Interval(float, 0.0), "dropout": Interval(float, 0.0, 1.0, "left")}


@register
class FreeFlyingObject(System):
    """One of the five thrown objects of Kim & Billard (2012).

    Parameters
    ----------
    object : {"ball", "bottle", "half-bottle", "hammer", "racket"}
        Which preset of :data:`symid.systems._free_flying_params.PRESETS` to start from.
    params : FreeFlyingParams, optional
        All constants at once (then ``object`` only chooses the throw statistics).
    **overrides
        Individual constants, e.g. ``FreeFlyingObject("racket", face_drag=0.0)``.

    Examples
    --------
    >>> from symid.systems import make
    >>> hammer = make("free-flying", object="hammer")
    >>> data = hammer.collect("throws", seed=0, n_throws=2, duration=0.5)
    >>> data.states[:3], len(data.frame)
    (('gx', 'gy', 'gz'), 122)
    """

    name = "free-flying"
    Params = FreeFlyingParams
    state_names = ("x", "y", "z", "vx", "vy", "vz", "qw", "qx", "qy", "qz", "wx", "wy", "wz")
    input_names = ()
    output_names = _MARKERS
    derived_names = _GRASP + ("roll", "pitch", "yaw")
    state_bounds = ((-3.0, 3.0),) * 3 + ((-8.0, 8.0),) * 3 + ((-1.0, 1.0),) * 4 + \
        ((-25.0, 25.0),) * 3
    input_bounds = ()
    protocols = {"throws": "_protocol_throws"}
    default_protocol = "throws"

    def __init__(self, object: str = "ball", params=None, **overrides):
        if object not in PRESETS:
            raise ValueError(f"FreeFlyingObject: parameter 'object' must be one of "
                             f"{sorted(PRESETS)}, got {object!r}")
        self.object = object
        super().__init__(params if params is not None else FreeFlyingParams(**PRESETS[object]),
                         **overrides)

    def __repr__(self) -> str:
        return f"FreeFlyingObject(object={self.object!r}, params={self.params!r})"

    # -------------------------------------------------------------- physics
    def dynamics(self, x, u=None) -> np.ndarray:
        """``xdot`` of states ``x`` of shape ``(..., 13)`` (``u`` is ignored: no inputs)."""
        return physics.dynamics(x, u, self.params)

    def acceleration(self, v, R) -> np.ndarray:
        """Linear acceleration ``(..., 3)`` of the centre of mass at velocity ``v``."""
        return physics.acceleration(v, R, self.params)

    def inertia(self, R, w):
        """Body-frame principal inertia and its rate, both ``(..., 3)``, at rotation ``R``."""
        return physics.inertia(R, w, self.params)

    def step(self, x, u=None) -> np.ndarray:
        """The state one ``Ts`` later (RK4, 4 substeps), quaternion renormalised."""
        nxt = integrate.step(self.dynamics, x, u, self.Ts, self.integrator, self.substeps)
        nxt[..., 6:10] /= np.linalg.norm(nxt[..., 6:10], axis=-1, keepdims=True)
        return nxt

    def simulate_throws(self, X0, n_steps: int) -> np.ndarray:
        """Free flights of a batch ``X0`` ``(B, 13)``; returns ``(B, n_steps + 1, 13)``.

        Raises :class:`symid.integrate.SimulationDiverged` when a state stops being finite.
        """
        X0 = np.asarray(X0, dtype=float).reshape(-1, self.n_states)
        return self.simulate_many(X0, np.zeros((len(X0), n_steps, 0)))

    # -------------------------------------------------------------- body points
    def body_offset(self, X, point) -> np.ndarray:
        """Body-frame vector ``(..., 3)`` from the centre of mass to a point of the rigid part."""
        return physics.body_offset(X, point, self.params)

    def grasp_kinematics(self, X) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """World position, velocity and acceleration of the grasping point, each ``(..., 3)``."""
        return physics.point_kinematics(X, self.params.grasp_offset, self.params)

    def grasp_orientation(self, X) -> tuple[np.ndarray, np.ndarray]:
        """Unit quaternion ``(..., 4)`` and roll-pitch-yaw (ZYX) angles ``(..., 3)``, radians."""
        q = np.asarray(X, dtype=float)[..., 6:10]
        q = q / np.linalg.norm(q, axis=-1, keepdims=True)
        return q, kin.quat_to_euler(q)

    def markers(self, X) -> np.ndarray:
        """Noise-free world positions of the three markers, ``(..., 3, 3)``."""
        X = np.asarray(X, dtype=float)
        R = kin.rotation(X[..., 6:10])
        offsets = [physics.body_offset(X, m, self.params) for m in self.params.markers]
        return np.stack([X[..., :3] + (R @ r[..., None])[..., 0] for r in offsets], axis=-2)

    def outputs(self, X) -> np.ndarray:
        """The nine marker coordinates ``m1x .. m3z``, ``(..., 9)``."""
        M = self.markers(X)
        return M.reshape(M.shape[:-2] + (9,))

    # -------------------------------------------------------------- throws
    def throw_values(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` draws ``(n, 12)`` of the object's initial values (Tables 2-4, SI units).

        Columns: the grasping point's ``x, y, z`` and ``vx, vy, vz``, roll, pitch, yaw and the
        body angular velocity ``w1, w2, w3``.  Each is drawn independently from a normal
        truncated to ``mean +- range / 2`` whose scale makes the truncated standard deviation
        the table's (uniform on the interval when the table's deviation exceeds what a
        truncation can reach, ``range / sqrt(12)``; ours).
        """
        mean, std, width = throw_statistics(self.object)
        return kin.truncated_normal(rng, mean, std, width / 2, n)

    def initial_states(self, n: int, rng: np.random.Generator) -> np.ndarray:
        """``n`` initial states ``(n, 13)`` whose grasping point follows :meth:`throw_values`."""
        draws = self.throw_values(n, rng)
        X = np.concatenate([np.zeros((n, 6)), kin.euler_to_quat(draws[:, 6:9]),
                            draws[:, 9:12]], axis=1)
        g, gdot, _ = self.grasp_kinematics(X)  # grasp point of the body at rest at the origin
        X[:, :3] = draws[:, :3] - g
        X[:, 3:6] = draws[:, 3:6] - gdot
        return X

    def record_throws(self, rng, n_throws: int = 20, duration: float = 1.5,
                      noise_std: float = 1e-3, dropout: float = 0.0):
        """Simulated throws and what the motion capture records of them.

        Parameters
        ----------
        rng : int or numpy.random.Generator
        n_throws : int
        duration : float
            Length of each throw in seconds (``round(duration / Ts)`` steps).
        noise_std : float
            Standard deviation of the Gaussian marker noise in metres (default 1 mm, ours).
        dropout : float
            Probability that a marker is lost (NaN) in a frame, in ``[0, 1)``.

        Returns
        -------
        X : ndarray of shape (n_throws, T + 1, 13)
            True states.
        recorded : ndarray of shape (n_throws, T + 1, 16)
            ``gx, gy, gz, gqw, gqx, gqy, gqz`` fitted to the noisy markers, then the markers
            ``m1x .. m3z``; NaN in every frame where a marker was lost.
        """
        rng = np.random.default_rng(rng)  # an int seed or a Generator (used as is)
        check_params("FreeFlyingObject protocol 'throws'", dict(
            n_throws=n_throws, duration=float(duration), noise_std=float(noise_std),
            dropout=float(dropout)), _OPTIONS)
        n_steps = max(1, int(round(duration / self.Ts)))
        X = self.simulate_throws(self.initial_states(n_throws, rng), n_steps)
        M = self.markers(X) + rng.normal(scale=noise_std, size=X.shape[:2] + (3, 3))
        M[rng.random(M.shape[:-1]) < dropout] = np.nan
        origin, R = kin.fit_pose(M, np.asarray(self.params.markers, dtype=float))
        g = origin + (R @ np.asarray(self.params.grasp_offset, dtype=float))
        M = np.where(np.isnan(g)[..., None], np.nan, M)  # a frame with a lost marker is lost
        q = kin.continuous_sign(kin.quat_from_rotation(R))
        return X, np.concatenate([g, q, M.reshape(M.shape[:2] + (9,))], axis=-1)

    def _protocol_throws(self, rng, n_throws: int = 20, duration: float = 1.5,
                         noise_std: float = 1e-3, dropout: float = 0.0):
        """20 throws of 1.5 s at 120 Hz (paper, Sec. 4.1.2), one sequence per throw.

        States ``gx .. gqz`` (grasping point from the markers), outputs ``m1x .. m3z``.  With
        ``dropout > 0`` the Dataset drops the frames with a lost marker (``drop_nan=True``: a
        warning, throws split at the gaps); :meth:`record_throws` keeps the NaN frames.
        """
        import pandas as pd

        _, recorded = self.record_throws(rng, n_throws, duration, noise_std, dropout)
        n, T, k = recorded.shape
        frame = pd.DataFrame(recorded.reshape(n * T, k), columns=_GRASP + _MARKERS)
        frame.insert(0, "t", np.tile(np.arange(T) * self.Ts, n))
        frame.insert(0, "sequence", np.repeat(np.arange(n), T))
        return Dataset(frame, states=_GRASP, outputs=_MARKERS, Ts=self.Ts, time="t",
                       sequence="sequence", drop_nan=dropout > 0)
