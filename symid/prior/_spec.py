"""Prior knowledge written in a TOML file (``symid fit ... --prior prior.toml``).

::

    [domain]                       # optional sampling ranges
    phi = [-3.14159, 3.14159]

    [[constraint]]
    type = "invariant"             # invariant | equality | inequality | monotonic | symmetric
    variable = "x"
    pinned = {vf = 0.0, va = 0.0}
    n_samples = 50

    [[constraint]]
    type = "inequality"
    op = "<"
    bound = 0.0                    # a number or an expression of the inputs
    domain = {d = [0.001, 0.075]}

    [[constraint]]
    target = "phi"                 # optional: only the model of state phi
    type = "invariant"
    variable = "phi"
    pinned = {va = 0.0}

    [[feature]]                    # prior features (every model)
    expression = "vf*cos(phi)"

A constraint without ``target`` holds for every modelled variable.  A file with
``target`` keys serves a whole state-space model: read it with
:func:`load_target_priors` (``{state: PriorKnowledge}``); :func:`load_prior` reads
files without them.  Errors name the file, the line of the offending
``[[constraint]]`` and, for an unknown variable or target, the model's inputs or the
known targets.  Expressions (a feature's ``expression``, a text ``bound``) are read by
symid's expression parser, never evaluated (:func:`symid.expr.parse_sympy`); their
errors name the line of the key and the offending part.  (YAML is not read: TOML is in
the standard library.)
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

from symid.prior._constraints import Equality, Inequality, Invariant, Monotonic, Symmetric
from symid.prior._features import PriorFeature, parse_expression
from symid.prior._knowledge import PriorKnowledge

_TYPES = {
    "invariant": (Invariant, {"variable", "pinned", "domain", "n_samples"}),
    "equality": (Equality, {"value", "at", "domain", "n_samples"}),
    "inequality": (Inequality, {"op", "bound", "domain", "pinned", "n_samples"}),
    "monotonic": (Monotonic, {"variable", "increasing", "domain", "pinned", "n_samples",
                              "step"}),
    "symmetric": (Symmetric, {"variable", "kind", "center", "domain", "pinned", "n_samples"}),
}


def _lines_of(text: str, header: str) -> list[int]:
    pattern = re.compile(rf"^[ \t]*\[\[[ \t]*{header}[ \t]*\]\]", re.MULTILINE)
    return [text.count("\n", 0, m.start()) + 1 for m in pattern.finditer(text)]


def _key_line(text: str, header: int | None, key: str) -> int | str:
    """Line of ``key = ...`` in the table that starts at line ``header`` (else the header)."""
    if header is None:
        return "?"
    lines = text.splitlines()
    pattern = re.compile(rf"^[ \t]*[\"']?{re.escape(key)}[\"']?[ \t]*=")
    for number in range(header, len(lines)):          # the lines after the header
        if re.match(r"^[ \t]*\[", lines[number]):
            break
        if pattern.match(lines[number]):
            return number + 1
    return header


def _check_bound(entry: dict, text: str, header: int | None, source: str, i: int) -> None:
    """Parse a text ``bound`` first, so that its error names the line of the key."""
    bound = entry.get("bound")
    if isinstance(bound, str):
        line = _key_line(text, header, "bound")
        parse_expression(bound, f"{source} line {line} (constraint {i + 1}): bound")


def _constraint(entry: dict, where: str) -> tuple[object, str | None]:
    if not isinstance(entry, dict):
        raise ValueError(f"{where}: a [[constraint]] is a table of keys, got {entry!r}"[:300])
    kind = entry.get("type")
    if kind not in _TYPES:
        raise ValueError(f"{where}: type must be one of {sorted(_TYPES)}, got {kind!r}")
    cls, allowed = _TYPES[kind]
    extra = sorted(set(entry) - allowed - {"type", "target"})
    if extra:
        raise ValueError(f"{where}: unknown key(s) {extra} for {kind}; allowed: "
                         f"{sorted(allowed | {'target'})}")
    target = entry.get("target")
    if target is not None and not isinstance(target, str):
        raise ValueError(f"{where}: target must be the name of a state, got {target!r}")
    args = {k: v for k, v in entry.items() if k not in ("type", "target")}
    for key in ("domain",):
        if key in args:
            args[key] = {v: tuple(r) for v, r in args[key].items()}
    try:
        return cls(**args), target
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: {exc}") from None


def _document(text: str, source: str) -> dict:
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{source}: {exc}") from None
    unknown = sorted(set(doc) - {"domain", "constraint", "feature"})
    if unknown:
        raise ValueError(f"{source}: unknown section(s) {unknown}; known: constraint, domain, "
                         "feature")
    return doc


def _entries(text: str, doc: dict, source: str) -> list[tuple[object, str | None, str]]:
    """``(constraint, target or None, where)`` of every ``[[constraint]]``."""
    lines = _lines_of(text, "constraint")
    out = []
    for i, entry in enumerate(doc.get("constraint", [])):
        header = lines[i] if i < len(lines) else None
        where = f"{source} line {header or '?'} (constraint {i + 1})"
        if isinstance(entry, dict):
            _check_bound(entry, text, header, source, i)
        out.append((*_constraint(entry, where), where))
    return out


def _features(text: str, doc: dict, source: str) -> list[tuple[PriorFeature, str]]:
    """``(feature, where)`` of every ``[[feature]]``; ``where`` names the expression's line."""
    lines = _lines_of(text, "feature")
    out = []
    for i, f in enumerate(doc.get("feature", [])):
        header = lines[i] if i < len(lines) else None
        if not isinstance(f, dict) or set(f) - {"expression", "decompose"} or (
                "expression" not in f):
            keys = sorted(f) if isinstance(f, dict) else f
            raise ValueError(f"{source} line {header or '?'} (feature {i + 1}): a [[feature]] "
                             f"has the keys expression and decompose (it goes into every "
                             f"model), got {keys}")
        where = f"{source} line {_key_line(text, header, 'expression')} (feature {i + 1})"
        parse_expression(f["expression"], f"{where}: expression")
        out.append((PriorFeature(f["expression"], bool(f.get("decompose", False))), where))
    return out


