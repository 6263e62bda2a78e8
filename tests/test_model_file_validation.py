"""A model file is validated, not trusted: each bad value is refused with a message
naming its key (``symid.load``); a couple of cases also through ``symid show``."""

import copy
import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import symid
from symid.cli import main
from symid.data import Dataset
from symid.dynamics import NARXModel, StateSpaceModel
from symid.expr import LinearModel


@pytest.fixture(scope="module")
def docs(tmp_path_factory):
    """The JSON of a LinearModel, a StateSpaceModel and a NARXModel, as saved."""
    folder = tmp_path_factory.mktemp("docs")
    LinearModel(0.5, [2.0, -1.0], ["a", "sin(b)"], ["a", "b"], target="y").save(
        folder / "lin.json")
    frame = pd.DataFrame({"x": 0.9 ** np.arange(20.0), "u": np.cos(np.arange(20.0))})
    data = Dataset(frame, states=["x"], inputs=["u"], Ts=0.1)
    StateSpaceModel(_linear(), target="delta").fit(data).save(folder / "ss.json")
    narx = Dataset(frame, outputs=["x"], inputs=["u"], Ts=0.1)
    NARXModel(ny=2, nu=1, regressor=_linear()).fit(narx).save(folder / "narx.json")
    return {k: json.loads((folder / f"{k}.json").read_text()) for k in ("lin", "ss", "narx")}


def _linear():
    """A symid learner with a tiny search (so the saved model is symbolic)."""
    return symid.SNGPRegressor(population_size=20, n_epochs=1, epoch_length=10, random_state=0,
                               n_features=2)


def _load(tmp_path, doc, text=None):
    path = tmp_path / "model.json"
    path.write_text(text if text is not None else json.dumps(doc))
    return symid.load(path)


def _edit(doc, edit):
    doc = copy.deepcopy(doc)
    edit(doc)
    return doc


def test_the_saved_files_load(docs, tmp_path):
    assert isinstance(_load(tmp_path, docs["lin"]), LinearModel)
    assert isinstance(_load(tmp_path, docs["ss"]), StateSpaceModel)
    assert isinstance(_load(tmp_path, docs["narx"]), NARXModel)


# ----------------------------------------------------------- non-finite numbers
@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e309", "-1e400"])
@pytest.mark.parametrize(("kind", "key", "path"), [
    ("lin", "intercept", ["intercept"]),
    ("lin", r"coefficients\[1\]", ["coefficients", 1]),
    ("ss", r"models\.x\.model\.intercept", ["models", "x", "model", "intercept"]),
    ("ss", r"meta\.Ts_", ["meta", "Ts_"]),
])
def test_non_finite_numbers_are_refused(docs, tmp_path, literal, kind, key, path):
    doc = copy.deepcopy(docs[kind])
    inner = doc
    for step in path[:-1]:
        inner = inner[step]
    inner[path[-1]] = 0.123456789
    text = json.dumps(doc).replace("0.123456789", literal)
    with pytest.raises(ValueError, match=key + " is not a finite number"):
        _load(tmp_path, None, text)


@pytest.mark.parametrize("value", ["nan", "inf", "1.0", True, None, [1.0]])
def test_intercept_must_be_a_json_number(docs, tmp_path, value):
    with pytest.raises(ValueError, match="intercept must be a finite number"):
        _load(tmp_path, _edit(docs["lin"], lambda d: d.update(intercept=value)))


def test_coefficients_must_be_numbers(docs, tmp_path):
    with pytest.raises(ValueError, match="coefficients must be a finite number"):
        _load(tmp_path, _edit(docs["lin"], lambda d: d.update(coefficients=[1.0, "2"])))
    with pytest.raises(ValueError, match="coefficients must be a list"):
        _load(tmp_path, _edit(docs["lin"], lambda d: d.update(coefficients=3.0)))
    with pytest.raises(ValueError, match="coefficients has 1 number.*features has 2"):
        _load(tmp_path, _edit(docs["lin"], lambda d: d.update(coefficients=[3.0])))


# ----------------------------------------------------------- format_version
@pytest.mark.parametrize(("value", "message"), [
    ("1", "format_version must be an integer, got '1'"),
    (1.0, "format_version must be an integer"),
    (True, "format_version must be an integer"),
    (None, "format_version must be an integer"),
    (0, "format_version must be >= 1, got 0"),
    (-2, "format_version must be >= 1, got -2"),
    (99, "format version 99 is newer"),
])
def test_format_version_is_checked(docs, tmp_path, value, message):
    with pytest.raises(ValueError, match=message):
        _load(tmp_path, _edit(docs["lin"], lambda d: d.update(format_version=value)))


def test_format_version_is_required(docs, tmp_path):
    with pytest.raises(ValueError, match="no format_version"):
        _load(tmp_path, _edit(docs["ss"], lambda d: d.pop("format_version")))


# ----------------------------------------------------------- names and lists
@pytest.mark.parametrize("kind", ["lin", "ss"])
def test_variables_as_a_string_is_refused(docs, tmp_path, kind):
    def edit(d):
        (d if kind == "lin" else d["models"]["x"]["model"])["variables"] = "ab"

    key = "variables" if kind == "lin" else r"models\.x\.model\.variables"
    with pytest.raises(ValueError, match=key + " must be a list of strings, got 'ab'"):
        _load(tmp_path, _edit(docs[kind], edit))


