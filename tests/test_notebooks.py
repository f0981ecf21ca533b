"""The committed notebooks carry their outputs (``python notebooks/execute.py`` stores them)."""

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_code_cell_was_run_and_kept_its_output(path):
    cells = [cell for cell in json.loads(path.read_text())["cells"] if cell["cell_type"] == "code"]
    counts = [cell["execution_count"] for cell in cells]
    assert None not in counts and counts == sorted(counts), f"{path.name}: not run top to bottom"
    assert not [o for cell in cells for o in cell["outputs"] if o["output_type"] == "error"]
    assert any(cell["outputs"] for cell in cells)


@pytest.mark.parametrize("name", ["01_quickstart.ipynb", "02_scalability.ipynb"])
def test_the_first_notebooks_show_figures(name):
    path = next(p for p in NOTEBOOKS if p.name == name)
    outputs = [o for cell in json.loads(path.read_text())["cells"] for o in cell.get("outputs", [])]
    assert any("image/png" in o.get("data", {}) for o in outputs), f"{name}: no figure stored"