def _feature_trees(features, variables) -> None:
    """Check every feature against the model's inputs; errors name the file and line."""
    for feature, where in features:
        try:
            feature.trees(variables)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None


def _checked(constraint, variables, where: str):
    if variables is not None:
        try:
            constraint.check(variables)
        except ValueError as exc:
            raise ValueError(f"{where}: {exc}") from None
    return constraint


def parse_prior(text: str, source: str = "prior spec", variables=None):
    """``(PriorKnowledge, [PriorFeature])`` from TOML text; checked against ``variables``.

    A file with ``target`` keys is read by :func:`parse_target_priors` instead.
    """
    doc = _document(text, source)
    entries = _entries(text, doc, source)
    targeted = [where for _, target, where in entries if target is not None]
    if targeted:
        raise ValueError(f"{targeted[0]}: 'target' picks the model of one state; read this "
                         "file with load_target_priors(path, states) (symid fit --states)")
    constraints = [_checked(c, variables, where) for c, _, where in entries]
    domain = {v: tuple(r) for v, r in doc.get("domain", {}).items()}
    features = _features(text, doc, source)
    pk = PriorKnowledge(constraints, domain)
    if variables is not None:
        pk.check(variables)
        _feature_trees(features, variables)
    return pk, [f for f, _ in features]


def _inputs_of(targets: list[str], variables) -> dict | None:
    """``{target: inputs}`` from one input list for all or a mapping; ``None`` unchecked."""
    if variables is None:
        return None
    if isinstance(variables, Mapping):
        missing = [t for t in targets if t not in variables]
        if missing:
            raise ValueError(f"variables gives no inputs for target(s) {missing}")
        return {t: list(variables[t]) for t in targets}
    return dict.fromkeys(targets, list(variables))


def _target_domain(doc: dict, source: str, inputs: dict | None) -> dict:
    domain = {v: tuple(r) for v, r in doc.get("domain", {}).items()}
    known = None if inputs is None else {v for cols in inputs.values() for v in cols}
    unknown = [v for v in domain if known is not None and v not in known]
    if unknown:
        raise ValueError(f"{source}: [domain] names unknown variable(s) {unknown}; the "
                         f"models' inputs are {sorted(known or ())}")
    return domain


def parse_target_priors(text: str, source: str = "prior spec", targets=(), variables=None):
    """``({target: PriorKnowledge}, [PriorFeature])`` from TOML text with ``target`` keys.

    A ``[[constraint]]`` with ``target = "x"`` goes into the prior of ``x`` only; one
    without goes into every target's.  The ``[domain]`` ranges go into every prior
    (restricted to that target's inputs); the features are for every model.

    Parameters
    ----------
    text : str
    source : str
        Name of the file, for messages.
    targets : sequence of str
        The modelled variables (a state-space model's states; a table's target).
    variables : sequence of str or dict of str to sequence of str, optional
        The inputs of every target's model, or of each; constraints are then checked
        against them (messages name the line and the target).

    Raises
    ------
    ValueError
        Naming the file and line, for an unknown target (listing ``targets``) or an
        unknown variable (listing the model's inputs).
    """
    targets = list(targets)
    if not targets:
        raise ValueError("parse_target_priors needs the names of the modelled targets")
    doc = _document(text, source)
    inputs = _inputs_of(targets, variables)
    per_target: dict[str, list] = {t: [] for t in targets}
    for c, target, where in _entries(text, doc, source):
        if target is not None and target not in per_target:
            raise ValueError(f"{where}: unknown target {target!r}; the modelled "
                             f"states/targets are {targets}")
        for name in [target] if target is not None else targets:
            per_target[name].append(_checked(c, None if inputs is None else inputs[name],
                                             f"{where}, model of {name!r}"))
    domain = _target_domain(doc, source, inputs)
    features = _features(text, doc, source)
    for cols in (inputs or {}).values():
        _feature_trees(features, cols)
    return {t: PriorKnowledge(cs, {v: r for v, r in domain.items()
                                   if inputs is None or v in inputs[t]})
            for t, cs in per_target.items()}, [f for f, _ in features]


def _read(path) -> tuple[str, str]:
    path = Path(path)
    try:
        return path.read_text(), str(path)
    except FileNotFoundError:
        raise FileNotFoundError(f"no such prior-knowledge file: {path}") from None


def load_prior(path, variables=None):
    """Read a prior-knowledge TOML file without ``target`` keys (see the module docstring)."""
    text, source = _read(path)
    return parse_prior(text, source, variables)


def load_target_priors(path, targets, variables=None):
    """Read a prior-knowledge TOML file as ``({target: PriorKnowledge}, [PriorFeature])``.

    See :func:`parse_target_priors`; e.g. ``StateSpaceModel(prior=load_target_priors(
    "prior.toml", ["x", "y", "phi"])[0])``.
    """
    text, source = _read(path)
    return parse_target_priors(text, source, targets, variables)
