"""The BOSNGP study: Tables 1-4 and Figs. 8-10 of Kubalik, Derner & Babuska (2021), and
the Results Summary of Derner et al. (seed slides), from the runs of ``symid reproduce
bosngp``.

- Tables 2-4 (one per problem): median training RMSE, validation RMSE_sim, validation
  ``C_c`` and test RMSE_sim of every method and variable.  **Bold**: the lowest median;
  a dagger: the method differs from every other method of the table (two-sided Wilcoxon
  rank-sum, p < 0.05); a double dagger: significantly better than the other BOSNGP
  variant (the paper's grey cells).
- Table 1: the pools of final models (every candidate of every run) of BOSNGP-1p
  (phase I) and of the second phase of BOSNGP-2p: median validation RMSE_sim and ``C_c``,
  and where the Pareto fronts and the selected models of BOSNGP-2p come from.
- Fig. 8: those pools in the (validation RMSE_sim, validation ``C_c``) plane.
- Fig. 9: fed-back simulations (Eq. 4) on the test sets, per method the run whose test
  RMSE_sim is closest to the median.
- Fig. 10: magman, the last 1.5 s of the simulations on the test sets and on the long
  settles, models closest to the median validation RMSE_sim; and the settle offsets.
  (The figures are drawn in :mod:`symid.studies.bosngp._figures`.)
- Results Summary (seed): median one-step derivative error on the test sets
  ``e_d^test`` of Baseline / Constrained (BOSNGP-2p) without and with prior features.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from scipy.stats import ranksums

from symid.experiments import (
    DAGGER,
    DASH,
    done_runs,
    markdown_table,
    pairwise_tests,
    quartiles,
    summary_table,
)
from symid.studies.bosngp._figures import offset_plots, pool_plots, trace_figures
from symid.studies.bosngp._pools import ONE_PHASE, TWO_PHASE, pool_frame

DOUBLE_DAGGER = "\u2021"
TABLE_NUMBERS = {"turtlebot": 2, "drone": 3, "magman": 4}
BASE_METRICS = (("train_rmse", "training RMSE"), ("validation_rmse_sim", "validation RMSE_sim"),
                ("validation_c_c", "validation C_c"))
NOT_INCLUDED = "Not included"


def fmt(x) -> str:
    """3 significant digits in scientific notation; ``diverged`` for infinity."""
    if x is None or (isinstance(x, float) and np.isnan(x)):
        return DASH
    x = float(x)
    if np.isinf(x):
        return "diverged"
    return "0" if x == 0 else f"{x:.2e}"


def _ordered(methods, order) -> list[str]:
    """``methods`` with those in ``order`` first, in that order."""
    methods = list(dict.fromkeys(methods))
    return [m for m in order if m in methods] + [m for m in methods if m not in order]


def _rank_test(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    a, b = a[~np.isnan(a)], b[~np.isnan(b)]
    if a.size == 0 or b.size == 0:
        return np.nan
    return float(ranksums(a, b).pvalue)


# ------------------------------------------------------------------ Tables 2-4
def comparison_table(frame, metrics, methods=None, compare=None, alpha: float = 0.05,
                     variables=None) -> pd.DataFrame:
    """One problem's table: a row per variable and method, a column per metric.

    Parameters
    ----------
    frame : DataFrame
        The runs of one problem (the run store's ``frame``).
    metrics : sequence of (str, str)
        Metric column and header; columns the frame lacks are left out.
    methods : sequence of str, optional
        Methods to show, in this order (default: every method of the frame).
    compare : (str, str), optional
        Two methods whose pairwise test gives the double dagger (the paper's grey cell).
    variables : sequence of str, optional
        Order of the variables (default: as in the frame).

    Returns
    -------
    DataFrame of str
        Columns ``variable, method, runs`` and one per metric:
        ``median`` (bold when the lowest), a dagger when the method differs from every
        other method shown, a double dagger when it is significantly better than the
        other method of ``compare``, and ``(k/n diverged)`` for diverged runs.
    """
    done = done_runs(frame)
    if methods is not None:
        done = done[done["method"].isin(methods)]
    order = _ordered(done["method"], methods or [])
    metrics = [(m, h) for m, h in metrics if m in done.columns and done[m].notna().any()]
    names = [m for m, _ in metrics]
    if done.empty or not names:
        return pd.DataFrame(columns=["variable", "method", "runs", *(h for _, h in metrics)])
    var_order = _ordered(done["variable"], variables or [])
    done = done.assign(_v=done["variable"].map(var_order.index),
                       _m=done["method"].map(order.index)).sort_values(["_v", "_m"],
                                                                      kind="stable")
    summary = summary_table(done, names, by=("variable",), alpha=alpha)
    better = _better_of_pair(done, names, compare, alpha)
    rows = []
    for _, row in summary.iterrows():
        runs = int(((done["variable"] == row["variable"])
                    & (done["method"] == row["method"])).sum())
        cells = {}
        for metric, header in metrics:
            cells[header] = _cell(row, metric, better.get((row["variable"], metric)))
        rows.append({"variable": row["variable"], "method": row["method"], "runs": runs,
                     **cells})
    return pd.DataFrame(rows)


def _better_of_pair(done, metrics, compare, alpha) -> dict:
    """``{(variable, metric): method}``: the significantly better one of ``compare``."""
    if not compare or not set(compare) <= set(done["method"]):
        return {}
    pair = done[done["method"].isin(compare)]
    out = {}
    for metric in metrics:
        tests = pairwise_tests(pair, metric, by=("variable",), alpha=alpha)
        for _, t in tests.iterrows():
            if t["significant"] and t["better"] is not None:
                out[t["variable"], metric] = t["better"]
    return out


def _cell(row, metric: str, pair_better) -> str:
    n, k = row[f"{metric}_n"], row[f"{metric}_n_diverged"]
    if not n:
        return DASH
    text = fmt(row[f"{metric}_median"])
    text = f"**{text}**" if row[f"{metric}_best"] else text
    text += f" {DAGGER}" if row[f"{metric}_significant"] else ""
    text += f" {DOUBLE_DAGGER}" if pair_better == row["method"] else ""
    return text + (f" ({k}/{n} diverged)" if k else "")


def problem_metrics(tests) -> list[tuple[str, str]]:
    """The columns of Tables 2-4: the base metrics, RMSE_sim on each test set, run time."""
    return [*BASE_METRICS, *((f"{t}_rmse_sim", f"{t} RMSE_sim") for t in tests),
            ("fit_s", "run time [s]")]


# ------------------------------------------------------------------ Table 1
def pool_table(frame, one: str = ONE_PHASE, two: str = TWO_PHASE,
               alpha: float = 0.05) -> pd.DataFrame:
    """Table 1: the pools of phase I (``one``) and phase II (of ``two``) per problem and variable.

    Medians over every final model of every run of validation RMSE_sim and ``C_c``:
    phase I = the models of BOSNGP-1p, phase II = those made by the second phase of
    BOSNGP-2p (as Fig. 8).  Bold: the lower of the two; a double dagger: significantly
    lower (two-sided rank-sum test, p < ``alpha``).

    Returns
    -------
    DataFrame of str
        Columns ``problem, variable``, then ``phase I`` and ``phase II`` validation
        RMSE_sim and C_c, and the p-values of the two rank-sum tests.
    """
    rows = []
    for (problem, variable), first, second, _ in _pools(frame, one, two):
        row = {"problem": problem, "variable": variable}
        cells, p_values = {}, {}
        for metric, header in (("rmse_sim", "validation RMSE_sim"), ("c_c", "validation C_c")):
            a, b = first[metric].to_numpy(), second[metric].to_numpy()
            ma, mb = quartiles(a[~np.isnan(a)])[1], quartiles(b[~np.isnan(b)])[1]
            p = _rank_test(a, b)
            for phase, mine, other in (("I", ma, mb), ("II", mb, ma)):
                text = fmt(mine)
                if np.isfinite(mine) and np.isfinite(other) and mine < other:
                    text = f"**{text}**" + (f" {DOUBLE_DAGGER}" if p < alpha else "")
                cells[f"phase {phase}: {header}"] = text
            p_values[f"p ({header})"] = DASH if np.isnan(p) else f"{p:.2g}"
        ordered = [k for k in cells if k.startswith("phase I:")] + [
            k for k in cells if k.startswith("phase II:")]
        rows.append({**row, **{k: cells[k] for k in ordered}, **p_values})
    return pd.DataFrame(rows)


def _pools(frame, one, two):
    """Per (problem, variable): the pool of ``one``, of ``two``'s phase II and phase I."""
    pools = pool_frame(frame)
    for key, group in pools.groupby(["problem", "variable"], sort=False):
        yield (key, group[group["method"] == one],
               group[(group["method"] == two) & (group["phase"] == 2)],
               group[(group["method"] == two) & (group["phase"] == 1)])


def provenance_table(frame, one: str = ONE_PHASE, two: str = TWO_PHASE) -> pd.DataFrame:
    """Where the models come from: pool sizes, and per run of ``two`` the phases of its
    final models, of those on the training front (``C_t``, ``C_c``) and on the validation
    front (RMSE_sim, ``C_c``), and of the selected model (Algorithm 2).

    Returns
    -------
    DataFrame of str
        Columns ``problem, variable``; the pool sizes ``one`` / ``two`` phase I / phase
        II (models over all runs); the phase-I models of ``two``: median validation
        RMSE_sim and C_c; mean counts per run of ``two`` as ``I / II``; and how many
        runs selected a phase-II model.
    """
    done = done_runs(frame)
    rows = []
    for (problem, variable), first, second, early in _pools(frame, one, two):
        runs = done[(done["problem"] == problem) & (done["variable"] == variable)
                    & (done["method"] == two)]
        row = {"problem": problem, "variable": variable,
               f"models: {one} / {two} I / {two} II": f"{len(first)} / {len(early)} / "
                                                      f"{len(second)}"}
        for metric, header in (("rmse_sim", "RMSE_sim"), ("c_c", "C_c")):
            e = early[metric].to_numpy()
            row[f"{two} phase I: validation {header}"] = fmt(quartiles(e[~np.isnan(e)])[1])
        rows.append({**row, **_phase_counts(runs)})
    return pd.DataFrame(rows)


def _mean(runs, col) -> str:
    if col not in runs.columns or runs[col].isna().all():
        return DASH
    return f"{runs[col].mean():.3g}"


def _phase_counts(runs) -> dict:
    """Per run of BOSNGP-2p: mean counts of final / front models per phase, selected phase."""
    out = {}
    for label, stem in (("final models", "n_candidates"), ("training front", "n_front"),
                        ("validation front", "n_vfront")):
        out[f"{label} per run (I / II)"] = f"{_mean(runs, stem + '_p1')} / " \
                                           f"{_mean(runs, stem + '_p2')}"
    if "selected_phase" in runs.columns and runs["selected_phase"].notna().any():
        phases = runs["selected_phase"].dropna()
        out["selected from phase II"] = f"{int((phases == 2).sum())}/{len(phases)}"
    else:
        out["selected from phase II"] = DASH
    return out


# ------------------------------------------------------------------ Results Summary
def results_summary(frame, mapping: dict, metric: str = "test_ed",
                    alpha: float = 0.05) -> pd.DataFrame:
    """The seed's Results Summary: median ``e_d^test`` by scenario and prior features.

    Parameters
    ----------
    frame : DataFrame
        Runs of every problem.
    mapping : dict of str to (str, str)
        Method -> (scenario, prior features), e.g. ``"BOSNGP-2p+PF1": ("Constrained",
        "1 prior feature")``; methods not listed are left out.
    metric : str
        The one-step derivative error pooled over the test sets (``RMSE / Ts``).

    Returns
    -------
    DataFrame of str
        Columns ``problem, variable, scenario, prior feature, runs, median e_d^test
        [q1, q3]`` and ``vs not included``: the rank-sum p-value against the same
        scenario without prior features, with a double dagger when significantly lower.
    """
    done = done_runs(frame)
    done = done[done["method"].isin(list(mapping))]
    if metric not in done.columns:
        return pd.DataFrame()
    rows = []
    order = list(mapping)
    for (problem, variable), group in done.groupby(["problem", "variable"], sort=False):
        values = {m: pd.to_numeric(g[metric], errors="coerce").dropna().to_numpy(float)
                  for m, g in group.groupby("method")}
        present = [m for m in order if m in values]
        if not any(tuple(mapping[m])[1] != NOT_INCLUDED for m in present):
            continue    # no prior-feature variant on this problem
        for method in present:
            scenario, feature = tuple(mapping[method])
            v = values[method]
            q1, med, q3 = quartiles(v)
            base = next((m for m in present
                         if tuple(mapping[m]) == (scenario, NOT_INCLUDED)), None)
            versus = DASH
            if base is not None and base != method:
                p = _rank_test(v, values[base])
                lower = med < quartiles(values[base])[1]
                versus = DASH if np.isnan(p) else (
                    f"p = {p:.2g}" + (f" {DOUBLE_DAGGER}" if p < alpha and lower else ""))
            rows.append({"problem": problem, "variable": variable, "scenario": scenario,
                         "prior feature": feature, "method": method, "runs": len(v),
                         f"median {metric}": f"{fmt(med)} [{fmt(q1)}, {fmt(q3)}]",
                         "vs not included": versus})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ the report
def _section(title: str, table: pd.DataFrame, note: str = "") -> str:
    if table is None or table.empty:
        return ""
    return f"## {title}\n\n{markdown_table(table)}\n" + (f"\n{note}\n" if note else "")


MARKS = (f"Median over the runs, 3 significant digits. **Bold**: the lowest median. "
         f"{DAGGER}: differs from every other method of the table (two-sided Wilcoxon "
         f"rank-sum test, p < 0.05). {DOUBLE_DAGGER}: significantly better than the other "
         "BOSNGP variant (the paper's grey cells).")


def markdown(frame, experiment, hints: dict, figures=()) -> str:
    """The study's Markdown: Tables 2-4, Table 1, offsets, Results Summary, figures."""
    done = done_runs(frame)
    parts = [f"# {experiment.name}: {experiment.description}"]
    methods = list(hints.get("table_methods") or [m.name for m in experiment.methods])
    compare = hints.get("compare")
    tests = hints.get("tests", {})
    for problem in [p.name for p in experiment.problems]:
        rows = done[done["problem"] == problem]
        if rows.empty:
            continue
        number = TABLE_NUMBERS.get(problem)
        spec = next(p for p in experiment.problems if p.name == problem)
        table = comparison_table(rows, problem_metrics(tests.get(problem, [])), methods,
                                 compare, variables=spec.variables)
        label = f"Table {number}" if number else "Table"
        parts.append(_section(f"{label}: {problem}", table, MARKS))
    pair = compare or (ONE_PHASE, TWO_PHASE)
    parts.append(_section(
        "Table 1: pools of final models by phase", pool_table(done, *pair),
        f"Medians over every final model of every run: phase I = the models of {pair[0]}, "
        f"phase II = those of the second phase of {pair[1]}. **Bold**: the lower median; "
        f"{DOUBLE_DAGGER}: significantly lower (two-sided rank-sum test, p < 0.05)."))
    parts.append(_section(
        "Table 1b: where the final models come from", provenance_table(done, *pair),
        f"Mean counts per run of {pair[1]} as phase I / phase II; the training front is "
        "the non-dominated set in (training RMSE, training C_c), the validation front in "
        "(validation RMSE_sim, validation C_c)."))
    offsets = [m for m in hints.get("offsets", []) if m in done.columns]
    for problem in done["problem"].unique():
        rows = done[(done["problem"] == problem)]
        used = [m for m in offsets if rows[m].notna().any()]
        if used:
            parts.append(_section(
                f"Fig. 10: settle offsets, {problem}",
                comparison_table(rows, [(m, m) for m in used],
                                 [m.name for m in experiment.methods], compare),
                "|y_sim(end) - 0| of the fed-back simulation of a 30-s settle above each test "
                "coil (rest: y = 0 above the active coil). " + MARKS))
    summary = results_summary(done, hints.get("summary", {}),
                              hints.get("summary_metric", "test_ed"))
    parts.append(_section(
        "Results Summary (seed slides)", summary,
        "Median [quartiles] of the one-step error as a derivative error, RMSE / Ts, pooled "
        f"over the test sets. {DOUBLE_DAGGER}: significantly lower than the same scenario "
        "without prior features."))
    if figures:
        parts.append("## Figures\n\n" + "\n\n".join(
            f"![{p.stem}]({p.parent.name}/{p.name})" for p in figures))
    return "\n\n".join(p for p in parts if p) + "\n"


def bosngp_report(store, experiment, out_dir, plots: bool = True,
                  frame=None) -> list[Path]:
    """Write ``bosngp.md`` (Tables 1-4, offsets, Results Summary) and Figs. 8-10.

    Parameters
    ----------
    store : RunStore
    experiment : Experiment
        The spec of the runs (to rebuild their data for the traces).
    out_dir : path
    plots : bool, default=True
    frame : DataFrame, optional
        The runs to report (default: every stored run of the experiment).

    Returns
    -------
    list of Path
        The Markdown file, then the figures (``out_dir/figures``).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    frame = store.frame(experiment.name) if frame is None else frame
    hints = experiment.report
    figures = []
    if plots and not done_runs(frame).empty:
        methods = list(hints.get("table_methods") or [m.name for m in experiment.methods])
        figures += pool_plots(frame, out_dir, *(hints.get("compare") or (ONE_PHASE,
                                                                          TWO_PHASE)))
        figures += trace_figures(store, experiment, frame, out_dir, methods,
                                 hints.get("tests", {}))
        figures += offset_plots(frame, out_dir, hints.get("offsets", []))
    path = out_dir / "bosngp.md"
    path.write_text(markdown(frame, experiment, hints, figures), encoding="utf-8")
    return [path, *figures]
