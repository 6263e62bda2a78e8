"""What every benchmark system is: constants, continuous dynamics, a discrete step, protocols.

A system subclass declares its variables and bounds as class attributes, a frozen
``Params`` dataclass (each field with ``metadata={"unit": ..., "source": ...}``), the
continuous-time ``dynamics(x, u)`` and its data-collection protocols.  The base class
owns the ritual: the discrete step (Euler or RK4 with substeps, input held), angle
wrapping, free-run simulation with a divergence check, and turning simulated runs
into a :class:`symid.data.Dataset`.
"""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from symid import integrate
from symid.data import Dataset, wrap_angle


def describe_params(params) -> list[tuple[str, float, str, str]]:
    """``(name, value, unit, source)`` for every field of a ``Params`` dataclass."""
    return [(f.name, getattr(params, f.name), f.metadata.get("unit", ""),
             f.metadata.get("source", "")) for f in dataclasses.fields(params)]


def param(default, unit: str, source: str):
    """A dataclass field carrying its unit and where the value comes from."""
    return dataclasses.field(default=default, metadata={"unit": unit, "source": source})


class System:
    """Base class of the simulators.

    Parameters
    ----------
    params : Params, optional
        The system's constants; the documented defaults when omitted.
    **overrides
        Individual constants to change, e.g. ``Pendulum(b=2e-5)``.
    """

    name: ClassVar[str] = ""
    Params: ClassVar[type]
    state_names: ClassVar[tuple[str, ...]] = ()
    input_names: ClassVar[tuple[str, ...]] = ()
    #: measured variables when not the whole state (e.g. the hopper's body height)
    output_names: ClassVar[tuple[str, ...] | None] = None
    #: variables some protocols record besides the states (e.g. magman's distance ``y``
    #: to the active coil)
    derived_names: ClassVar[tuple[str, ...]] = ()
    angles: ClassVar[tuple[str, ...]] = ()
    state_bounds: ClassVar[tuple[tuple[float, float], ...]] = ()
    input_bounds: ClassVar[tuple[tuple[float, float], ...]] = ()
    integrator: ClassVar[str] = "rk4"
    substeps: ClassVar[int] = 4
    #: protocol name -> name of the method that implements it
    protocols: ClassVar[dict[str, str]] = {}
    default_protocol: ClassVar[str] = ""

    def __init__(self, params=None, **overrides):
        base = params if params is not None else self.Params()
        try:
            self.params = dataclasses.replace(base, **overrides)
        except TypeError:
            known = [f.name for f in dataclasses.fields(base)]
            bad = sorted(set(overrides) - set(known))
            raise ValueError(f"{type(self).__name__} has no parameter(s) {bad}; "
                             f"known: {known}") from None

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.params!r})"

    # -------------------------------------------------------------- dynamics
    @property
    def Ts(self) -> float:
        """Sampling period in seconds."""
        return float(self.params.Ts)

    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_inputs(self) -> int:
        return len(self.input_names)

    def dynamics(self, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Continuous-time ``xdot = f(x, u)``, vectorised over leading dimensions (the hook
        every system implements)."""
        raise NotImplementedError(f"{type(self).__name__} does not define dynamics(x, u)")

    def step(self, x, u) -> np.ndarray:
        """The state one sampling period later (input held), angles wrapped."""
        nxt = integrate.step(self.dynamics, x, u, self.Ts, self.integrator, self.substeps)
        return self.wrap(nxt)

    def wrap(self, x) -> np.ndarray:
        """``x`` with the angle variables wrapped to ``[-pi, pi)``."""
        x = np.array(x, dtype=float)
        for name in self.angles:
            if name in self.state_names:
                j = self.state_names.index(name)
                x[..., j] = wrap_angle(x[..., j])
        return x

    def _inputs(self, U, lead: tuple) -> np.ndarray:
        """``U`` reshaped to ``lead + (n_inputs,)``; a system without inputs keeps the
        leading dimensions ``U`` has (``-1`` cannot be inferred from zero elements)."""
        U = np.asarray(U, dtype=float)
        if self.n_inputs == 0:
            return U.reshape(U.shape[:len(lead)] + (0,))
        return U.reshape(*lead, self.n_inputs)

    def simulate(self, x0, U) -> np.ndarray:
        """Free run from ``x0`` under inputs ``U`` (shape ``(T, m)``); returns ``(T + 1, n)``.

        Raises :class:`symid.integrate.SimulationDiverged` naming the step and
        variable when the state stops being finite.
        """
        U = self._inputs(U, (-1,))
        X = np.empty((U.shape[0] + 1, self.n_states))
        X[0] = np.asarray(x0, dtype=float)
        integrate.check_finite_state(X[0], 0, self.state_names)
        for k in range(U.shape[0]):
            X[k + 1] = self.step(X[k], U[k])
            integrate.check_finite_state(X[k + 1], k + 1, self.state_names)
        return X

    def simulate_many(self, X0, U) -> np.ndarray:
        """Free runs of a batch: ``X0`` of shape ``(B, n)``, ``U`` of ``(B, T, m)``.

        Returns ``(B, T + 1, n)``; one vectorised step per sample time for the whole batch.
        """
        X0 = np.asarray(X0, dtype=float).reshape(-1, self.n_states)
        U = self._inputs(U, (len(X0), -1))
        X = np.empty((len(X0), U.shape[1] + 1, self.n_states))
        X[:, 0] = X0
        integrate.check_finite_state(X0, 0, self.state_names)
        for k in range(U.shape[1]):
            X[:, k + 1] = self.step(X[:, k], U[:, k])
            integrate.check_finite_state(X[:, k + 1], k + 1, self.state_names)
        return X

    def outputs(self, X) -> np.ndarray:
        """Noise-free measured outputs of states ``X`` (the whole state by default)."""
        return np.asarray(X, dtype=float)

    # -------------------------------------------------------------- sampling helpers
    def initial_state(self, rng: np.random.Generator) -> np.ndarray:
        """A random initial state, uniform in ``state_bounds``."""
        b = np.asarray(self.state_bounds, dtype=float)
        return rng.uniform(b[:, 0], b[:, 1])

    def random_inputs(self, n: int, rng: np.random.Generator, hold: int = 1) -> np.ndarray:
        """``n`` inputs uniform in ``input_bounds``, each value held for ``hold`` steps."""
        b = np.asarray(self.input_bounds, dtype=float)
        n_draws = -(-n // hold)
        draws = rng.uniform(b[:, 0], b[:, 1], size=(n_draws, b.shape[0]))
        return np.repeat(draws, hold, axis=0)[:n]

    # -------------------------------------------------------------- protocols
    def collect(self, protocol: str | None = None, seed=None, **options) -> Dataset:
        """Run a data-collection protocol; returns a :class:`symid.data.Dataset`.

        Parameters
        ----------
        protocol : str, optional
            One of ``protocols`` (default ``default_protocol``).
        seed : int or numpy Generator, optional
        **options
            Passed to the protocol (e.g. ``duration``, ``noise_std``).
        """
        name = protocol or self.default_protocol
        if name not in self.protocols:
            raise ValueError(f"{type(self).__name__} has no protocol {name!r}; "
                             f"known: {sorted(self.protocols)}")
        rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        return getattr(self, self.protocols[name])(rng, **options)

    def to_dataset(self, runs, *, measured=None, names=None) -> Dataset:
        """A :class:`Dataset` of simulated runs, one sequence per run.

        Parameters
        ----------
        runs : list of (X, U)
            ``X`` of shape ``(T + 1, n)`` (states), ``U`` of shape ``(T, m)``.  The
            last row holds the last input (still applied when the log ends).
        measured : list of ndarray, optional
            What is recorded instead of ``X`` for each run (e.g. with noise), of
            shape ``(T + 1, len(names))``.
        names : sequence of str, optional
            Column names of ``measured`` (default: the state names, or the output
            names when the system declares them).
        """
        import pandas as pd

        cols = list(names or self.state_names)
        blocks, seq, steps = [], [], []
        for i, (X, U) in enumerate(runs):
            rec = np.asarray(X if measured is None else measured[i], dtype=float)
            rec = rec.reshape(len(rec), -1)
            U = np.asarray(U, dtype=float).reshape(-1, self.n_inputs)
            U = np.vstack([U, U[-1:]]) if len(U) else np.zeros((len(rec), self.n_inputs))
            blocks.append(np.hstack([rec, U]))
            seq.append(np.full(len(rec), i))
            steps.append(np.arange(len(rec)))
        frame = pd.DataFrame(np.vstack(blocks), columns=cols + list(self.input_names))
        frame.insert(0, "t", np.concatenate(steps) * self.Ts)
        frame.insert(0, "sequence", np.concatenate(seq))
        outputs = [c for c in cols if c in (self.output_names or ())]
        states = [c for c in cols if c not in outputs]
        return Dataset(frame, states=states, inputs=list(self.input_names), outputs=outputs,
                       Ts=self.Ts, angles=[a for a in self.angles if a in cols],
                       time="t", sequence="sequence")
