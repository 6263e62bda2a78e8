"""``symid fit`` of a dynamic model: state-space (``--states``) or NARX (``--narx``)."""

from __future__ import annotations

from pathlib import Path

from rich.table import Table

from symid.cli._common import UserError, names, out, read_prior
from symid.cli._csv import LogFile, check_finite, check_variable_names, read_csv, where

KINDS = ("next", "delta", "derivative")


ROLES = ("states", "inputs", "outputs")
CLOCKS = ("log", "header")
"""``--time`` of a robot log: the clock of its messages (log time, or ``header.stamp``)."""
TIME_NAMES = ("t", "time")
SEQUENCE_NAMES = ("sequence", "run", "episode", "traj", "trajectory")
RUN_COLUMN = "__run__"


def _detect(columns, candidates, used, what: str, flag: str) -> str | None:
    """The one column whose name (any case) is among ``candidates``, if any."""
    found = [c for c in columns if c.lower() in candidates and c not in used]
    if len(found) > 1:
        raise UserError(f"columns {found} could each be the {what} column; say which with "
                        f"{flag} COLUMN")
    return found[0] if found else None


def _split_restarts(frame, time: str, path: Path):
    """Without a sequence column, time going back marks the start of a new run: the
    runs become sequences (said on the console) instead of being merged into one."""
    import numpy as np
    from pandas.api.types import is_numeric_dtype

    if not is_numeric_dtype(frame[time]):
        return frame, None
    starts = np.flatnonzero(np.diff(frame[time].to_numpy(dtype=float)) < 0) + 1
    if starts.size == 0:
        return frame, None
    frame = frame.copy()
    frame[RUN_COLUMN] = np.searchsorted(starts, np.arange(len(frame)), side="right")
    out.print(f"note: {path}: time {time!r} goes back at {where(path, starts)}: read as "
              f"{starts.size + 1} runs (sequences); give --sequence COLUMN if a column "
              "numbers the runs")
    return frame, RUN_COLUMN


def _time_and_sequence(frame, path, variables, time, sequence, ts):
    """The time and sequence columns: given, or found by their usual names."""
    columns = [str(c) for c in frame.columns]
    used = set(variables)
    if time is None:
        time = _detect(columns, TIME_NAMES, used, "time", "--time")
    if sequence is None:
        sequence = _detect(columns, SEQUENCE_NAMES, used, "sequence (run)", "--sequence")
    if time is None and ts is None:
        raise UserError(f"{path}: no time column (none is named {' or '.join(TIME_NAMES)}); "
                        "give --time COLUMN, or --ts SECONDS for the sampling period, and "
                        f"--sequence COLUMN if the file holds several runs; columns are "
                        f"{columns}")
    if time is not None and sequence is None and time in columns:
        frame, sequence = _split_restarts(frame, time, path)
    elif time is None and sequence is None:
        out.print(f"note: {path} has no time and no sequence column: its {len(frame)} rows are "
                  f"read as one run sampled every {ts:g} s (--sequence COLUMN names runs)")
    return frame, time, sequence


def _log_item(text: str, role: str):
    """``"theta=/joint_states.position[0]"`` -> ``("theta", spec)``; a bare spec stays a
    string (the variable is named after it)."""
    if "=" not in text:
        return text
    name, spec = (part.strip() for part in text.split("=", 1))
    if not name or not spec:
        raise UserError(f"--{role}: {text!r} needs a name and a signal, as "
                        "theta=/joint_states.position[0]")
    return name, spec


def _log_dataset(log: LogFile, signals, time, sequence, ts, angles, drop_nan):
    """The dataset of a robot log: its signals resampled on a grid of period ``ts``
    (inferred when omitted); ``--time`` names the clock."""
    from symid.data import Dataset

    if signals is None:
        raise UserError(f"{log.path} is a robot log, but the training data is a table: its "
                        "variables name no topics; give a CSV or Parquet validation file")
    if sequence is not None:
        raise UserError("--sequence does not apply to a robot log: gaps in its topics split "
                        "it into sequences")
    clock = time or "log"
    if clock not in CLOCKS:
        raise UserError(f"for a robot log --time is the clock of its messages: log (when "
                        f"each was logged, the default) or header (header.stamp); got "
                        f"{time!r}")
    read = Dataset.from_mcap if log.path.suffix.lower() == ".mcap" else Dataset.from_rosbag
    try:
        data = read(log.path, **signals, Ts=ts, clock=clock, angles=angles, drop_nan=drop_nan)
    except ImportError as exc:
        raise UserError(str(exc)) from None
    except ValueError as exc:
        raise UserError(f"{log.path}: {exc}") from None
    if data.resampling is not None:
        out.print(f"note: {data.resampling.describe()}")
    return data


def _dataset(frame, path, states, inputs, outputs, time, sequence, ts, angles, drop_nan,
             signals=None):
    from pandas.api.types import is_numeric_dtype

    from symid.data import Dataset

    if isinstance(frame, LogFile):
        return _log_dataset(frame, signals, time, sequence, ts, angles, drop_nan)
    variables = [*states, *inputs, *outputs]
    frame, time, sequence = _time_and_sequence(frame, path, variables, time, sequence, ts)
    if not drop_nan:  # name the file's lines (the Dataset would name positions)
        numeric = [c for c in [*variables, time] if c is not None and c in frame.columns
                   and is_numeric_dtype(frame[c])]
        check_finite(frame, list(dict.fromkeys(numeric)), path, drop_nan=False)
    try:
        return Dataset(frame, states=states, inputs=inputs, outputs=outputs, Ts=ts,
                       angles=angles, time=time, sequence=sequence, drop_nan=drop_nan)
    except ValueError as exc:
        raise UserError(f"{path}: {exc}") from None


