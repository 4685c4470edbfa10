"""The notebooks run top to bottom in quick mode; every figure cell yields an image.

Each notebook is executed with nbclient in a fresh kernel with ``AUVOPT_QUICK=1`` and
``MPLBACKEND=Agg``, its outputs going to a temporary folder (``AUVOPT_NOTEBOOK_OUT``).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))
FIGURE_CALL = re.compile(r"\b(show|Image)\(")


def test_the_three_notebooks_exist():
    assert {p.stem for p in NOTEBOOKS} >= {
        "pareto_comparison",
        "parameter_study",
        "reproduce_paper",
    }


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_committed_clean(path):
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    assert nb.cells[0].cell_type == "markdown"
    assert sum(c.cell_type == "markdown" for c in nb.cells) >= 3
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert cell.outputs == [] and cell.execution_count is None, "outputs not cleared"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_in_quick_mode(path, tmp_path, monkeypatch):
    monkeypatch.setenv("AUVOPT_QUICK", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    monkeypatch.setenv("AUVOPT_NOTEBOOK_OUT", str(tmp_path))
    nb = nbformat.read(path, as_version=4)
    client = nbclient.NotebookClient(
        nb,
        timeout=300,
        kernel_name="python3",
        resources={"metadata": {"path": str(tmp_path)}},
    )
    client.execute()  # raises CellExecutionError on the first failing cell

    figure_cells = 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        assert not any(o.output_type == "error" for o in cell.outputs)
        if FIGURE_CALL.search(cell.source) and "def show" not in cell.source:
            figure_cells += 1
            images = [o for o in cell.outputs if "image/png" in o.get("data", {})]
            assert images, f"figure cell yielded no image:\n{cell.source[:200]}"
    assert figure_cells >= 2
