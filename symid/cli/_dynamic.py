"""``symid fit`` of a dynamic model: state-space (``--states``) or NARX (``--narx``)."""

from __future__ import annotations

from pathlib import Path

from rich.table import Table

from symid.cli._common import UserError, names, out, read_csv, read_prior

KINDS = ("next", "delta", "derivative")


def _dataset(frame, path, states, inputs, outputs, time, sequence, ts, angles, drop_nan):
    from symid.data import Dataset

    columns = [str(c) for c in frame.columns]
    time = time if time is not None else ("t" if "t" in columns else None)
    sequence = sequence if sequence is not None else (
        "sequence" if "sequence" in columns else None)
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


def fit_dynamic(frame, path: Path, *, states, inputs, outputs, narx, target, validation,
                time, sequence, ts, angles, drop_nan, estimator, seed, out_path,
                prior=None) -> None:
    """Fit a dynamic model and report one-step RMSE and RMSE_sim per variable.

    With a learner that keeps candidate models (``--method bosngp``), validation data
    also choose each state's final model (Algorithm 2); ``prior`` is a TOML file whose
    constraints (``target`` = a state, or all states) go to each state's learner.
    """
    spec = dict(states=names(states), inputs=names(inputs), outputs=names(outputs),
                time=time, sequence=sequence, ts=ts, angles=names(angles), drop_nan=drop_nan)
    if narx is not None and not spec["outputs"]:
        spec["outputs"], spec["states"] = spec["states"], []
    data = _dataset(frame, path, **spec)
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