def _parse_narx(text: str) -> tuple[int, int]:
    try:
        ny, nu = (int(v) for v in text.split(","))
    except ValueError:
        raise UserError(f"--narx takes 'ny,nu' (two integers), got {text!r}") from None
    return ny, nu


def _model(narx, target, estimator, variables, priors=None):
    from symid.dynamics import NARXModel, StateSpaceModel

    if target not in KINDS:
        raise UserError(f"with --states/--outputs, --target is the kind of target, one of "
                        f"{list(KINDS)}; got {target!r}")
    if narx is None:
        return StateSpaceModel(estimator, target=target, prior=priors)
    if target == "derivative":
        raise UserError("a NARX model predicts the next output or its change: "
                        "--target next or delta")
    ny, nu = _parse_narx(narx)
    return NARXModel(ny=ny, nu=nu, regressor=estimator, outputs=variables, target=target)


def _validation_data(validation, data, spec, seed):
    """The validation dataset: a file with the same columns, or a fraction of sequences."""
    if not validation:
        return data, None
    try:
        fraction = float(validation)
    except ValueError:
        path = Path(validation)
        return data, _dataset(read_csv(path), path, **spec)
    n = len(data.sequence_ids)
    n_val = int(round(fraction * n))
    if not 0 < n_val < n:
        raise UserError(f"--validation {fraction:g} of {n} sequence(s) leaves no training or "
                        "no validation sequence; give a validation file instead")
    val, train = data.split((n_val, n - n_val), seed=seed)
    return train, val


def _priors(prior, narx, data, estimator):
    """``{state: PriorKnowledge}`` of the ``--prior`` file (``None`` without constraints)."""
    if prior is None:
        return None
    if narx is not None:
        raise UserError("--prior works with state-space models (--states) and tables "
                        "(--target), not with NARX models")
    priors, _ = read_prior(prior, list(data.states), [*data.states, *data.inputs], estimator)
    return {s: pk for s, pk in priors.items() if pk is not None} or None


def _read_data(frame, path: Path, spec: dict):
    """The dataset of a table or a log; for a log, ``spec`` gets its signals (``name=spec``
    items of each role) and then the variable names they were given."""
    if not isinstance(frame, LogFile):
        check_variable_names([*spec["states"], *spec["inputs"], *spec["outputs"]], path)
        return _dataset(frame, path, **spec)
    spec["signals"] = {r: [_log_item(item, r) for item in spec[r]] for r in ROLES}
    data = _dataset(frame, path, **spec)
    check_variable_names(data.variables, path)
    spec.update(states=list(data.states), inputs=list(data.inputs), outputs=list(data.outputs))
    return data


def fit_dynamic(frame, path: Path, *, states, inputs, outputs, narx, target, validation,
                time, sequence, ts, angles, drop_nan, estimator, seed, out_path,
                prior=None) -> None:
    """Fit a dynamic model and report one-step RMSE and RMSE_sim per variable.

    ``frame`` is a table, or a :class:`~symid.cli._csv.LogFile` (an MCAP file or a ROS bag)
    whose ``--states/--inputs/--outputs`` are ``name=/topic.field`` items or bare specs,
    resampled to ``--ts`` (default: the slowest topic's median period) on the clock
    ``--time`` (``log``, the default, or ``header``).

    With a learner that keeps candidate models (``--method bosngp``), validation data
    also choose each state's final model (Algorithm 2); ``prior`` is a TOML file whose
    constraints (``target`` = a state, or all states) go to each state's learner.
    """
    spec = dict(states=names(states), inputs=names(inputs), outputs=names(outputs),
                time=time, sequence=sequence, ts=ts, angles=names(angles), drop_nan=drop_nan)
    if narx is not None and not spec["outputs"]:
        spec["outputs"], spec["states"] = spec["states"], []
    data = _read_data(frame, path, spec)
    train, val = _validation_data(validation, data, spec, seed)
    modelled = spec["outputs"] if narx is not None else spec["states"]
    model = _model(narx, target, estimator, modelled, _priors(prior, narx, data, estimator))
    selects = (val is not None and narx is None
               and callable(getattr(estimator, "use_candidate", None)))
    if selects:
        model.fit(train, validation=val)
    else:
        model.fit(train)
    _report(model, train, val, selects)
    if out_path is not None:
        model.save(out_path)
        out.print(f"saved to {out_path}")


def _report(model, train, val, selects: bool) -> None:
    """The table of equations and errors, and each state's final model selection."""
    from symid.integrate import SimulationDiverged

    judged = val if val is not None else train
    step = model.rmse_step(judged)
    try:
        sim = model.rmse_sim(judged)
    except SimulationDiverged as exc:
        sim = dict.fromkeys(step, float("nan"))
        out.print(f"[yellow]warning:[/yellow] {exc}")
    where = ("validation data" if val is not None else "training data (no validation data "
             "given)") + (", which also selected the final models" if selects else "")
    table = Table(title=f"{type(model).__name__} ({train.n_samples} training samples); "
                        f"errors on {where}")
    for col in ("variable", "equation", "one-step RMSE", "RMSE_sim"):
        table.add_column(col)
    for name, eq in model.equations().items():
        table.add_row(name, eq, f"{step[name]:.4g}", f"{sim[name]:.4g}")
    out.print(table)
    for name, sel in getattr(model, "selection_", {}).items():
        i = sel.index
        out.print(f"{name}: candidate {i + 1} of {len(sel.rmse_sim)} selected (validation "
                  f"RMSE_sim {sel.rmse_sim[i]:.4g}, C_c {sel.c_c[i]:.4g} <= median "
                  f"{sel.median_c_c:.4g})")
