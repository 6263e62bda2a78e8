"""``symid simulate``: run a benchmark system's data-collection protocol into a CSV file."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from symid.cli._common import UserError, out

_MAX_VALUE = 10_000   # characters of one --set value


def _options(pairs: list[str]) -> dict:
    """``["duration=10", "noise_std=0.01"]`` -> ``{"duration": 10, "noise_std": 0.01}``."""
    options = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key.strip():
            raise UserError(f"--set takes KEY=VALUE, got {pair!r}")
        if len(value) > _MAX_VALUE:
            raise UserError(f"--set {key.strip()}: the value has {len(value)} characters; "
                            f"at most {_MAX_VALUE}")
        try:   # a literal (number, list, ...) is read, never evaluated
            options[key.strip()] = ast.literal_eval(value.strip())
        except (ValueError, SyntaxError, TypeError, RecursionError, MemoryError):
            options[key.strip()] = value.strip()
    return options


def _list_systems() -> None:
    from symid.systems import list_systems, system_class

    table = Table(title="Systems and their data-collection protocols")
    for col in ("system", "states", "inputs", "Ts (s)", "protocols (default first)"):
        table.add_column(col)
    for name in list_systems():
        cls = system_class(name)
        sys_ = cls()
        protocols = [cls.default_protocol] + sorted(set(cls.protocols) - {cls.default_protocol})
        table.add_row(name, ", ".join(cls.output_names or cls.state_names),
                      ", ".join(cls.input_names), f"{sys_.Ts:g}", ", ".join(protocols))
    out.print(table)


def _check_out(path: Path) -> None:
    """Refuse, before simulating, an output path that cannot be written."""
    if path.is_dir():
        raise UserError(f"--out {path} is a directory; give a file name such as {path}/log.csv")
    if not path.parent.is_dir():
        raise UserError(f"--out {path}: the folder {path.parent} does not exist; create it "
                        "first")


def simulate(
    system: Annotated[str | None, typer.Argument(help="A system name (see --list).")] = None,
    protocol: Annotated[str | None, typer.Option(help="Data-collection protocol.")] = None,
    seed: Annotated[int, typer.Option(help="Random seed.")] = 0,
    out_path: Annotated[Path | None, typer.Option("--out", "-o", help="CSV (or .parquet) file "
                                                  "to write.")]
    = None,
    set_: Annotated[list[str] | None, typer.Option("--set", help="Protocol option KEY=VALUE "
                                                   "(repeatable).")] = None,
    list_: Annotated[bool, typer.Option("--list", help="List systems and protocols.")] = False,
    param: Annotated[list[str] | None, typer.Option(
        "--param", help="System parameter KEY=VALUE (repeatable), e.g. object=hammer for "
                        "free-flying.")] = None,
):
    """Simulate a benchmark robot under one of its protocols and save the log as CSV."""
    from symid.systems import make, system_class

    if list_:
        _list_systems()
        return
    if system is None or out_path is None:
        raise UserError("give a SYSTEM and --out data.csv (symid simulate --list shows systems)")
    _check_out(out_path)
    params = _options(param or [])
    if not params:
        sim = make(system)
    else:
        system_class(system)            # an unknown system is named as such
        try:
            sim = make(system, **params)
        except (TypeError, ValueError) as exc:
            raise UserError(f"bad --param for {system!r}: {exc}") from None
    try:
        data = sim.collect(protocol, seed=seed, **_options(set_ or []))
    except TypeError as exc:
        raise UserError(f"bad protocol option: {exc}") from None
    if out_path.suffix.lower() in (".parquet", ".pq"):
        try:
            data.to_parquet(out_path)
        except ImportError as exc:
            raise UserError(str(exc)) from None
    else:
        data.to_csv(out_path)
    out.print(f"{data} -> {out_path}")
    hint = f"symid fit {out_path}"
    hint += f" --states {','.join(data.states)}" if data.states else ""
    hint += f" --outputs {','.join(data.outputs)} --narx 2,2" if data.outputs else ""
    hint += f" --inputs {','.join(data.inputs)}" if data.inputs else ""
    hint += f" --angles {','.join(data.angles)}" if data.angles else ""
    out.print(f"fit a model with: {hint}")
