"""The cart-pole of PILCO's swing-up benchmark: a rod on a cart with friction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from symid.data import Dataset
from symid.systems._base import System, param
from symid.systems._registry import register

_PILCO = "Deisenroth & Rasmussen, PILCO (ICML 2011), cart-pole scenario of its software"


@dataclass(frozen=True)
class CartPoleParams:
    """Constants of the cart-pole (defaults: PILCO's cart-pole scenario).

    =====  =========  =======  ==========================================
    field  unit       default  meaning
    =====  =========  =======  ==========================================
    Ts     s          0.1      sampling period
    M      kg         0.5      mass of the cart
    m      kg         0.5      mass of the pole (a uniform rod)
    l      m          0.5      length of the pole
    b      N s/m      0.1      friction between cart and ground
    g      m/s^2      9.82     gravitational acceleration
    =====  =========  =======  ==========================================
    """

    Ts: float = param(0.1, "s", _PILCO)
    M: float = param(0.5, "kg", _PILCO)
    m: float = param(0.5, "kg", _PILCO)
    l: float = param(0.5, "m", _PILCO)  # noqa: E741 -- the paper's symbol
    b: float = param(0.1, "N s/m", _PILCO)
    g: float = param(9.82, "m/s^2", _PILCO)


def dynamics(state, u, params: CartPoleParams) -> np.ndarray:
    """``d/dt (x, x_dot, theta, theta_dot)`` with ``theta = 0`` hanging down.

    The equations of motion of a uniform rod pivoting on a cart pushed by the force
    ``u`` against viscous friction (PILCO's cart-pole).
    """
    state = np.asarray(state, dtype=float)
    u = np.asarray(u, dtype=float)[..., 0]
    p = params
    v, th, w = state[..., 1], state[..., 2], state[..., 3]
    s, c = np.sin(th), np.cos(th)
    total = p.M + p.m
    acc = ((2 * p.m * p.l * w ** 2 * s + 3 * p.m * p.g * s * c + 4 * u - 4 * p.b * v)
           / (4 * total - 3 * p.m * c ** 2))
    alpha = ((-3 * p.m * p.l * w ** 2 * s * c - 6 * total * p.g * s - 6 * (u - p.b * v) * c)
             / (4 * p.l * total - 3 * p.m * p.l * c ** 2))
    return np.stack([v, acc, w, alpha], axis=-1)


@register
class CartPole(System):
    """Cart-pole swing-up (PILCO's benchmark), RK4, ``Ts = 0.1`` s.

    ==========  ======  ==============  ======================================
    name        unit    sampling range  meaning
    ==========  ======  ==============  ======================================
    x           m       [-1, 1]         cart position
    x_dot       m/s     [-2, 2]         cart velocity
    theta       rad     [-pi, pi)       pole angle, 0 hanging down (periodic)
    theta_dot   rad/s   [-6, 6]         pole angular velocity
    u           N       [-10, 10]       force on the cart (input)
    ==========  ======  ==============  ======================================

    An episode starts hanging at rest (each state within 0.05 of 0); the task is to
    swing the pole up (``theta = +-pi``) and balance it with the cart near 0.

    Examples
    --------
    >>> pole = CartPole()
    >>> pole.step([0.0, 0.0, 0.0, 0.0], [10.0]).round(3).tolist()
    [0.078, 1.515, -0.228, -4.296]
    """

    name = "cart-pole"
    Params = CartPoleParams
    state_names = ("x", "x_dot", "theta", "theta_dot")
    input_names = ("u",)
    state_bounds = ((-1.0, 1.0), (-2.0, 2.0), (-np.pi, np.pi), (-6.0, 6.0))
    input_bounds = ((-10.0, 10.0),)
    angles = ("theta",)
    integrator = "rk4"
    substeps = 4
    protocols = {"random": "_protocol_random"}
    default_protocol = "random"

    def dynamics(self, x, u) -> np.ndarray:
        return dynamics(x, u, self.params)

    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        """Hanging at rest, each state within 0.05 of 0."""
        return rng.uniform(-0.05, 0.05, self.n_states)

    def _protocol_random(self, rng, n_sequences: int = 1, n_steps: int = 50,
                         hold: int = 1) -> Dataset:
        """Random forces from the hanging state (``n_steps`` of ``Ts``)."""
        runs = []
        for _ in range(n_sequences):
            U = self.random_inputs(n_steps, rng, hold)
            runs.append((self.simulate(self.initial_state(rng), U), U))
        return self.to_dataset(runs)
