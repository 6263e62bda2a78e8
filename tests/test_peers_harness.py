"""The peer benchmark harness (benchmarks/peers): problems, adapters, runner, tables.

The key check is that every problem's true expression reproduces its targets; the
ODE-Strogatz equations are also checked against a second, independent NumPy
transcription and against finite differences of the simulated trajectories.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

PEERS_DIR = Path(__file__).resolve().parents[1] / "benchmarks" / "peers"
sys.path.insert(0, str(PEERS_DIR))

import peers as P  # noqa: E402
import problems as B  # noqa: E402
import run as R  # noqa: E402


@pytest.fixture(scope="module")
def problems():
    return B.make_problems(0, list(B.CLEAN_FAMILIES))


def _tiny(problems, name):
    return next(p for p in problems if p.name == name)


# ----------------------------------------------------------------------------- problems
def test_problem_set_is_complete_and_well_formed(problems):
    names = [p.name for p in problems]
    assert len(names) == len(set(names)) == 32
    counts = pd.Series([p.family for p in problems]).value_counts().to_dict()
    assert counts == {"mobile-robot": 12, "pendulum": 4, "strogatz": 14, "drone": 1,
                      "magman": 1}
    for p in problems:
        assert p.X_train.shape == (len(p.y_train), len(p.variables)), p.name
        assert p.X_test.shape == (len(p.y_test), len(p.variables)), p.name
        assert np.all(np.isfinite(p.X_train)) and np.all(np.isfinite(p.y_train)), p.name
        assert np.all(np.isfinite(p.X_test)) and np.all(np.isfinite(p.y_test)), p.name
        assert np.std(p.y_train) > 0 and p.library, p.name
        assert p.X_train.flags.writeable and p.X_test.flags.writeable
    sizes = {p.name: p.n_train for p in problems}
    assert sizes["mobile-robot/n=24/x"] == 24 and sizes["mobile-robot/n=100-noisy/phi"] == 100
    assert sizes["strogatz/glider/v"] == B.ODE_RUNS * B.ODE_SAMPLES == 400
    truthless = sorted(p.name for p in problems if p.truth is None)
    assert truthless == ["drone/figure8/vx-next", "pendulum/random-100/omega-next",
                         "pendulum/random-5s/omega-next"]


def test_true_expressions_reproduce_the_targets(problems):
    for p in problems:
        if p.truth is None:
            continue
        on_test = B.evaluate(p.truth, p.variables, p.X_test)
        assert np.allclose(on_test, p.y_test, rtol=1e-9, atol=1e-9), p.name
        on_train = B.evaluate(p.truth, p.variables, p.X_train)
        if p.meta.get("noise_std"):
            resid = p.y_train - on_train
            assert 0.4e-3 < np.std(resid) < 2e-3, p.name
            assert not np.allclose(on_train, p.y_train, rtol=0, atol=1e-5), p.name
        else:
            assert np.allclose(on_train, p.y_train, rtol=1e-9, atol=1e-9), p.name


def _strogatz_numpy(name, a, b):
    """A second transcription of ODE-Strogatz (textbook parameter values)."""
    if name == "bacterial-respiration":
        q = a * b / (1 + 0.5 * a ** 2)
        return 20 - a - q, 10 - q
    if name == "bar-magnets":
        return 0.5 * np.sin(a - b) - np.sin(a), 0.5 * np.sin(b - a) - np.sin(b)
    if name == "glider":
        return -0.05 * a ** 2 - np.sin(b), a - np.cos(b) / a
    if name == "lotka-volterra":
        return a * (3 - a - 2 * b), b * (2 - a - b)
    if name == "predator-prey":
        return a * (4 - a - b / (1 + a)), b * (a / (1 + a) - 0.075 * b)
    if name == "shear-flow":
        return np.cos(a) / np.tan(b), (np.cos(b) ** 2 + 0.1 * np.sin(b) ** 2) * np.sin(a)
    if name == "van-der-pol":
        return 10 * (b - (a ** 3 - a) / 3), -a / 10
    raise KeyError(name)


def test_strogatz_equations_match_an_independent_transcription(problems):
    for p in problems:
        if p.family != "strogatz":
            continue
        system = p.name.split("/")[1]
        for X, y in ((p.X_train, p.y_train), (p.X_test, p.y_test)):
            want = _strogatz_numpy(system, X[:, 0], X[:, 1])[p.meta["component"]]
            assert np.allclose(y, want, rtol=1e-12, atol=1e-12), p.name


def test_strogatz_targets_are_the_derivatives_of_the_trajectories(problems):
    for p in problems:
        if p.family != "strogatz":
            continue
        j = p.meta["component"]
        S = p.X_train.reshape(B.ODE_RUNS, B.ODE_SAMPLES, 2)[..., j]
        central = (S[:, 2:] - S[:, :-2]) / (2 * B.ODE_TS)
        y = p.y_train.reshape(B.ODE_RUNS, B.ODE_SAMPLES)[:, 1:-1]
        r2 = 1 - np.sum((central - y) ** 2) / np.sum((y - y.mean()) ** 2)
        assert r2 > 0.9, (p.name, r2)


def test_hand_picked_libraries_are_full_rank(problems):
    for p in problems:
        cols = [np.ones(p.n_train)] + [B.evaluate(t, p.variables, p.X_train) for t in p.library]
        T = np.column_stack(cols)
        T = T / np.sqrt(np.mean(T ** 2, axis=0))
        assert np.linalg.matrix_rank(T) == T.shape[1], p.name


def test_the_registry_holds_the_noisy_and_real_families():
    assert set(B.FAMILIES) == set(B.CLEAN_FAMILIES) | {"noisy", "real"}


def test_fixed_and_filtered_selection():
    only = B.make_problems(0, ["strogatz/glider", "magman"])
    assert [p.name for p in only] == ["strogatz/glider/v", "strogatz/glider/theta",
                                      "magman/settle/acceleration"]
    with pytest.raises(ValueError, match="unknown problem"):
        B.make_problems(0, ["strogatz/no-such-system"])


# ----------------------------------------------------------------------------- adapters
@pytest.mark.parametrize("name", ["symid-sngp", "symid-mggp", "symid-bosngp",
                                  "symid-sngp-budget", "symid-sngp-auto", "symid-mggp-auto"])
def test_symid_adapters_return_a_parsable_model_matching_predict(problems, name):
    p = _tiny(problems, "mobile-robot/n=24/x")
    result = P.PEERS[name].fit(p.X_train, p.y_train, 1.0, 0, variables=p.variables,
                               X_test=p.X_test)
    assert result.status == "ok", result.error
    assert result.size >= 1 and result.native_size >= 1 and result.wall_s > 0
    lam = P.lambdify_model(result.model, p.variables)(p.X_test)
    assert np.allclose(lam, result.y_pred, rtol=1e-8, atol=1e-10)


def test_gplearn_division_reads_as_plain_division():
    pytest.importorskip("gplearn")
    import sympy

    expr = P.parse_model("div(x, sub(y, mul(x, 2)))", ("x", "y"), P._gplearn_locals())
    x, y = sorted(expr.free_symbols, key=str)   # the parser's symbols (with assumptions)
    assert sympy.simplify(expr - x / (y - 2 * x)) == 0


@pytest.mark.parametrize("name", ["gplearn", "sindy", "sindy-hand", "operon-mo"])
def test_peer_adapters_run_and_their_text_is_usable(problems, name):
    module = P.PEERS[name].modules[0]
    pytest.importorskip(module)
    p = _tiny(problems, "strogatz/glider/v")
    result = P.PEERS[name].fit(p.X_train[::4], p.y_train[::4], 0.5, 0,
                               variables=p.variables, X_test=p.X_test, library=p.library)
    assert result.status == "ok", result.error
    lam = P.lambdify_model(result.model, p.variables)(p.X_test)
    tol = 1e-4 * max(1.0, float(np.max(np.abs(result.y_pred))))  # Operon is float32
    assert np.allclose(lam, result.y_pred, rtol=0, atol=tol)
    if name == "sindy-hand":  # the best case: the exact terms are in the library
        assert R.score(p, result, 0.5)["exact"] in (True, None)


def test_sindy_regression_selects_a_sparse_exact_model():
    pytest.importorskip("pysindy")
    rng = np.random.default_rng(1)
    Theta = rng.normal(size=(60, 6))
    y = 3.0 * Theta[:, 1] - 0.02 * Theta[:, 4]
    coef, _ = P.sindy_regression(Theta, y)
    assert np.allclose(coef, [0, 3.0, 0, 0, -0.02, 0], atol=1e-9)


# ----------------------------------------------------------------------------- runner
class _Missing(P.Peer):
    name = "missing-peer"
    modules = ("no_such_module_for_symid_tests",)


class _Crashing(P.Peer):
    name = "crashing-peer"
    modules = ()

    def _fit(self, X, y, budget, seed, variables, library):
        raise RuntimeError("deliberate failure")


class _Sleeping(P.Peer):
    name = "sleeping-peer"
    modules = ()

    def _fit(self, X, y, budget, seed, variables, library):
        time.sleep(60)


class _Slow(P.Peer):
    name = "slow-peer"
    modules = ()

    def _fit(self, X, y, budget, seed, variables, library):
        time.sleep(budget * 2 + 1.1)
        return (lambda Xt: np.zeros(len(Xt))), 0, 1


def test_a_missing_peer_is_skipped_with_a_notice(monkeypatch):
    monkeypatch.setitem(P.PEERS, "missing-peer", _Missing())
    notices = []
    ok, skipped = R.select_peers(["symid-sngp", "missing-peer", "pysr"], log=notices.append)
    assert "missing-peer" not in ok and "pysr" not in ok
    assert [s[0] for s in skipped] == ["missing-peer", "pysr"]
    assert len(notices) == 2 and all("\n" not in n for n in notices)
    assert "not installed" in notices[0] and "Julia" in notices[1]
    with pytest.raises(SystemExit, match="unknown peer"):
        R.select_peers(["no-such-peer"])


@pytest.mark.parametrize("isolate", [False, True])
def test_a_crashing_adapter_is_recorded_not_raised(problems, monkeypatch, isolate):
    monkeypatch.setitem(P.PEERS, "crashing-peer", _Crashing())
    p = _tiny(problems, "mobile-robot/n=24/x")
    row = R.run_task(p, "crashing-peer", 0, 1.0, isolate=isolate)
    assert row["status"] == "crashed" and "deliberate failure" in row["error"]
    assert np.isnan(row["r2"]) and row["exact"] is None and not row["solved"]


def test_hard_timeout_and_overrun(problems, monkeypatch):
    monkeypatch.setitem(P.PEERS, "sleeping-peer", _Sleeping())
    monkeypatch.setitem(P.PEERS, "slow-peer", _Slow())
    p = _tiny(problems, "mobile-robot/n=24/x")
    start = time.perf_counter()
    row = R.run_task(p, "sleeping-peer", 0, 0.1, isolate=True, grace=0.5)
    assert row["status"] == "timeout" and time.perf_counter() - start < 10
    row = R.run_task(p, "slow-peer", 0, 0.05, isolate=False)
    assert row["status"] == "overrun" and np.isfinite(row["rmse"])


def test_table_writer_produces_the_expected_columns(tmp_path):
    base = {c: None for c in R.COLUMNS}
    rows = []
    for i, (peer, exact, r2) in enumerate([("a", True, 1.0), ("a", False, 0.9),
                                           ("b", False, 0.9995)]):
        rows.append(base | {"problem": "fam/p", "family": "fam", "peer": peer, "seed": i,
                            "status": "ok", "r2": r2, "rmse": 0.1 * i, "size": 5 + i,
                            "wall_s": 1.0 + i, "exact": exact, "accuracy": r2 > 0.999,
                            "solved": exact, "time_to_solution": 1.0 + i if exact else np.nan,
                            "has_truth": True})
    rows.append(base | {"problem": "fam/q", "family": "fam", "peer": "b", "seed": 0,
                        "status": "timeout", "has_truth": False, "wall_s": 9.0})
    path = R.write_report(pd.DataFrame(rows), tmp_path, skipped=[("pysr", "needs Julia")],
                          settings={"seeds": 1})
    csv = pd.read_csv(tmp_path / "peers.csv")
    assert list(csv.columns) == list(R.COLUMNS) and len(csv) == 4
    text = path.read_text()
    header = "| family | peer | " + " | ".join(R.SUMMARY_COLUMNS) + " |"
    assert header in text and "| problem | peer |" in text
    assert "skipped pysr: needs Julia" in text
    summary = R.summarize(pd.DataFrame(rows), ("family", "peer")).set_index("peer")
    assert summary.loc["a", "exact rate"] == "0.50 (1/2)"
    assert summary.loc["a", "median time to solution s"] == "1.00"
    assert summary.loc["b", "not ok"] == "1 timeout"
    assert summary.loc["b", "accuracy rate"] == "1.00 (1/1)"


def test_cli_runs_end_to_end(tmp_path, capsys):
    assert R.main(["--quick", "--peer", "symid-mggp", "pysr", "--problem",
                   "mobile-robot/n=24/x", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "skipping pysr" in out
    frame = pd.read_csv(tmp_path / "peers.csv")
    assert frame["status"].tolist() == ["ok"] and bool(frame["exact"].iloc[0])


class _Counting(P.Peer):
    name = "counting-peer"
    modules = ()
    calls: list = []

    def _fit(self, X, y, budget, seed, variables, library):
        self.calls.append(seed)
        return (lambda Xt: np.full(len(Xt), float(np.mean(y)))), 0, 1


def test_an_interrupted_benchmark_resumes_from_its_store(tmp_path, monkeypatch, capsys):
    counting = _Counting()
    monkeypatch.setitem(P.PEERS, "counting-peer", counting)
    argv = ["--peer", "counting-peer", "--problem", "mobile-robot/n=24/x", "--seeds", "2",
            "--budget", "1", "--no-isolate", "--out", str(tmp_path)]
    assert R.main(argv) == 0
    assert sorted(counting.calls) == [0, 1]
    first = pd.read_csv(tmp_path / "peers.csv")
    # an interruption that lost seed 1: only that run is done again
    with R.RunStore(tmp_path / R.STORE_NAME) as store:
        store._conn.execute('DELETE FROM runs WHERE "key" = ?',
                            (R.task_key("mobile-robot/n=24/x", "counting-peer", 1, 1.0),))
    assert R.main(argv) == 0
    assert sorted(counting.calls) == [0, 1, 1]
    assert "resuming: 1 of 2 runs" in capsys.readouterr().out
    again = pd.read_csv(tmp_path / "peers.csv")
    pd.testing.assert_frame_equal(first.drop(columns="wall_s"), again.drop(columns="wall_s"))
    assert R.main([*argv, "--rerun"]) == 0 and len(counting.calls) == 5
    # another budget is another run
    assert R.main([*argv[:-3], "--budget", "2", *argv[-3:]]) == 0 and len(counting.calls) == 7


# ----------------------------------------------------------------------------- noisy, real
import structure as S  # noqa: E402
import sysid_problems as SP  # noqa: E402


@pytest.fixture(scope="module")
def noisy():
    return B.make_problems(0, ["noisy/pendulum", "noisy/magman"])


def _gray_box(p, features):
    from symid.baselines import GrayBoxRegressor

    X = pd.DataFrame(p.X_train, columns=list(p.variables))
    return str(GrayBoxRegressor(list(features)).fit(X, p.y_train).model_.sympy())


def test_noisy_problems_are_the_protocols_one_step_data(noisy):
    assert [p.name for p in noisy] == ["noisy/pendulum/alpha", "noisy/pendulum/omega",
                                       "noisy/magman/y"]
    train, _, tests = SP.protocol_data("pendulum", 0)
    X, Y = train.transitions("next")
    omega = noisy[1]
    assert omega.variables == ("alpha", "omega", "u") and omega.family == "noisy/pendulum"
    assert np.array_equal(omega.X_train, X.to_numpy())
    assert np.array_equal(omega.y_train, Y["omega"].to_numpy())
    assert omega.n_train == len(train.frame) - 1
    assert len(omega.y_test) == sum(len(d.frame) - len(d.sequence_ids) for d in tests)
    assert noisy[2].variables == ("y", "v")      # the protocol's model_inputs
    for p in noisy:
        assert p.noisy and p.truth is None and p.structure
        variable = p.name.split("/")[-1]
        assert p.structure == tuple(SP.PROTOCOLS[p.meta["protocol"]].truth[variable])
        assert p.meta["true_terms"] == len(p.structure)
        assert np.isfinite(p.meta["reference_rmse"]) and p.meta["reference_rmse"] > 0
        assert set(p.variables) <= set(p.library)


def test_the_reference_is_least_squares_on_the_true_structure(noisy):
    p = noisy[1]
    model = _gray_box(p, p.structure)
    pred = P.lambdify_model(model, p.variables)(p.X_test)
    assert np.isclose(np.sqrt(np.mean((pred - p.y_test) ** 2)), p.meta["reference_rmse"])


def test_structure_recovery_accepts_the_true_terms_and_only_them(noisy):
    for p in noisy:
        model = _gray_box(p, p.structure)
        assert S.structure_solution(model, p.structure, p.variables, p.X_test, 0.9), p.name
        assert S.n_terms(model, p.variables) == len(p.structure)
        missing = _gray_box(p, p.structure[:-1])
        assert not S.structure_solution(missing, p.structure, p.variables, p.X_test, 0.9)
        extra = _gray_box(p, [*p.structure, f"{p.variables[0]}**2"])
        assert not S.structure_solution(extra, p.structure, p.variables, p.X_test, 0.9)


def test_structure_recovery_reads_inner_constants_to_three_digits():
    X = np.random.default_rng(0).uniform(-1, 1, size=(50, 3))
    names, truth = ("x", "vf", "phi"), ("x", "vf*cos(phi)")
    near = "1.0000002*x + 0.0500001*vf*cos(0.99999994*phi) - 3e-9"
    assert S.structure_solution(near, truth, names, X, 0.99)
    assert S.structure_solution("2*(x + 0.3*vf*cos(phi)) + 1", truth, names, X, 0.99)
    assert not S.structure_solution("x + 0.05*vf*cos(0.98*phi)", truth, names, X, 0.99)
    assert not S.structure_solution("x + 0.05*vf*cos(phi)", truth, names, X, 0.3)
    assert S.n_terms("2*(x + 0.3*vf*cos(phi)) + 1", names) == 2


def test_a_noisy_run_is_scored_by_error_size_and_structure(noisy):
    p = noisy[0]
    model = _gray_box(p, p.structure)
    predict = P.lambdify_model(model, p.variables)
    good = P.Result("ok", 0.1, model, 9, 2, predict(p.X_test))
    row = R.score(p, good, 1.0)
    assert row["structure"] is True and row["solved"] is True
    assert row["exact"] is None and row["accuracy"] is None
    assert row["terms"] == row["true_terms"] == 2 and np.isclose(row["rmse_ratio"], 1.0)
    assert row["truth"].startswith("structure:")
    alone = _gray_box(p, p.structure[:1])
    bad = R.score(p, P.Result("ok", 0.1, alone, 5, 1,
                              P.lambdify_model(alone, p.variables)(p.X_test)), 1.0)
    assert bad["structure"] is False and bad["rmse_ratio"] > 1.0 and bad["terms"] == 1


def test_real_problems_are_narx_regressions_of_the_records():
    try:
        folder = SP.data_dir()
    except FileNotFoundError:
        pytest.skip("the records of shared/data/sysid are not beside the repository")
    (p,) = B.make_problems(0, ["real/ball-and-beam"])
    ny, nu = SP.RECORDS["ball-and-beam"].lags[SP.REAL_LAG_CHOICE]
    assert p.variables == ("y", "y_1", "y_2", "u", "u_1", "u_2") and (ny, nu) == (3, 3)
    (u, y), (ut, yt) = SP.splits(folder, "ball-and-beam").values()
    assert p.n_train == len(y) - ny and len(p.y_test) == len(yt) - ny
    assert np.array_equal(p.y_train, y[ny:]) and np.array_equal(p.X_train[:, 0], y[ny - 1:-1])
    assert np.array_equal(p.X_train[:, 5], u[:-ny])
    assert p.noisy and p.structure is None and p.meta["reference"] == "linear ARX"


def test_a_missing_data_folder_skips_the_real_family_unless_asked(monkeypatch, capsys):
    def missing():
        raise FileNotFoundError("data folder X not found")

    monkeypatch.setattr(SP, "data_dir", missing)
    assert SP.real_problems(0) == []
    assert "skipping the 'real' problems" in capsys.readouterr().err
    with pytest.raises(FileNotFoundError, match="not found"):
        SP.real_problems(0, ["real/tanks"])


def test_operon_runs_until_its_budget_and_chooses_by_bic():
    mo, so = P.PEERS["operon-mo"].settings(10, 3), P.PEERS["operon"].settings(10, 3)
    assert mo["model_selection_criterion"] == "bayesian_information_criterion"
    assert mo["objectives"] == ["r2", "length"] and so["objectives"] == ["r2"]
    for s in (mo, so):
        assert s["population_size"] == 1000 and s["max_time"] == 10 and s["random_state"] == 3
        assert s["max_evaluations"] > 10 ** 12
    assert P.operon_generations(1) == 100 < P.operon_generations(60)
