"""The accuracy--complexity front of a fitted learner, as ``symid fit`` prints it."""

from __future__ import annotations

from typing import TYPE_CHECKING

from rich.markup import escape
from rich.table import Table

from symid.cli._common import out

if TYPE_CHECKING:
    from rich.console import JustifyMethod


def print_front(estimator, title: str = "Accuracy-complexity front") -> None:
    """Print ``estimator.front_`` (SNGP, MGGP) as a table; the chosen row is marked."""
    front = getattr(estimator, "front_models_", None)
    if not front:
        return
    frame = estimator.front_
    table = Table(title=title, title_justify="left")
    columns: tuple[tuple[str, JustifyMethod], ...] = (
        ("", "left"), ("terms", "right"), ("nodes", "right"), ("train RMSE", "right"),
        ("held-out RMSE", "right"), ("equation", "left"))
    for name, justify in columns:
        table.add_column(name, justify=justify)
    for row in frame.itertuples(index=False):
        val = "-" if row.val_rmse != row.val_rmse else f"{row.val_rmse:.4g}"
        table.add_row("*" if row.selected else "", str(row.n_terms), str(row.complexity),
                      f"{row.train_rmse:.4g}", val, escape(row.equation))
    out.print(table)
    n_val = getattr(estimator, "n_validation_", 0)
    if n_val:
        out.print(f"* the model used: the smallest within the noise of the best held-out RMSE "
                  f"({n_val} rows held out by the learner; --holdout 0 keeps every feature)")
