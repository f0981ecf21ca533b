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


def test_the_quickstart_notebook_trains_the_recommended_configuration():
    import ast
    import inspect

    import yaml

    from sb3_swarm import LIA_MADDPG

    path = next(p for p in NOTEBOOKS if p.name == "01_quickstart.ipynb")
    source = next("".join(cell["source"]) for cell in json.loads(path.read_text())["cells"]
                  if "HYPERPARAMS = dict(" in "".join(cell["source"]))
    call = next(node.value for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Assign)
                and getattr(node.targets[0], "id", None) == "HYPERPARAMS")
    given = {k.arg: ast.literal_eval(k.value) if not isinstance(k.value, ast.Call)
             else {kk.arg: ast.literal_eval(kk.value) for kk in k.value.keywords}
             for k in call.keywords}
    entry = yaml.safe_load((path.parents[1] / "zoo_configs" / "lia_maddpg.yml").read_text())["N30-M5"]
    expected = {k: v for k, v in entry.items() if k not in ("policy", "n_timesteps", "n_envs",
                                                            "env_kwargs")}
    expected["policy_kwargs"] = eval(expected["policy_kwargs"])  # the yaml's "dict(...)" string
    defaults = inspect.signature(LIA_MADDPG).parameters
    assert {k: given.get(k, defaults[k].default) for k in expected} == expected
