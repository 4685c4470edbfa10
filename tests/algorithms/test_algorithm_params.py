"""Every swarm default once: the parameter dataclasses own the defaults (issue 29)."""

from __future__ import annotations

import ast
import dataclasses
import inspect
import re
from pathlib import Path

import numpy as np
import pytest
from pymoo.optimize import minimize
from pymoo.problems import get_problem

from auvopt.algorithms import MOPSO, PSO, SPSO2011, ImprovedSPSO, MOPSOParams, SPSO2011Params
from auvopt.algorithms.base import DEFAULT_POP_SIZE, describe_params
from auvopt.algorithms.common import deb_better as common_deb_better
from auvopt.algorithms.common import deb_rank as common_deb_rank
from auvopt.experiments.registry import algorithm_keywords
from auvopt.planning import feasibility

ALGORITHMS = [PSO, SPSO2011, ImprovedSPSO, MOPSO]
REGISTERED = {PSO: "pso", SPSO2011: "spso2011", ImprovedSPSO: "improved-spso", MOPSO: "mopso"}


def _defaults(params_class):
    """The dataclass's own defaults, read from its fields (not from a constructor)."""
    return {f.name: f.default for f in dataclasses.fields(params_class) if f.init}


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_bare_constructor_records_the_dataclass_defaults(cls):
    recorded = cls().parameters
    for name, default in _defaults(cls.params_class).items():
        expected = dataclasses.asdict(default) if dataclasses.is_dataclass(default) else default
        assert recorded[name] == expected, name
    # every recorded value is a field of the dataclass (nothing from a second list of defaults)
    assert set(recorded) == {f.name for f in dataclasses.fields(cls.params_class)}


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_keyword_reaches_the_dataclass(cls):
    field = next(f for f in dataclasses.fields(cls.params_class) if f.name == "pop_size")
    algorithm = cls(pop_size=field.default + 3)
    assert algorithm.params.pop_size == algorithm.pop_size == field.default + 3


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_unknown_keyword_is_a_type_error_naming_it(cls):
    with pytest.raises(TypeError, match="pop_sizee"):
        cls(pop_sizee=20)
    with pytest.raises(TypeError, match="positional"):
        cls(20)


@pytest.mark.parametrize("cls", ALGORITHMS)
def test_signature_and_docstring_come_from_the_dataclass(cls):
    fields = [f for f in dataclasses.fields(cls.params_class) if f.init]
    sig = inspect.signature(cls).parameters
    for f in fields:
        assert sig[f.name].default == f.default
        lines = cls.__doc__.splitlines()
        line = lines[lines.index(f.name) + 1]
        assert line.endswith(f"(default {f.metadata['shown'] or repr(f.default)}).")
        assert f.metadata["doc"] in line
    assert "sampling" in sig and "sampling" in algorithm_keywords(REGISTERED[cls])
    assert describe_params(cls.params_class) in cls.__doc__


def test_default_swarm_size_is_the_named_constant():
    for cls in (PSO, SPSO2011, ImprovedSPSO):
        assert cls().pop_size == DEFAULT_POP_SIZE


def test_sampling_and_pymoo_keywords_pass_through():
    X = np.random.default_rng(0).random((5, 13))
    a = ImprovedSPSO(pop_size=5, sampling=X, seed=7, verbose=False)
    assert a.sampling is X and a.seed == 7


def test_preset_and_spec_provenance_unchanged():
    assert ImprovedSPSO().parameters["preset"] == "auv"
    assert ImprovedSPSO.preset("general").parameters["preset"] == "general"
    assert ImprovedSPSO.spec_defaults().parameters["preset"] == "spec"
    assert ImprovedSPSO(k_max=5).parameters["preset"] == "custom"
    assert ImprovedSPSO(k_max=5).params.k_max == 5


def test_bare_improved_spso_takes_the_general_preset_off_the_auv_problem():
    problem = get_problem("g1")
    bare = minimize(problem, ImprovedSPSO(), ("n_evals", 1500), seed=2)
    named = minimize(problem, ImprovedSPSO.preset("general"), ("n_evals", 1500), seed=2)
    np.testing.assert_array_equal(bare.X, named.X)


def test_deb_rule_is_one_function():
    assert common_deb_better is feasibility.deb_better
    assert common_deb_rank is feasibility.deb_rank
    # hand-worked: feasible beats infeasible; infeasible by violation; feasible by objective
    F_a, CV_a = np.array([5.0, 1.0, 3.0, 2.0]), np.array([0.0, 0.5, 0.2, 0.0])
    F_b, CV_b = np.array([1.0, 0.0, 9.0, 4.0]), np.array([0.1, 0.0, 0.3, 0.0])
    assert feasibility.deb_better(F_a, CV_a, F_b, CV_b).tolist() == [True, False, True, True]
    rank = feasibility.deb_rank(np.r_[F_a, F_b], np.r_[CV_a, CV_b])
    # feasible first by F (b1 0, a3 2, b3 4, a0 5), then infeasible by CV (b0, a2, b2, a1)
    assert rank.tolist() == [3, 7, 5, 1, 4, 0, 6, 2]


def _table_defaults(page):
    """``{name: default text}`` of the rows ``| `name`[, `name2`...] | default | ...`` of a guide
    page's parameter tables (several names share a row as a comma-separated list)."""
    rows = {}
    text = (Path(__file__).resolve().parents[2] / "docs" / "guide" / page).read_text("utf-8")
    for line in text.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) < 3 or not re.fullmatch(r"`\w+`(, `\w+`)*", cells[0]):
            continue
        names = re.findall(r"`(\w+)`", cells[0])
        values = [v.strip() for v in cells[1].split(",")] if len(names) > 1 else [cells[1]]
        rows.update(zip(names, values, strict=True))
    return rows


def _same(text, field):
    text = text.replace("−", "-").strip("`")
    if field.metadata.get("shown"):
        return text == field.metadata["shown"].strip('"') or text == field.metadata["shown"]
    try:
        value = ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return False
    return value == field.default


@pytest.mark.parametrize(
    ("page", "params_class"),
    [("multi-objective.md", MOPSOParams), ("constraints.md", SPSO2011Params)],
)
def test_guide_tables_agree_with_the_dataclass(page, params_class):
    rows = _table_defaults(page)
    checked = 0
    for f in dataclasses.fields(params_class):
        if f.init and f.name in rows:
            assert _same(rows[f.name], f), (page, f.name, rows[f.name], f.default)
            checked += 1
    assert checked >= 4
