"""``symid show``: print a saved model."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from symid.cli._common import UserError, out
from symid.expr import LANGUAGES


def show(
    path: Annotated[Path, typer.Argument(help="A model saved as JSON.")],
    latex: Annotated[bool, typer.Option(help="Also print LaTeX.")] = False,
    export: Annotated[str | None, typer.Option(
        help="Print the model as self-contained source instead: python (NumPy) or c (C99); "
             "a state-space model's one-step map with its integrator; casadi writes a "
             "casadi.Function file (needs --out; casadi.Function.load reads it).")] = None,
    out_path: Annotated[Path | None, typer.Option(
        "--out", help="Write the export to this file instead of printing it.")] = None,
):
    """Print a saved model (one equation, or one per variable of a dynamic model)."""
    import symid

    model = symid.load(path)
    if export is not None:
        _export(model, path, export, out_path)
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


def _export(model, path: Path, language: str, out_path: Path | None) -> None:
    if not callable(getattr(model, "to_source", None)):
        raise UserError(f"{path}: a {type(model).__name__} cannot be exported (single models "
                        "and state-space models can)")
    if language == "casadi":
        if out_path is None:
            raise UserError("--export casadi writes a casadi.Function file: give --out "
                            "model.casadi")
        model.to_casadi().save(str(out_path))
        return
    if language not in LANGUAGES:
        raise UserError(f"--export {language!r}: choose one of "
                        f"{', '.join([*LANGUAGES, 'casadi'])}")
    source = model.to_source(language)
    if out_path is None:
        typer.echo(source, nl=False)
    else:
        out_path.write_text(source, encoding="utf-8")


def _show_dynamic(model, latex: bool) -> None:
    kind = type(model).__name__
    out.print(f"{kind}, Ts = {model.Ts_:g} s, target: {model.target}")
    tex = model.latex() if latex else {}
    for name, eq in model.equations().items():
        out.print(f"[bold]{eq}[/bold]")
        if latex:
            out.print(f"  {tex[name]}")
