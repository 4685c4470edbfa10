"""The study pages' tables are the code's rendering of their committed results (issue 27,
item 6): no pasted table can drift from the saved run."""

import importlib.util
import json
from pathlib import Path

import pytest

from auvopt.benchmarks.convergence import PAGE_BLOCK, format_tables, load_result
from auvopt.benchmarks.pages import read_block, replace_block
from auvopt.errors import InputError

STUDIES = Path(__file__).resolve().parents[2] / "docs" / "studies"


def _study_script():
    spec = importlib.util.spec_from_file_location(
        "improved_spso_study", STUDIES / "improved_spso_study.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_convergence_page_tables_are_rendered_from_convergence_json():
    result = load_result(STUDIES / "convergence.json")
    assert read_block(STUDIES / "convergence.md", PAGE_BLOCK) == format_tables(result)
    # the saved run is the study the page describes: 4 scenes, seeds 9000-9011, 10,000 evals
    assert list(result["scenarios"]) == ["space1", "space2", "narrow", "forest"]
    assert result["seeds"] == list(range(9000, 9012)) and result["n_evals"] == 10_000
    for sc in result["scenarios"].values():
        for runs in sc["runs"].values():
            assert len(runs["first_feasible"]) == 12 and len(runs["curves"]) == 12


def test_improved_spso_confirmation_table_is_rendered_from_its_json():
    study = _study_script()
    saved = json.loads((STUDIES / "improved_spso_confirmation.json").read_text("utf-8"))
    page = STUDIES / "improved_spso_defaults.md"
    assert read_block(page, study.PAGE_BLOCK) == study.confirmation_table(saved)
    assert saved["scenarios"] == study.CONFIRM_SCENARIOS
    assert read_block(page, "parameters") == study.parameter_table()  # the code's values


def test_confirmation_table_hand_worked():
    study = _study_script()
    saved = {"scenarios": {"a": 4, "b": 2}, "settings": [
        {"label": "x", "feasible": {"a": 1, "b": 2}},
        {"label": "y", "chosen": True, "feasible": {"a": 3, "b": 0}},
    ]}  # fmt: skip
    assert study.confirmation_table(saved) == (
        "| setting | a (4 seeds) | b (2) |\n|---|---|---|\n"
        "| x | 1 (25%) | 2 |\n| **y** | **3 (75%)** | **0** |"
    )


def test_replace_block_keeps_the_rest_of_the_page(tmp_path):
    page = tmp_path / "p.md"
    page.write_text("# t\n\nprose\n<!-- b:start -->\nold\n<!-- b:end -->\nmore prose\n")
    replace_block(page, "b", "| new |")
    assert (
        page.read_text() == "# t\n\nprose\n<!-- b:start -->\n| new |\n<!-- b:end -->\nmore prose\n"
    )
    assert read_block(page, "b") == "| new |"
    with pytest.raises(InputError, match="p.md"):
        replace_block(page, "missing", "x")
