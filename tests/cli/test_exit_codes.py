"""One exit-code contract for every command (``auvopt.cli`` module docstring): 2 for bad
input with one line naming the file, key and value; 1 for a missing package or an internal
error, one line (the traceback only behind ``--debug``); 3 for no valid result."""

import json
import sys
import tomllib
from pathlib import Path

import pytest

import auvopt.experiments.runner
from auvopt.cli import EXIT_BAD_INPUT, EXIT_ERROR, main
from auvopt.errors import InputError
from auvopt.planning.scenario import ScenarioError

ROOT = Path(__file__).resolve().parents[2]


def _plan_json(tmp_path, **change) -> Path:
    data = {"scenario_toml": "name = 'x'\n", "waypoints": [[0, 0, 0], [1, 1, 1]], **change}
    p = tmp_path / "plan.json"
    p.write_text(json.dumps(data))
    return p


@pytest.mark.parametrize("value", [5, ["a = 1"], {"name": "x"}, None])
def test_track_scenario_toml_not_a_string_is_bad_input(tmp_path, capsys, value):
    p = _plan_json(tmp_path, scenario_toml=value)
    assert main(["track", str(p), "--no-figures"]) == EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert str(p) in err[0] and "scenario_toml" in err[0] and json.dumps(value) in err[0]


def test_internal_value_error_is_exit_1_with_one_line(monkeypatch, capsys):
    """A ValueError that is not an InputError is a defect of auvopt: exit 1, not 'bad input'."""

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together with shapes (3,) (4,)")

    monkeypatch.setattr(auvopt.experiments.runner, "plan", broken)
    assert main(["plan", "space1", "--no-figures", "--out", "unused"]) == EXIT_ERROR
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    assert err[0].startswith("auvopt: internal error: ValueError: operands could not")
    assert "--debug" in err[0] and "Traceback" not in err[0]
    # --debug (anywhere on the line) shows the traceback, then the same line
    assert main(["plan", "space1", "--debug", "--no-figures", "--out", "unused"]) == EXIT_ERROR
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err and "in broken" in err
    assert err.strip().splitlines()[-1].startswith("auvopt: internal error: ValueError")


def test_input_errors_are_one_class():
    """Every validation error class is an InputError (exit 2); a plain ValueError is not."""
    from auvopt.cli import BadInputError
    from auvopt.experiments.registry import UnknownAlgorithmError
    from auvopt.experiments.robustness import RobustnessError
    from auvopt.planning.current import CurrentError
    from auvopt.sim.settings import SettingsError
    from auvopt.vehicle.params import ParameterError

    for cls in (ScenarioError, CurrentError, SettingsError, ParameterError, RobustnessError,
                UnknownAlgorithmError, BadInputError):  # fmt: skip
        assert issubclass(cls, InputError) and issubclass(cls, ValueError), cls
    assert not issubclass(ValueError, InputError)


def test_bad_algorithm_parameter_value_is_bad_input(tmp_path, capsys):
    """A keyword the constructor rejects (its own ValueError) is still the user's input."""
    code = main(["plan", "space1", "--algorithm", "improved-spso", "--param", "w_max=-3",
                 "--no-figures", "--out", str(tmp_path)])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_BAD_INPUT and len(err) == 1, err
    assert "w_max" in err[0] and "-3" in err[0]


def test_ompl_missing_is_one_line(monkeypatch, capsys, tmp_path):
    for name in [m for m in sys.modules if m == "ompl" or m.startswith("ompl.")]:
        monkeypatch.setitem(sys.modules, name, None)  # 'import ompl' now fails
    monkeypatch.setitem(sys.modules, "ompl", None)
    code = main(["plan", "space1", "--algorithm", "ompl-rrtconnect", "--no-figures",
                 "--out", str(tmp_path / "o")])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == EXIT_ERROR and len(err) == 1, err
    assert "'ompl'" in err[0] and "pip install ompl" in err[0]
    assert not (tmp_path / "o").exists()


def test_dask_is_a_default_dependency():
    """``auvopt robust`` and ``study`` need dask: the README's plain install brings it."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    assert any(d.replace(" ", "").startswith("dask[distributed]") for d in project["dependencies"])
