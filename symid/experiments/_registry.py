"""Studies register with the runner: their experiments, their run kinds and their reports.

The runner knows no study by name.  A study is a :class:`Study` (a name, a function that
returns its :class:`~symid.experiments.Experiment`, optionally a report and the run kinds
it measures itself); :func:`register_study` adds it.  symid's own studies live in
``symid.studies`` and are found through the ``symid.studies`` entry-point group, like a
third-party package's, so a fresh worker process that meets a run of an unknown kind loads
them (:func:`load_studies`) before it gives up.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib.metadata import entry_points

from symid.experiments._spec import Experiment, load_spec

ENTRY_POINT_GROUP = "symid.studies"
"""Entry-point group whose modules register studies when imported."""

STANDARD_KINDS = ("state-space", "narx")
"""Run kinds the runner measures itself: one dynamic model of one variable."""


@dataclass(frozen=True)
class Study:
    """One shipped study.

    Parameters
    ----------
    name : str
        Its name for ``symid reproduce NAME``.
    experiment : callable
        ``experiment() -> Experiment``: the full spec (its smoke profile included).
    report : callable, optional
        ``report(store, experiment, out_dir) -> list[Path]``: the study's own tables and
        figures, used when the experiment's ``report`` names this study.
    run_kinds : mapping, optional
        ``{kind: measure}`` for problems whose ``model["kind"]`` is not a dynamic model;
        ``measure(run) -> (metrics, model_doc)`` does the whole run.
    """

    name: str
    experiment: Callable[[], Experiment]
    report: Callable | None = None
    run_kinds: Mapping[str, Callable] = field(default_factory=dict)


_STUDIES: dict[str, Study] = {}
_RUN_KINDS: dict[str, Callable] = {}


def register_study(study: Study) -> Study:
    """Add a study (a later one of the same name replaces it); returns it."""
    for kind in study.run_kinds:
        if kind in STANDARD_KINDS:
            raise ValueError(f"study {study.name!r}: run kind {kind!r} is the runner's own")
    _STUDIES[study.name] = study
    _RUN_KINDS.update(study.run_kinds)
    return study


@functools.cache
def load_studies() -> None:
    """Import every module of the entry-point group once (they register their studies)."""
    for point in entry_points(group=ENTRY_POINT_GROUP):
        point.load()


def studies() -> dict[str, Study]:
    """The registered studies by name (after :func:`load_studies`)."""
    load_studies()
    return dict(_STUDIES)


def list_experiments() -> list[str]:
    """Names of the registered studies, sorted."""
    return sorted(studies())


def get_experiment(name: str) -> Experiment:
    """A registered study's experiment by name, or a TOML spec file by path."""
    known = studies()
    if name in known:
        return known[name].experiment()
    if name.endswith(".toml"):
        return load_spec(name)
    raise ValueError(f"unknown experiment {name!r}; known: {sorted(known)} "
                     "(or a path to a .toml spec)")


def study_report(name: str) -> Callable:
    """The report of the study named by an experiment's ``report["study"]``."""
    known = studies()
    report = known[name].report if name in known else None
    if report is None:
        with_reports = sorted(n for n, s in known.items() if s.report is not None)
        raise ValueError(f"unknown study report {name!r}; known: {with_reports}")
    return report


def run_kind(kind: str) -> Callable:
    """The measure of a run kind that a study registered."""
    if kind not in _RUN_KINDS:
        load_studies()
    if kind not in _RUN_KINDS:
        raise ValueError(f"unknown model kind {kind!r}; known: "
                         f"{[*STANDARD_KINDS, *sorted(_RUN_KINDS)]} (a study's kind is known "
                         f"once its package is installed: entry points {ENTRY_POINT_GROUP!r})")
    return _RUN_KINDS[kind]
