"""The prior knowledge of Kubalik, Derner & Babuska (2021), Secs. 5.1.3, 5.2.3, 5.3.3."""

from __future__ import annotations

import numpy as np

from symid.prior._constraints import Equality, Invariant
from symid.prior._knowledge import PriorKnowledge

PI = np.pi
DRONE_TILT = (-PI / 15, PI / 15)


def turtlebot_prior(variable: str, n_samples: int = 50) -> PriorKnowledge:
    """TurtleBot, inputs ``(x, y, phi, vf, va)``: invariants a)-d) for one state.

    a) at rest (vf = va = 0) neither position changes; b) axis-parallel moves keep x
    (phi = +-pi/2) or y (phi = 0, pi); c) turning on the spot (vf = 0) keeps the
    position; d) going straight (va = 0) keeps the heading.  50 samples per type;
    a type with two pinned headings splits its samples between them.
    """
    half = n_samples // 2
    if variable == "x":
        return PriorKnowledge([
            Invariant("x", {"vf": 0.0, "va": 0.0}, n_samples=n_samples),
            Invariant("x", {"phi": -PI / 2, "va": 0.0}, n_samples=half),
            Invariant("x", {"phi": PI / 2, "va": 0.0}, n_samples=n_samples - half),
            Invariant("x", {"vf": 0.0}, n_samples=n_samples)])
    if variable == "y":
        return PriorKnowledge([
            Invariant("y", {"vf": 0.0, "va": 0.0}, n_samples=n_samples),
            Invariant("y", {"phi": 0.0, "va": 0.0}, n_samples=half),
            Invariant("y", {"phi": PI, "va": 0.0}, n_samples=n_samples - half),
            Invariant("y", {"vf": 0.0}, n_samples=n_samples)])
    if variable == "phi":
        return PriorKnowledge([Invariant("phi", {"va": 0.0}, n_samples=n_samples)])
    raise ValueError(f"the TurtleBot has states x, y, phi; got {variable!r}")


def drone_prior(variable: str, n_samples: int = 100) -> PriorKnowledge:
    """Drone, inputs ``(v, theta, phi, psi)`` with ``v`` the modelled velocity.

    a) sideways moves: zero pitch, roll in [-pi/15, pi/15], heading along the other
    axis -> the modelled velocity stays 0; b) forward/backward moves: zero roll,
    pitch in [-pi/15, pi/15].  100 samples per type, split between two headings.
    """
    if variable not in ("vx", "vy"):
        raise ValueError(f"the drone's prior knowledge is for vx and vy; got {variable!r}")
    half = n_samples // 2
    side, forward = ((0.0, PI), (-PI / 2, PI / 2)) if variable == "vx" else (
        (-PI / 2, PI / 2), (0.0, PI))
    out = []
    for psis, free in ((side, "phi"), (forward, "theta")):
        fixed = "theta" if free == "phi" else "phi"
        for psi, n in zip(psis, (half, n_samples - half), strict=True):
            out.append(Equality(0.0, at={variable: 0.0, fixed: 0.0, "psi": psi},
                                domain={free: DRONE_TILT}, n_samples=n))
    return PriorKnowledge(out)


def magman_prior() -> PriorKnowledge:
    """Magman, inputs ``(y, v)``: at rest above the active coil the ball stays there."""
    return PriorKnowledge([Equality(0.0, at={"y": 0.0, "v": 0.0}, n_samples=1)])


def pendulum_prior() -> dict[str, PriorKnowledge]:
    """Pendulum, inputs ``(alpha, omega, u)``: its two equilibria, per next-state model.

    Ours (no paper gives it): hanging down (``alpha = 0``) and upright
    (``alpha = pi``) at rest with no input, the pendulum stays where it is, so
    ``alpha_next = alpha`` and ``omega_next = 0`` there.  Five seconds of random input
    from rest never visit the upright position; the constraint fixes the learned
    model where the swing-up ends.
    """
    rest = {"omega": 0.0, "u": 0.0}
    return {
        "alpha": PriorKnowledge([Equality(0.0, at={"alpha": 0.0, **rest}),
                                 Equality(float(PI), at={"alpha": float(PI), **rest})]),
        "omega": PriorKnowledge([Equality(0.0, at={"alpha": 0.0, **rest}),
                                 Equality(0.0, at={"alpha": float(PI), **rest})]),
    }


PAPER_PRIORS = ("turtlebot", "drone", "magman")
"""Systems with prior knowledge from Kubalik, Derner & Babuska (2021), Secs. 5.1.3-5.3.3."""


def paper_prior(system: str, variable: str) -> PriorKnowledge:
    """The published prior knowledge of ``variable`` of ``system`` (:data:`PAPER_PRIORS`)."""
    if system not in PAPER_PRIORS:
        raise ValueError(f"unknown prior {system!r}; known: {list(PAPER_PRIORS)}")
    if system == "magman":
        if variable != "y":
            raise ValueError(f"the magman prior is for y; got {variable!r}")
        return magman_prior()
    return {"turtlebot": turtlebot_prior, "drone": drone_prior}[system](variable)
