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

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("*.ipynb"))
FIGURE_CALL = re.compile(r"\b(show|Image)\(")


def test_the_three_notebooks_exist():
    assert {p.stem for p in NOTEBOOKS} >= {
        "pareto_comparison",
        "parameter_study",
        "reproduce_paper",
        "unseen_scenes",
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


PUBLIC_ONLY = ("detours", "pareto_comparison", "parameter_study", "reproduce_paper")
AUVOPT_IMPORT = re.compile(r"^\s*(?:from\s+(auvopt[\w.]*)\s+import|import\s+(auvopt[\w.]*))", re.M)


@pytest.mark.parametrize("stem", PUBLIC_ONLY)
def test_notebook_imports_only_public_names(stem):
    """The notebooks are written against the public API: ``import auvopt`` / ``from auvopt import
    ...`` and the ``auvopt.viz`` module, never an internal module."""
    nb = nbformat.read(NOTEBOOKS[[p.stem for p in NOTEBOOKS].index(stem)], as_version=4)
    modules = {
        m.group(1) or m.group(2)
        for cell in nb.cells
        if cell.cell_type == "code"
        for m in AUVOPT_IMPORT.finditer(cell.source)
    }
    assert "auvopt" in modules
    assert modules <= {"auvopt", "auvopt.viz"}, sorted(modules - {"auvopt", "auvopt.viz"})
    import auvopt

    names = set()
    for cell in nb.cells:
        if cell.cell_type == "code":
            for line in re.findall(r"^from auvopt import (.+)$", cell.source, re.M):
                names |= {n.strip() for n in line.split(",")}
            names |= set(re.findall(r"\bauvopt\.(\w+)", cell.source)) - {"viz"}
    assert names and names <= set(auvopt.__all__), sorted(names - set(auvopt.__all__))