@pytest.mark.parametrize(("edit", "key"), [
    (lambda d: d.update(features="a"), "features must be a list of strings"),
    (lambda d: d.update(features=["a", 2]), "features must be a list of strings"),
    (lambda d: d.update(target=["y"]), "target must be a string"),
    (lambda d: d.update(metadata="x"), "metadata must be an object"),
    (lambda d: d.pop("intercept"), "intercept is missing"),
])
def test_linear_model_fields(docs, tmp_path, edit, key):
    with pytest.raises(ValueError, match=key):
        _load(tmp_path, _edit(docs["lin"], edit))


# ----------------------------------------------------------- dynamic models
@pytest.mark.parametrize(("kind", "edit", "key"), [
    ("ss", lambda d: d["params"].update(foo=1), r"params has unknown key\(s\) \['foo'\]"),
    ("ss", lambda d: d["params"].update(regressor="x"), r"params has unknown key\(s\)"),
    ("ss", lambda d: d["params"].update(prior="x"), r"params has unknown key\(s\)"),
    ("narx", lambda d: d["params"].update(bar=1), r"params has unknown key\(s\) \['bar'\]"),
    ("ss", lambda d: d["params"].update(target="nope"), r"params\.target must be one of"),
    ("narx", lambda d: d["params"].update(target="derivative"),
     r"params\.target must be one of \['next', 'delta'\]"),
    ("ss", lambda d: d["params"].update(integrator="leapfrog"), r"params\.integrator"),
    ("ss", lambda d: d["params"].update(integrator=["rk4"]), r"params\.integrator"),
    ("ss", lambda d: d["params"].update(derivative="magic"), r"params\.derivative"),
    ("ss", lambda d: d["params"].update(substeps=0), r"params\.substeps"),
    ("ss", lambda d: d["params"].update(substeps=1.5), r"params\.substeps"),
    ("ss", lambda d: d["params"].update(filter_cutoff=-1), r"params\.filter_cutoff"),
    ("ss", lambda d: d["params"].update(states="x"), r"params\.states"),
    ("narx", lambda d: d["params"].update(ny=0), r"params\.ny must be an integer >= 1"),
    ("narx", lambda d: d["params"].update(nu=True), r"params\.nu must be an integer"),
    ("ss", lambda d: d.update(params=[1]), "params must be an object"),
    ("ss", lambda d: d["meta"].update(predict="x"), r"meta has unknown key\(s\) \['predict'\]"),
    ("ss", lambda d: d["meta"].update(states_="x"), r"meta\.states_ must be a list of names"),
    ("ss", lambda d: d["meta"].pop("inputs_"), r"meta\.inputs_ is missing"),
    ("ss", lambda d: d["meta"].update(Ts_=-0.1), r"meta\.Ts_ must be a positive number"),
    ("ss", lambda d: d["models"]["x"].update(columns=["x", "zz"]),
     r"models\.x\.columns has unknown column\(s\) \['zz'\]"),
    ("ss", lambda d: d["models"].update(q=d["models"]["x"]), r"models\.q is not a modelled"),
    ("ss", lambda d: d["models"]["x"].update(columns=["x"]),
     r"models\.x\.model\.variables has 2 name\(s\) but models\.x\.columns has 1"),
    ("ss", lambda d: d.pop("models"), "models is missing"),
])
def test_dynamic_model_fields(docs, tmp_path, kind, edit, key):
    with pytest.raises(ValueError, match=key):
        _load(tmp_path, _edit(docs[kind], edit))


def test_kind_must_be_a_known_name(docs, tmp_path):
    with pytest.raises(ValueError, match="unknown kind"):
        _load(tmp_path, _edit(docs["lin"], lambda d: d.update(kind=["LinearModel"])))


def test_binary_file_is_not_a_model(tmp_path):
    path = tmp_path / "model.json"
    path.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match="not a text"):
        symid.load(path)


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(),
                    lambda kids: st.lists(kids, max_size=3)
                    | st.dictionaries(st.text(max_size=5), kids, max_size=3), max_leaves=8),
       st.sampled_from(["intercept", "coefficients", "variables", "features", "target"]))
def test_any_value_of_a_key_loads_or_gives_a_value_error(docs, tmp_path, value, key):
    path = tmp_path / "model.json"
    path.write_text(json.dumps(_edit(docs["lin"], lambda d: d.update({key: value}))))
    try:
        model = symid.load(path)
    except ValueError:
        return
    assert np.all(np.isfinite([model.intercept, *model.coefficients]))


# ----------------------------------------------------------- through symid show
@pytest.mark.parametrize(("edit", "key"), [
    (lambda d: d["params"].update(integrator="leapfrog"), "params.integrator"),
    (lambda d: d["params"].update(foo=1), "params has unknown key(s) ['foo']"),
    (lambda d: d["models"]["x"]["model"].update(variables="xu"), "models.x.model.variables"),
])
def test_show_names_the_key(docs, tmp_path, capsys, edit, key):
    path = tmp_path / "model.json"
    path.write_text(json.dumps(_edit(docs["ss"], edit)))
    assert main(["show", str(path)]) == 2
    err = capsys.readouterr().err
    assert key in err.replace("\n", "") and "Traceback" not in err
