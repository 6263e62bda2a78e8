"""``symid show``: print a saved model."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from symid.cli._common import out


def show(
    path: Annotated[Path, typer.Argument(help="A model saved as JSON.")],
    latex: Annotated[bool, typer.Option(help="Also print LaTeX.")] = False,
    export: Annotated[str | None, typer.Option(
        help="Print the model as self-contained source instead: python (NumPy) or c (C99); "
             "a state-space model's one-step map with its integrator.")] = None,
):
    """Print a saved model (one equation, or one per variable of a dynamic model)."""
    import symid

    model = symid.load(path)
    if export is not None:
        if not callable(getattr(model, "to_source", None)):
            raise ValueError(f"{path}: a {type(model).__name__} cannot be exported as source "
                             "(single models and state-space models can)")
        typer.echo(model.to_source(export), nl=False)
        return
    if hasattr(model, "equations"):
        _show_dynamic(model, latex)
        return
    out.print(f"[bold]{model.to_string(precision=6)}[/bold]")
    out.print(f"variables: {', '.join(model.variables)}")
    meta = getattr(model, "metadata", {}) or {}
    for key in ("train_rmse", "n_samples", "generations", "seconds"):
        if key in meta:
            out.print(f"{key.replace('_', ' ')}: {meta[key]:.6g}")
    if latex:
        out.print(model.latex())


def _show_dynamic(model, latex: bool) -> None:
    kind = type(model).__name__
    out.print(f"{kind}, Ts = {model.Ts_:g} s, target: {model.target}")
    tex = model.latex() if latex else {}
    for name, eq in model.equations().items():
        out.print(f"[bold]{eq}[/bold]")
        if latex:
            out.print(f"  {tex[name]}")
