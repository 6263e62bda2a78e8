"""``Dataset``: logged trajectories of a dynamic system, split into sequences.

A dataset is a table with one row per sample: the state ``x_k`` (or the measured
outputs ``y_k``) and the input ``u_k`` applied from sample ``k`` to ``k + 1``,
grouped into sequences (independent runs).  Everything a learner needs is derived
per sequence, so no transition, difference or lag ever crosses a sequence boundary.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd

from symid._utils._optional import require
from symid.data import _derivatives
from symid.data._validate import check_columns, check_time, clean_nan, group_rows

TARGETS = ("next", "delta", "derivative")
SEQUENCE, STEP = "sequence", "k"


def wrap_angle(a):
    """Wrap angles to ``[-pi, pi)``."""
    return (np.asarray(a, dtype=float) + np.pi) % (2.0 * np.pi) - np.pi


class Dataset:
    """Trajectories of states / outputs and inputs, sampled every ``Ts`` seconds.

    Parameters
    ----------
    frame : pandas.DataFrame
        One row per sample.
    states, inputs, outputs : sequence of str
        Column names.  ``outputs`` are measured variables for input-output (NARX)
        models when the state is not measured.
    Ts : float, optional
        Sampling period (s).  Inferred from ``time`` when omitted; checked against it
        when both are given.
    angles : sequence of str
        Periodic variables (rad), wrapped to ``[-pi, pi)``.
    time : str, optional
        Column of sample times; must increase by ``Ts`` (within 5 % jitter) within each sequence.
    sequence : str, optional
        Column of sequence ids (runs); rows of one id keep their order.  Without it
        the whole table is one sequence.
    drop_nan : bool, default=False
        Drop rows with missing values (with a warning that counts them) instead of
        raising.  A dropped row splits its sequence, so no transition spans the gap.

    Examples
    --------
    >>> import numpy as np, pandas as pd
    >>> frame = pd.DataFrame({"x": [0.0, 1.0, 3.0], "u": [1.0, 2.0, 0.0]})
    >>> data = Dataset(frame, states=["x"], inputs=["u"], Ts=0.1)
    >>> X, Y = data.transitions("delta")
    >>> Y["x"].tolist()
    [1.0, 2.0]
    """

    resampling = None
    """How a dataset read from a robot log was resampled (a ``LogResampling``, see
    :meth:`from_mcap`); ``None`` otherwise."""

    resampling = None
    """How a robot log was resampled into this dataset (a :class:`~symid.data.LogResampling`
    set by :meth:`from_mcap` and :meth:`from_rosbag`); None for a table."""

    def __init__(self, frame: pd.DataFrame, *, states: Sequence[str] = (),
                 inputs: Sequence[str] = (), outputs: Sequence[str] = (), Ts: float | None = None,
                 angles: Sequence[str] = (), time: str | None = None,
                 sequence: str | None = None, drop_nan: bool = False):
        if not isinstance(frame, pd.DataFrame):
            raise TypeError(f"Dataset needs a pandas DataFrame, got {type(frame).__name__}; "
                            "use Dataset.from_arrays for arrays")
        self.states = tuple(states)
        self.inputs = tuple(inputs)
        self.outputs = tuple(outputs)
        self.angles = tuple(angles)
        if not self.states and not self.outputs:
            raise ValueError("a Dataset needs at least one state or output column")
        variables = list(self.states + self.inputs + self.outputs)
        reserved = [v for v in variables if v in (SEQUENCE, STEP, "t")]
        if reserved:
            raise ValueError(f"variable name(s) {reserved} are reserved for the columns "
                             f"{[SEQUENCE, STEP, 't']}; rename them")
        check_columns(frame, variables, time, sequence, self.angles)
        if len(frame) == 0:
            raise ValueError(f"the table has no data rows (only the columns "
                             f"{[str(c) for c in frame.columns]})")
        seq = (frame[sequence].to_numpy() if sequence is not None
               else np.zeros(len(frame), dtype=int))
        if pd.isna(seq).any():
            where = np.flatnonzero(pd.isna(seq))
            raise ValueError(f"sequence column {sequence!r} has no id in {where.size} row(s) "
                             f"(first: row {int(where[0])})")
        keep = [c for c in variables if c not in (time, sequence)]
        order = group_rows(seq)  # rows of one sequence together; messages name user rows
        table = frame[keep].astype(float).iloc[order].reset_index(drop=True)
        seq = seq[order]
        t = frame[time].to_numpy(dtype=float)[order] if time is not None else None
        table, seq, t, rows = clean_nan(table, seq, t, drop_nan, order)
        self.Ts = check_time(t, seq, Ts, rows)
        self._warn_angles(table)
        for a in self.angles:
            table[a] = wrap_angle(table[a].to_numpy())
        table.insert(0, STEP, _steps(seq))
        table.insert(0, SEQUENCE, seq)
        self.frame = table

    # ------------------------------------------------------------ construction
    @classmethod
    def from_arrays(cls, X, U=None, *, Ts: float, states: Sequence[str] | None = None,
                    inputs: Sequence[str] | None = None, sequence_ids=None,
                    angles: Sequence[str] = (), outputs: bool = False) -> Dataset:
        """A dataset from a state (or, with ``outputs=True``, output) array and inputs.

        Parameters
        ----------
        X : array_like of shape (n_samples, n_states)
        U : array_like of shape (n_samples, n_inputs), optional
        Ts : float
        states, inputs : sequence of str, optional
            Names (default ``x0, x1, ...`` and ``u0, u1, ...``).
        sequence_ids : array_like of shape (n_samples,), optional
        """
        X = np.asarray(X, dtype=float)
        X = X.reshape(len(X), -1)
        names = list(states) if states is not None else [f"x{i}" for i in range(X.shape[1])]
        frame = pd.DataFrame(X, columns=names)
        in_names: list[str] = []
        if U is not None:
            U = np.asarray(U, dtype=float).reshape(len(X), -1)
            in_names = list(inputs) if inputs is not None else [f"u{i}" for i in
                                                                 range(U.shape[1])]
            for j, name in enumerate(in_names):
                frame[name] = U[:, j]
        seq_col = None
        if sequence_ids is not None:
            seq_col = "__sequence__"
            frame[seq_col] = np.asarray(sequence_ids)
        if outputs:
            return cls(frame, outputs=names, inputs=in_names, Ts=Ts, angles=angles,
                       sequence=seq_col)
        return cls(frame, states=names, inputs=in_names, Ts=Ts, angles=angles, sequence=seq_col)

    @classmethod
    def from_csv(cls, path, **kwargs) -> Dataset:
        """Read a CSV file (keyword arguments as for the constructor)."""
        try:
            frame = pd.read_csv(path)
        except FileNotFoundError:
            raise FileNotFoundError(f"no such data file: {path}") from None
        return cls(frame, **kwargs)

    @classmethod
    def from_parquet(cls, path, **kwargs) -> Dataset:
        """Read a Parquet file (needs pyarrow; keyword arguments as for the constructor)."""
        return cls(read_parquet(path), **kwargs)

    @classmethod
    def from_mcap(cls, path, states=None, inputs=None, outputs=None, *, Ts: float | None = None,
                  clock: str = "log", max_gap: float | None = None, angles: Sequence[str] = (),
                  drop_nan: bool = False) -> Dataset:
        """Read signals of a robot log in MCAP (needs ``pip install "symid[logs]"``).

        Messages encoded as ROS 2 CDR (``ros2msg`` schemas) and as JSON are decoded.  The
        signals are put on one clock and resampled on a uniform grid of period ``Ts``:
        states and outputs by linear interpolation (an angle of ``angles`` unwrapped
        first), inputs by zero-order hold (at each grid time the last message at or
        before it: commands are piecewise constant).  The grid covers the span where every
        selected topic has messages; wherever a topic is silent for longer than
        ``max_gap`` the log is split into sequences (with a warning that counts them), and
        sequences shorter than two samples are dropped.

        Parameters
        ----------
        path : str or path-like
            The ``.mcap`` file.
        states, inputs, outputs : dict of str to str, or sequence of str, optional
            ``{name: spec}``: a spec is a topic, then a field path with list indices,
            ``"/joint_states.position[0]"``, ``"/cmd_vel.linear.x"``.  Or a list of
            specs, each variable named by its spec (``joint_states_position_0``), and of
            ``(name, spec)`` pairs.
        Ts : float, optional
            Sampling period (s); default: the median period of the slowest selected topic
            (rounded to the ns).
        clock : {"log", "header"}, default="log"
            The time of a message: when it was logged, or its ``header.stamp`` (every
            selected topic must have one).
        max_gap : float, optional
            Longest silence (s) of a topic within a sequence; default three times the
            larger of ``Ts`` and the slowest topic's median period.  A command topic that
            publishes only on change needs a larger one.
        angles, drop_nan
            As for the constructor.

        Returns
        -------
        Dataset
            With ``resampling`` set (a :class:`~symid.data.LogResampling`)
            that states the grid, the methods, the clock, the gaps and where each
            sequence starts.

        Raises
        ------
        ValueError
            A spec that does not read (naming the topic, the field, the log's topics or the
            message's fields), a field that is not a number, an unsupported encoding.

        Examples
        --------
        >>> data = Dataset.from_mcap(  # doctest: +SKIP
        ...     "pendulum.mcap", Ts=0.02,
        ...     states={"theta": "/joint_states.position[0]",
        ...             "omega": "/joint_states.velocity[0]"},
        ...     inputs={"u": "/cmd.data"}, angles=["theta"])
        """
        from symid.data._logs import read_mcap

        return read_mcap(path, cls, states=states, inputs=inputs, outputs=outputs, Ts=Ts,
                         clock=clock, max_gap=max_gap, angles=angles, drop_nan=drop_nan)

    @classmethod
    def from_rosbag(cls, path, states=None, inputs=None, outputs=None, *,
                    Ts: float | None = None, clock: str = "log", max_gap: float | None = None,
                    angles: Sequence[str] = (), drop_nan: bool = False,
                    typestore=None) -> Dataset:
        """Read signals of a ROS 1 ``.bag`` file or a ROS 2 bag folder (sqlite3 or mcap
        storage) with ``rosbags``; no ROS installation is needed.

        Everything as for :meth:`from_mcap`; ``path`` may also be a ROS 2 bag's
        ``metadata.yaml`` or storage file.  ``typestore`` (a ``rosbags`` typestore) holds
        the message definitions of a bag that does not store its own (default: ROS 2
        Humble's, ROS 1 Noetic's for a ``.bag``).

        Examples
        --------
        >>> data = Dataset.from_rosbag(  # doctest: +SKIP
        ...     "run_2024_05_01/", inputs={"v": "/cmd_vel.linear.x"},
        ...     states=["/odom.twist.twist.linear.x"], Ts=0.05)
        """
        from symid.data._logs import read_rosbag

        return read_rosbag(path, cls, typestore, states=states, inputs=inputs, outputs=outputs,
                           Ts=Ts, clock=clock, max_gap=max_gap, angles=angles,
                           drop_nan=drop_nan)

    def to_parquet(self, path) -> None:
        """Write the table as :meth:`to_csv` does, in Parquet (needs pyarrow)."""
        _pyarrow()
        self.to_frame().to_parquet(path, index=False)

    def to_csv(self, path) -> None:
        """Write the table with a ``t`` column of sample times (no index)."""
        self.to_frame().to_csv(path, index=False)

    def to_frame(self) -> pd.DataFrame:
        """The table with columns ``sequence, t``, then the variables."""
        out = self.frame.drop(columns=[STEP])
        out.insert(1, "t", self.frame[STEP].to_numpy() * self.Ts)
        return out

    def _derived(self, frame: pd.DataFrame) -> Dataset:
        new = object.__new__(Dataset)
        new.__dict__.update(self.__dict__)
        new.frame = frame.reset_index(drop=True)
        return new

    # ------------------------------------------------------------ structure
    @property
    def variables(self) -> tuple[str, ...]:
        return self.states + self.inputs + self.outputs

    @property
    def sequence_ids(self) -> list:
        """Sequence ids (Python scalars) in order of first appearance."""
        return pd.unique(self.frame[SEQUENCE]).tolist()

    @property
    def n_samples(self) -> int:
        return len(self.frame)

    def __len__(self) -> int:
        return len(self.frame)

    def __repr__(self) -> str:
        return (f"Dataset({self.n_samples} samples in {len(self.sequence_ids)} sequence(s), "
                f"Ts={self.Ts:g}, states={list(self.states)}, inputs={list(self.inputs)}"
                + (f", outputs={list(self.outputs)})" if self.outputs else ")"))

    def _bounds(self) -> list[tuple[object, int, int]]:
        """``(id, first row, end row)`` of each sequence; a sequence's rows are contiguous."""
        seq = self.frame[SEQUENCE].to_numpy()
        if len(seq) == 0:
            return []
        starts = np.flatnonzero(np.r_[True, seq[1:] != seq[:-1]])
        ends = np.r_[starts[1:], len(seq)]
        return [(seq[a].item() if hasattr(seq[a], "item") else seq[a], int(a), int(b))
                for a, b in zip(starts, ends, strict=True)]

    def sequences(self):
        """Iterate over ``(id, frame)`` of each sequence, in order."""
        for sid, a, b in self._bounds():
            yield sid, self.frame.iloc[a:b]

    def arrays(self, columns: Sequence[str]) -> list[np.ndarray]:
        """One ``(n_steps, len(columns))`` array per sequence."""
        values = self.frame[list(columns)].to_numpy(dtype=float)
        return [values[a:b] for _, a, b in self._bounds()]

    def select(self, ids) -> Dataset:
        """The sequences with the given ids (in the given order)."""
        ids = list(ids)
        missing = [i for i in ids if i not in set(self.sequence_ids)]
        if missing:
            raise ValueError(f"no sequence(s) {missing}; this dataset has {self.sequence_ids}")
        where = {sid: (a, b) for sid, a, b in self._bounds()}
        rows = (np.concatenate([np.arange(*where[i]) for i in ids]) if ids
                else np.zeros(0, dtype=int))
        return self._derived(self.frame.iloc[rows])

    def split(self, sizes: Sequence[int], seed=None, shuffle: bool = True) -> tuple[Dataset, ...]:
        """Split by whole sequences, e.g. ``split((1, 1, 3), seed=0)`` -> train, val, test.

        Parameters
        ----------
        sizes : sequence of int
            Number of sequences in each part; they must add up to at most the number
            of sequences.
        seed : int or numpy Generator, optional
            Order of the sequences when ``shuffle``.
        """
        ids = self.sequence_ids
        if sum(sizes) > len(ids) or min(sizes, default=0) < 0:
            raise ValueError(f"cannot split {len(ids)} sequence(s) into parts of {list(sizes)}")
        if shuffle:
            rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
            ids = [ids[i] for i in rng.permutation(len(ids))]
        bounds = np.cumsum([0, *sizes])
        return tuple(self.select(ids[a:b]) for a, b in zip(bounds[:-1], bounds[1:],
                                                             strict=True))

    # ------------------------------------------------------------ learning views
    def transitions(self, target: str = "next", derivative: str = "forward",
                    filter_cutoff: float | None = None, filter_order: int = 2,
                    smoothing: float | str | None = None):
        """One-step regression data ``(x_k, u_k) -> target`` for every state.

        Parameters
        ----------
        target : {"next", "delta", "derivative"}
            ``next``: ``x_{k+1}`` (for an angle ``x_k`` plus the wrapped change, so
            the target is continuous in ``x_k``); ``delta``: ``x_{k+1} - x_k`` (angles wrapped);
            ``derivative``: ``dx/dt`` at ``k`` by ``derivative`` (see
            :func:`symid.data._derivatives.derivative`).
        derivative : {"forward", "central", "spline", "midpoint"}, default="forward"
            How ``dx/dt`` is estimated for ``target="derivative"``.  ``midpoint``: the
            forward difference ``(x_{k+1} - x_k) / Ts`` paired with the midpoint state
            ``(x_k + x_{k+1}) / 2`` (angles: ``x_k`` plus half the wrapped change) and the
            held input ``u_k`` as the row's regressors.  The midpoint rule makes the
            difference quotient the field at the midpoint to second order in ``Ts``,
            where the forward difference is the field at ``x_k`` only to first order:
            at coarse sampling of fast dynamics (a cart-pole swinging at 0.1 s) the
            field is learned several times more accurately.
        filter_cutoff : float, optional
            Cut-off frequency (Hz) of a zero-phase Butterworth filter applied to the
            states of each sequence before anything is derived.

        Returns
        -------
        X : DataFrame of shape (n_transitions, n_states + n_inputs)
            Columns: states then inputs; index ``(sequence, k)``.
        Y : DataFrame of shape (n_transitions, n_states)
            One target column per state.
        """
        if target not in TARGETS:
            raise ValueError(f"unknown target {target!r}; known: {list(TARGETS)}")
        if derivative not in _derivatives.DERIVATIVES:
            raise ValueError(f"unknown derivative method {derivative!r}; "
                             f"known: {list(_derivatives.DERIVATIVES)}")
        need = {"central": 2, "spline": 5}.get(derivative, 1) if target == "derivative" else 1
        if not self.states:
            raise ValueError("this dataset has no state columns; use lagged() for outputs")
        xs, ys, index = [], [], []
        S_all = self.frame[list(self.states)].to_numpy(dtype=float)
        U_all = self.frame[list(self.inputs)].to_numpy(dtype=float)
        K_all = self.frame[STEP].to_numpy()
        for sid, a, b in self._bounds():
            if b - a < need:
                raise ValueError(f"sequence {sid!r} has {b - a} sample(s); the {derivative!r} "
                                 f"derivative needs at least {need}")
            S = self._filtered(S_all[a:b], filter_cutoff, filter_order)
            U = U_all[a:b]
            rows, Y = self._targets(S, target, derivative, smoothing)
            if target == "derivative" and derivative == "midpoint":
                S = self._midpoints(S)
            xs.append(np.hstack([S[rows], U[rows]]))
            ys.append(Y)
            index.append((np.full(len(rows), sid, dtype=object), K_all[a:b][rows]))
        idx = _index(index)
        X = pd.DataFrame(np.vstack(xs) if xs else np.empty((0, len(self.states + self.inputs))),
                         columns=list(self.states + self.inputs), index=idx)
        Y = pd.DataFrame(np.vstack(ys) if ys else np.empty((0, len(self.states))),
                         columns=list(self.states), index=idx)
        return X, Y

    def _filtered(self, S: np.ndarray, cutoff, order) -> np.ndarray:
        if cutoff is None or len(S) < 2:
            return S
        unwrapped = self._unwrap(S)
        out = _derivatives.butterworth(unwrapped, self.Ts, cutoff, order)
        return self._wrap(out)

    def _angle_mask(self, names) -> np.ndarray:
        return np.array([n in self.angles for n in names], dtype=bool)

    def _unwrap(self, S: np.ndarray, names=None) -> np.ndarray:
        mask = self._angle_mask(names or self.states)
        S = S.copy()
        if mask.any() and len(S) > 1:
            S[:, mask] = np.unwrap(S[:, mask], axis=0)
        return S

    def _wrap(self, S: np.ndarray, names=None) -> np.ndarray:
        mask = self._angle_mask(names or self.states)
        S = S.copy()
        S[:, mask] = wrap_angle(S[:, mask])
        return S

    def _midpoints(self, S: np.ndarray) -> np.ndarray:
        """``(x_k + x_{k+1}) / 2`` for ``k < n - 1`` (angles: ``x_k`` plus half the wrapped
        change, wrapped); the last row is kept so that rows index as ``S`` does."""
        mid = S.copy()
        mid[:-1] += 0.5 * self._wrapped_diff(S)
        mask = self._angle_mask(self.states)
        mid[:, mask] = wrap_angle(mid[:, mask])
        return mid

    def _wrapped_diff(self, S: np.ndarray) -> np.ndarray:
        """``x_{k+1} - x_k`` along the rows, angles' changes wrapped to ``[-pi, pi)``."""
        diff = np.diff(S, axis=0)
        mask = self._angle_mask(self.states)
        diff[:, mask] = wrap_angle(diff[:, mask])
        return diff

    def _targets(self, S, target, derivative, smoothing):
        n = len(S)
        if target in ("next", "delta") or derivative in ("forward", "midpoint"):
            rows = np.arange(max(n - 1, 0))
            diff = self._wrapped_diff(S)
            if target == "next":
                # an angle's next value continues from x_k (x_k + wrapped change), so a
                # model never has to jump by 2 pi where the log wraps
                return rows, S[:-1] + diff
            return rows, diff if target == "delta" else diff / self.Ts
        rows = np.arange(n)
        return rows, _derivatives.derivative(self._unwrap(S), self.Ts, derivative, smoothing)

    def lagged(self, ny: int, nu: int, outputs: Sequence[str] | None = None):
        """NARX regressors ``(y_k .. y_{k-ny+1}, u_k .. u_{k-nu+1}) -> y_{k+1}``.

        Lag ``i`` of variable ``v`` is the column ``v`` (``i = 0``) or ``v_i``.  The
        first ``max(ny, nu) - 1`` samples of each sequence serve only as history.

        Returns
        -------
        X : DataFrame of shape (n_rows, n_outputs * ny + n_inputs * nu)
        Y : DataFrame of shape (n_rows, n_outputs)
        """
        outs = list(outputs) if outputs is not None else list(self.outputs or self.states)
        if ny < 1 or nu < 0:
            raise ValueError(f"NARX lags need ny >= 1 and nu >= 0, got ny={ny}, nu={nu}")
        names = lag_names(outs, ny) + lag_names(list(self.inputs), nu)
        lag = max(ny, nu)
        xs, ys, index = [], [], []
        Y_all = self.frame[outs].to_numpy(dtype=float)
        U_all = self.frame[list(self.inputs)].to_numpy(dtype=float)
        K_all = self.frame[STEP].to_numpy()
        for sid, a, b in self._bounds():
            n = b - a
            if n < lag + 1:
                raise ValueError(f"sequence {sid!r} has {n} sample(s), fewer than the "
                                 f"{lag + 1} that lags ny={ny}, nu={nu} need")
            Yv, Uv = Y_all[a:b], U_all[a:b]
            rows = np.arange(lag - 1, n - 1)
            # variable-major, as lag_names: y, y_1, .., then the next variable's lags
            cols = ([Yv[rows - i, j] for j in range(Yv.shape[1]) for i in range(ny)]
                    + [Uv[rows - i, j] for j in range(Uv.shape[1]) for i in range(nu)])
            xs.append(np.column_stack(cols) if cols else np.empty((len(rows), 0)))
            nxt = Yv[rows + 1]
            mask = self._angle_mask(outs)
            # as in transitions("next"): an angle's target continues from y_k
            nxt[:, mask] = Yv[rows][:, mask] + wrap_angle(nxt[:, mask] - Yv[rows][:, mask])
            ys.append(nxt)
            index.append((np.full(len(rows), sid, dtype=object), K_all[a:b][rows]))
        idx = _index(index)
        return (pd.DataFrame(np.vstack(xs), columns=names, index=idx),
                pd.DataFrame(np.vstack(ys), columns=outs, index=idx))

    def _warn_angles(self, table: pd.DataFrame) -> None:
        for a in self.angles:
            raw = table[a].to_numpy()
            if raw.size and np.nanmax(np.abs(raw)) > 2 * np.pi:  # more than a turn
                warnings.warn(f"angle column {a!r} reaches {np.nanmax(np.abs(raw)):.3g}; "
                              "is it in radians? (a multi-turn heading in radians is fine)",
                              UserWarning, stacklevel=3)
            steps = np.abs(wrap_angle(np.diff(raw)))
            if steps.size >= 4 and np.nanmedian(steps) > np.pi / 2:
                warnings.warn(f"angle column {a!r} changes by more than pi/2 per sample "
                              "(median) after wrapping: not radians, or sampled too slowly?",
                              UserWarning, stacklevel=3)


def _index(parts) -> pd.MultiIndex:
    """The ``(sequence, k)`` index of rows gathered sequence by sequence."""
    if not parts:
        return pd.MultiIndex.from_arrays([[], []], names=[SEQUENCE, STEP])
    sids = np.concatenate([p[0] for p in parts]).tolist()
    ks = np.concatenate([p[1] for p in parts])
    return pd.MultiIndex.from_arrays([sids, ks], names=[SEQUENCE, STEP])


def _pyarrow():
    require("pyarrow", "Parquet files need")


def read_parquet(path) -> pd.DataFrame:
    """A Parquet file as a DataFrame; a clear error when pyarrow or the file is missing."""
    _pyarrow()
    try:
        return pd.read_parquet(path)
    except FileNotFoundError:
        raise FileNotFoundError(f"no such data file: {path}") from None


def lag_names(variables: Sequence[str], n_lags: int) -> list[str]:
    """``[v, v_1, .., v_{n-1}]`` for each variable: lag ``i`` is ``v_{k-i}``."""
    return [v if i == 0 else f"{v}_{i}" for v in variables for i in range(n_lags)]


def _steps(seq: np.ndarray) -> np.ndarray:
    """Sample index ``k`` within each run of equal sequence ids."""
    n = len(seq)
    idx = np.arange(n)
    starts = np.ones(n, dtype=bool)
    starts[1:] = seq[1:] != seq[:-1]
    return idx - np.maximum.accumulate(np.where(starts, idx, 0))
