"""The runner-calibration study: a grid of settings shipped as a spec file."""


def test_a_grid_study_ships_as_a_spec_file_in_the_wheel():
    """The runner calibration is a TOML spec beside its module, declared as package data."""
    import tomllib
    from pathlib import Path

    from symid.experiments import get_experiment
    from symid.studies.calibration import runner_calibration

    spec = Path(__file__).resolve().parents[2] / "pyproject.toml"
    data = tomllib.loads(spec.read_text())["tool"]["setuptools"]["package-data"]
    assert "*/*.toml" in data["symid.studies"]
    exp = get_experiment("runner-calibration")
    assert exp == runner_calibration() and exp.methods[0].estimator == "busy"
    assert exp.smoke_profile().runs == 4
