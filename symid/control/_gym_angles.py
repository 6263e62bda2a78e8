"""Angles observed as (cos, sin) pairs, recognised in logged observations.

Many environments observe an angle as its cosine and sine, which spends two states (and two
models) on one degree of freedom and makes the models learn a circle.  Two observation
components are taken as the cosine and sine of one angle when ``o_i^2 + o_j^2 = 1`` in
every logged observation (to :data:`UNIT_TOL`) and they are not both constant.  The first of
the pair (the lower index, gymnasium's order) is taken as the cosine; an environment that
orders them the other way gets the angle's mirror image ``pi/2 - theta``, which models as
well -- or declare the adapter (:data:`~symid.control.ADAPTERS`).
"""

from __future__ import annotations

import numpy as np

from symid.control._gym_adapters import ObservationAdapter

UNIT_TOL = 1e-4
"""Largest ``|o_i^2 + o_j^2 - 1|`` over the log for a (cos, sin) pair (float32 observations
are exact to about 1e-7)."""


def recognised_angles(observations) -> list[tuple[int, int]]:
    """Pairs ``(i_cos, i_sin)`` of components that are an angle's cosine and sine.

    Parameters
    ----------
    observations : array-like of shape (K, n_obs)

    Returns
    -------
    list of (int, int)
        Disjoint pairs, ``i_cos < i_sin``, in order of ``i_cos``.

    Examples
    --------
    >>> t = np.linspace(0, 6, 50)
    >>> recognised_angles(np.stack([t, np.cos(t), np.sin(t)], axis=1))
    [(1, 2)]
    """
    obs = np.asarray(observations, dtype=float)
    if obs.ndim != 2 or len(obs) == 0:
        return []
    used: set[int] = set()
    pairs = []
    moving = np.ptp(obs, axis=0) > 0
    for i in range(obs.shape[1]):
        for j in range(i + 1, obs.shape[1]):
            if i in used or j in used or not (moving[i] or moving[j]):
                continue
            if np.max(np.abs(obs[:, i] ** 2 + obs[:, j] ** 2 - 1.0)) <= UNIT_TOL:
                pairs.append((i, j))
                used |= {i, j}
    return pairs


class AngleMap:
    """``to_state`` of :func:`angle_adapter`: each pair becomes ``atan2(sin, cos)`` at the
    cosine's place, the sine's component is dropped, the others are kept."""

    def __init__(self, pairs, n_obs: int):
        self.pairs = [(int(c), int(s)) for c, s in pairs]
        sines = {s for _, s in self.pairs}
        self.kept = [j for j in range(n_obs) if j not in sines]
        self.sine_of = dict(self.pairs)

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        columns = [np.arctan2(obs[..., self.sine_of[j]], obs[..., j]) if j in self.sine_of
                   else obs[..., j] for j in self.kept]
        return np.stack(columns, axis=-1)


def angle_adapter(raw: ObservationAdapter, pairs) -> ObservationAdapter:
    """The raw-observation adapter ``raw`` with each (cos, sin) pair of ``pairs`` made one
    periodic state ``theta_<i>_<j>`` in ``[-pi, pi)``."""
    if not pairs:
        return raw
    n = len(raw.state_names)
    angle_map = AngleMap(pairs, n)
    names, periodic, bounds = [], [], []
    for j in angle_map.kept:
        if j in angle_map.sine_of:
            names.append(f"theta_{j}_{angle_map.sine_of[j]}")
            periodic.append(True)
            bounds.append((-np.pi, np.pi))
        else:
            names.append(raw.state_names[j])
            periodic.append(raw.periodic[j])
            bounds.append(raw.bounds[j])
    shown = ", ".join(f"theta_{c}_{s} = atan2(o{s}, o{c})" for c, s in angle_map.pairs)
    return ObservationAdapter(tuple(names), tuple(periodic), tuple(bounds), angle_map,
                              raw.input_names, f"recognised (cos, sin) angles: {shown}; "
                              "other components as observed")
