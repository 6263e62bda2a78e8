"""Experiment specifications: problems x methods x variables x seeds, in Python or TOML.

A problem says where the data come from (a registered system, its protocol and
options, test data sets); a method says which learner with which settings.  Both
may carry a ``grid`` of option values that expands into one problem or method per
combination.  Every run is identified by a key that hashes everything it depends
on, so a changed setting runs again while unchanged runs are found in the store.
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from symid.expr import parse_sympy
from symid.systems import system_class


def _hash(obj) -> str:
    text = json.dumps(obj, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _label(name: str, combo: dict) -> str:
    return name + "".join(f"/{k}={v}" for k, v in combo.items())


def _config(obj, optional: dict) -> dict:
    """``dataclasses.asdict(obj)`` without the ``optional`` fields left at their defaults.

    Fields added after a study first ran stay out of its run keys while unused, so
    stored runs are not run again.
    """
    return {k: v for k, v in dataclasses.asdict(obj).items()
            if k not in optional or v != optional[k]}


def _matches(name: str, patterns) -> bool:
    """``name`` is one of ``patterns`` or starts with ``pattern + "/"`` (a grid point)."""
    return any(name == p or name.startswith(f"{p}/") for p in patterns)


def _expand(grid: dict) -> list[dict]:
    if not grid:
        return [{}]
    keys = list(grid)
    return [dict(zip(keys, values, strict=True))
            for values in itertools.product(*(grid[k] for k in keys))]


@dataclass(frozen=True)
class Problem:
    """Where a run's data come from.

    Parameters
    ----------
    name : str
    system : str
        A registered system (``symid.systems.list_systems()``).
    protocol : str
        Training protocol; ``options`` are passed to it.
    tests : dict of str to dict
        Test data sets: name -> ``{"protocol": ..., "options": {...}}``.
    variables : tuple of str, optional
        Modelled variables, one run each (default: every state).
    model : dict
        Dynamic-model settings: ``{"kind": "state-space" | "narx", ...}`` (``target``,
        ``ny``, ``nu``, ``model_inputs``).
    split : tuple of int, optional
        Split the training protocol's sequences into parts (train first, then the
        ``split_names`` of the others) instead of collecting test protocols.  The
        ``tests`` may then name split parts without a protocol, to give their
        ``metrics``.
    prior : str, optional
        The paper's prior knowledge of the modelled variables, by system:
        ``"turtlebot"``, ``"drone"`` or ``"magman"``
        (:func:`symid.experiments._execute.prior_of`).  It drives the BOSNGP search,
        the final model selection and the ``c_c`` metric.
    estimator : dict
        Settings for every method's estimator on this problem that it takes (e.g. the
        function set and ``n_features`` a paper fixes per problem); a method's own
        params win.
    data_seed : int, optional
        Every run uses the data of this seed (one data set, as measured once in the
        papers); by default each run's data come from its own seed.

    Notes
    -----
    A test entry may carry ``"metrics"``: what to measure on it, from ``"rmse"``,
    ``"rmse_sim"`` (the default pair), ``"c_c"`` (constraint violation of the prior),
    ``"ed"`` (the one-step error as a derivative error, pooled over the sets that ask
    into ``test_ed``) and ``"offset"`` (``|y_sim(end) - rest|`` of the fed-back
    simulation, ``"rest"`` default 0).
    """

    name: str
    system: str
    protocol: str
    options: dict = field(default_factory=dict)
    tests: dict = field(default_factory=dict)
    variables: tuple[str, ...] | None = None
    model: dict = field(default_factory=dict)
    split: tuple[int, ...] | None = None
    split_names: tuple[str, ...] = ()
    params: dict = field(default_factory=dict)
    prior: str | None = None
    estimator: dict = field(default_factory=dict)
    data_seed: int | None = None

    def config(self) -> dict:
        return _config(self, {"prior": None, "estimator": {}, "data_seed": None})


@dataclass(frozen=True)
class Method:
    """A learner and its settings.

    Parameters
    ----------
    name : str
    estimator : str
        ``"sngp"``, ``"bosngp"``, ``"mggp"``, ``"graybox"`` or ``"busy"``.
    params : dict
        Estimator settings.
    problems : tuple of str, optional
        Run only on these problems (a name also matches its grid points); default all.
    per_variable : dict of str to dict
        Settings for one modelled variable only (e.g. its prior features).
    """

    name: str
    estimator: str = "sngp"
    params: dict = field(default_factory=dict)
    problems: tuple[str, ...] | None = None
    per_variable: dict = field(default_factory=dict)

    def config(self) -> dict:
        return _config(self, {"problems": None, "per_variable": {}})

    def runs_on(self, problem: str) -> bool:
        return self.problems is None or _matches(problem, self.problems)


@dataclass(frozen=True)
class RunSpec:
    """One run: a problem, a method, a modelled variable and a seed."""

    experiment: str
    problem: Problem
    method: Method
    variable: str
    seed: int

    @property
    def key(self) -> str:
        digest = _hash([self.problem.config(), self.method.config(), self.variable, self.seed])
        return (f"{self.experiment}|{self.problem.name}|{self.method.name}|{self.variable}|"
                f"{self.seed}|{digest}")

    @property
    def params(self) -> dict:
        return {**self.problem.params, **self.method.params}


@dataclass(frozen=True)
class Experiment:
    """Problems x methods x variables x ``runs`` seeds.

    Parameters
    ----------
    name : str
    problems, methods : tuple
    runs : int
        Default number of seeds.
    description : str
    smoke : dict
        The small profile (``--smoke``): ``runs``, ``method_params`` merged into every
        method's settings, ``estimator_params`` (``{estimator: params}``) merged into
        the methods of that estimator, ``problems`` / ``methods``: the names to keep.
    report : dict
        Hints for the report: ``metrics`` to tabulate, ``heatmaps`` as
        ``[[x, y, metric], ...]`` over parameter columns, ``study``: the name of a
        study-specific report (the :class:`~symid.experiments.Study` of that name).
    """

    name: str
    problems: tuple[Problem, ...]
    methods: tuple[Method, ...]
    runs: int = 10
    description: str = ""
    smoke: dict = field(default_factory=dict)
    report: dict = field(default_factory=dict)

    @property
    def spec_hash(self) -> str:
        return _hash([[p.config() for p in self.problems], [m.config() for m in self.methods]])

    def run_specs(self, runs: int | None = None) -> list[RunSpec]:
        """Every run, seeds ``0 .. runs - 1``, in a fixed order."""
        n = self.runs if runs is None else runs
        out = []
        for problem, method in itertools.product(self.problems, self.methods):
            if not method.runs_on(problem.name):
                continue
            for variable in problem.variables or _states_of(problem.system):
                out += [RunSpec(self.name, problem, method, variable, s) for s in range(n)]
        return out

    def smoke_profile(self) -> Experiment:
        """The same experiment, small: fewer seeds, problems, methods and generations."""
        s = self.smoke
        keep_m = s.get("methods") or [m.name for m in self.methods]
        keep_p = s.get("problems") or [p.name for p in self.problems]
        by_estimator = s.get("estimator_params", {})
        methods = tuple(dataclasses.replace(m, params={**m.params,
                                                       **s.get("method_params", {}),
                                                       **by_estimator.get(m.estimator, {})})
                        for m in self.methods if m.name in keep_m)
        problems = tuple(p for p in self.problems if p.name in keep_p)
        return dataclasses.replace(self, problems=problems, methods=methods,
                                   runs=s.get("runs", 2))

    def select(self, problems=None, methods=None) -> Experiment:
        """The same experiment on some of its problems and methods only.

        A name matches itself and its grid points (``sngp`` matches ``sngp/n_features=1``).
        Run keys do not depend on the selection, so runs stored by a selection are
        skipped by the whole experiment and the other way round.

        Raises ValueError naming the problems or methods when one of them matches none.
        """
        out = self
        for field_name, wanted in (("problems", problems), ("methods", methods)):
            if not wanted:
                continue
            names = [x.name for x in getattr(out, field_name)]
            unknown = [q for q in wanted if not any(_matches(n, [q]) for n in names)]
            if unknown:
                raise ValueError(f"experiment {self.name!r} has no {field_name[:-1]}(s) "
                                 f"{unknown}; its {field_name} are {names}")
            kept = tuple(x for x in getattr(out, field_name) if _matches(x.name, wanted))
            changes: dict[str, Any] = {field_name: kept}
            out = dataclasses.replace(out, **changes)
        return out


def _states_of(system: str) -> tuple[str, ...]:
    cls = system_class(system)
    return tuple(cls.output_names or cls.state_names)


# ------------------------------------------------------------------ building specs
def problems_from(entry: dict) -> list[Problem]:
    """Problems from a spec entry; ``grid`` over protocol options expands it."""
    entry = dict(entry)
    grid = entry.pop("grid", {})
    out = []
    for combo in _expand(grid):
        options = {**entry.get("options", {}), **combo}
        fields = {k: v for k, v in entry.items() if k != "options"}
        fields["variables"] = tuple(fields["variables"]) if fields.get("variables") else None
        fields["split"] = tuple(fields["split"]) if fields.get("split") else None
        fields["split_names"] = tuple(fields.get("split_names", ()))
        out.append(Problem(**{**fields, "name": _label(entry["name"], combo),
                              "options": options, "params": combo}))
    return out


def methods_from(entry: dict) -> list[Method]:
    """Methods from a spec entry; ``grid`` over estimator settings expands it."""
    entry = dict(entry)
    grid = entry.pop("grid", {})
    problems = tuple(entry["problems"]) if entry.get("problems") else None
    return [Method(name=_label(entry["name"], combo), estimator=entry.get("estimator", "sngp"),
                   params={**entry.get("params", {}), **combo}, problems=problems,
                   per_variable=dict(entry.get("per_variable", {})))
            for combo in _expand(grid)]


def _expression_line(text: str | None, expression: str) -> str:
    """`` line N`` of the first line of ``text`` that holds ``expression`` (else empty)."""
    if text:
        for number, line in enumerate(text.splitlines(), start=1):
            if expression in line:
                return f" line {number}"
    return ""


def _check_prior_features(methods, source: str, text: str | None = None) -> None:
    """Parse every text prior feature of the methods now (the expression parser never
    evaluates text), so that a bad one is named with the file, line and method."""
    for method in methods:
        for settings in (method.params, *method.per_variable.values()):
            if not isinstance(settings, dict):
                continue
            values = settings.get("prior_features")
            values = [values] if isinstance(values, str) else values
            for value in values if isinstance(values, list | tuple) else ():
                if isinstance(value, str):
                    where = f"{source}{_expression_line(text, value)}"
                    parse_sympy(value, what=f"{where}: method {method.name!r} prior_features",
                                closed=False)


def experiment_from_dict(doc: dict, source: str = "spec", text: str | None = None
                         ) -> Experiment:
    """An :class:`Experiment` from a parsed TOML document (or an equivalent dict).

    ``text``, the TOML text, lets errors in prior-feature expressions name their line.
    """
    known = {"name", "description", "runs", "problems", "methods", "smoke", "report"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise ValueError(f"{source}: unknown key(s) {unknown}; known: {sorted(known)}")
    for key in ("name", "problems", "methods"):
        if key not in doc:
            raise ValueError(f"{source}: missing {key!r}")
    try:
        problems = [p for entry in doc["problems"] for p in problems_from(entry)]
        methods = [m for entry in doc["methods"] for m in methods_from(entry)]
    except (TypeError, KeyError) as exc:
        raise ValueError(f"{source}: bad problem or method entry: {exc}") from None
    _check_prior_features(methods, source, text)
    return Experiment(name=doc["name"], problems=tuple(problems), methods=tuple(methods),
                      runs=int(doc.get("runs", 10)), description=doc.get("description", ""),
                      smoke=doc.get("smoke", {}), report=doc.get("report", {}))


def load_spec(path) -> Experiment:
    """Read an experiment from a TOML file; errors name the file and the line."""
    path = Path(path)
    try:
        text = path.read_text()
        doc = tomllib.loads(text)
    except FileNotFoundError:
        raise FileNotFoundError(f"no such spec file: {path}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return experiment_from_dict(doc, str(path), text)
