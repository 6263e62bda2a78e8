"""The SRBench ground-truth benchmark (benchmarks/srbench.py, benchmarks/peers/feynman.py).

The Feynman problems are built from a small equation table written here in the format of
``FeynmanEquations.csv`` (four of its rows), so the tests run without the data folder.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks" / "peers"))
sys.path.insert(0, str(ROOT / "benchmarks"))

import feynman as F  # noqa: E402
import srbench as S  # noqa: E402

HEADER = ("Filename,Number,Output,Formula,# variables,"
          + ",".join(f"v{i}_name,v{i}_low,v{i}_high" for i in range(1, 11)))
ROWS = (
    "I.6.2a,1,f,exp(-theta**2/2)/sqrt(2*pi),1,theta,1,3",
    "I.12.2,10,F,q1*q2*r/(4*pi*epsilon*r**3),4,q1,1,5,q2,1,5,epsilon,1,5,r,1,5",
    "I.15.3x,17,x1,(x-u*t)/sqrt(1-u**2/c**2),4,x,5,10,u,1,2,c,3,20,t,1,2",
    "II.8.31,59,E_den,epsilon*Ef**2/2,2,epsilon,1,5,Ef,1,5",
)


def _write_table(folder: Path, rows=ROWS) -> Path:
    width = HEADER.count(",") + 1
    lines = [HEADER] + [r + "," * (width - 1 - r.count(",")) for r in rows]
    (folder / F.FILE_NAME).write_text("\n".join(lines) + "\n")
    return folder


@pytest.fixture
def table(tmp_path, monkeypatch):
    monkeypatch.setenv(F.DATA_ENV, str(_write_table(tmp_path)))
    return tmp_path


def test_feynman_problems_follow_the_srbench_protocol(table):
    problems = F.feynman_problems(0)
    assert [p.name for p in problems] == ["feynman/I.6.2a", "feynman/I.12.2",
                                          "feynman/I.15.3x", "feynman/II.8.31"]
    for p, eq in zip(problems, F.equations(), strict=True):
        assert p.X_train.shape == (7500, len(eq["variables"]))
        assert p.X_test.shape == (2500, len(eq["variables"]))
        lows, highs = np.array(eq["ranges"]).T
        X = np.vstack([p.X_train, p.X_test])
        assert np.all(X >= lows) and np.all(X <= highs)
        # the truth reproduces the targets, train and test
        fn = F.sympy.lambdify([F.symbols(p.variables)[v] for v in p.variables],
                              F.truth_expression(eq["formula"], p.variables), "numpy")
        np.testing.assert_allclose(fn(*p.X_test.T), p.y_test, rtol=1e-12)
        # variables drawn from ranges above 0 are positive symbols, from 0 up nonnegative
        assert set(p.meta["positive"]) == {v for v, low in zip(p.variables, lows, strict=True)
                                           if low > 0}
        assert set(p.meta["nonnegative"]) | set(p.meta["positive"]) == set(p.variables)
        assert set(p.meta["units"]) == {*p.variables, "y"}


def test_the_same_seed_gives_the_same_rows_and_another_seed_others(table):
    a, b, c = (F.feynman_problems(s, ["feynman/I.12.2"])[0] for s in (0, 0, 1))
    np.testing.assert_array_equal(a.X_train, b.X_train)
    assert not np.allclose(a.X_train, c.X_train)


def test_target_noise_is_srbenchs_on_the_training_targets_only(table):
    p = F.feynman_problems(0, ["feynman/II.8.31"])[0]
    noisy = F.with_noise(p, 0.1, seed=0)
    assert noisy.name == "feynman/II.8.31/noise=0.1"
    np.testing.assert_array_equal(noisy.y_test, p.y_test)
    np.testing.assert_array_equal(noisy.X_train, p.X_train)
    sigma = 0.1 * np.sqrt(np.mean(p.y_train ** 2))
    assert noisy.meta["noise_sigma"] == pytest.approx(sigma)
    assert np.std(noisy.y_train - p.y_train) == pytest.approx(sigma, rel=0.05)
    clean = F.with_noise(p, 0.0, seed=0)
    assert clean.name.endswith("/noise=0")
    np.testing.assert_array_equal(clean.y_train, p.y_train)


def test_a_formula_is_parsed_never_evaluated(tmp_path, monkeypatch):
    rows = ("I.1,1,f,__import__('os').getcwd(),1,x,1,2",)
    monkeypatch.setenv(F.DATA_ENV, str(_write_table(tmp_path, rows)))
    with pytest.raises(ValueError, match="Feynman formula I.1"):
        F.feynman_problems(0)


def test_a_bad_range_names_its_line(tmp_path, monkeypatch):
    monkeypatch.setenv(F.DATA_ENV, str(_write_table(tmp_path, ("I.1,1,f,x,1,x,one,2",))))
    with pytest.raises(ValueError, match="line 2"):
        F.equations()


def test_a_missing_table_names_the_variable_to_set(tmp_path, monkeypatch):
    monkeypatch.setenv(F.DATA_ENV, str(tmp_path / "nowhere"))
    with pytest.raises(FileNotFoundError, match=F.DATA_ENV):
        F.equations()


def test_the_sample_spreads_over_the_table(table):
    names = [p.name for p in S.base_problems(0, ["feynman"], sample=2)]
    assert names == ["feynman/I.6.2a", "feynman/II.8.31"]


def test_the_table_has_srbenchs_rates_per_data_noise_and_peer():
    rows = []
    for i, (noise, exact) in enumerate([("0", True), ("0", False), ("0.01", True),
                                        ("0.01", True)]):
        rows.append({"problem": f"feynman/I.{i}/noise={noise}", "family": "feynman",
                     "peer": "a", "status": "ok", "exact": exact, "exact_real": exact,
                     "accuracy": True, "r2": 0.9999, "size": 7 + i,
                     "time_to_solution": 1.0 + i if exact else np.nan, "wall_s": 2.0})
    out = S.table(pd.DataFrame(rows)).set_index("noise")
    assert out.loc["0", "solution rate"] == "50.0 % (1/2)"
    assert out.loc["0.01", "solution rate"] == "100.0 % (2/2)"
    assert out.loc["0.01", "median time to solution s"] == "3.5"
    assert out.loc["0", "median size"] == "8"


def test_a_small_run_writes_the_table_and_resumes(table, tmp_path, capsys):
    out = tmp_path / "out"
    argv = ["--family", "feynman", "--sample", "1", "--noise", "0", "--peer",
            "symid-srbench", "--budget", "2", "--out", str(out)]
    assert S.main(argv) == 0
    frame = pd.read_csv(out / "srbench.csv")
    assert frame["problem"].tolist() == ["feynman/I.6.2a/noise=0"]
    assert frame["status"].iloc[0] in ("ok", "overrun")   # overrun: timing, not tested
    assert "| Feynman | 0 | symid-srbench | 1 |" in (out / "srbench.md").read_text()
    capsys.readouterr()
    assert S.main(argv) == 0                     # everything is in the store: no run
    assert "resuming: 1 of 1 runs" in capsys.readouterr().out
