"""The package's structure: who may import whom, the experiment layer's weight, sizes."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "sb3_swarm"
ALGORITHM_PACKAGES = ("lia_maddpg", "mappo", "qmix", "linda_qmix", "maac")
ALLOWED = {("linda_qmix", "qmix")}  # LINDA_QMIX extends QMIX


def imported_modules(path: Path) -> set[str]:
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            names.add(node.module)
        elif isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
    return names


@pytest.mark.parametrize("package", ALGORITHM_PACKAGES)
def test_no_algorithm_package_imports_another(package):
    for path in (PACKAGE / package).glob("*.py"):
        for module in imported_modules(path):
            parts = module.split(".")
            if parts[0] == "sb3_swarm" and len(parts) > 1 and parts[1] in ALGORITHM_PACKAGES:
                assert parts[1] == package or (package, parts[1]) in ALLOWED, f"{path} imports {module}"


def test_experiment_layer_loads_neither_rl_zoo3_nor_optuna():
    code = ("import sys, sb3_swarm.experiments.report, sb3_swarm.experiments.sweep\n"
            "sb3_swarm.experiments.sweep.load_spec('sweeps/session.yml')\n"
            "print(sorted(m for m in ('rl_zoo3', 'optuna') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], cwd=PACKAGE.parent, capture_output=True,
                         text=True, check=True).stdout
    assert out.strip() == "[]"


def test_atomic_replacement_lives_in_one_module():
    owners = {str(path.relative_to(PACKAGE)) for path in PACKAGE.rglob("*.py")
              if "os.replace(" in path.read_text()}
    assert owners == {"storage/files.py"}


def test_modules_and_functions_stay_readable():
    for path in PACKAGE.rglob("*.py"):
        source = path.read_text()
        assert source.count("\n") <= 500, f"{path}: over 500 lines"
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                assert length <= 100, f"{path}:{node.lineno} {node.name}: {length} lines"


def test_every_error_derives_from_the_one_base():
    from sb3_swarm.errors import SwarmError

    for path in PACKAGE.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ClassDef) and node.name.endswith(("Error", "Failed", "Unfinished")):
                module = ".".join(("sb3_swarm", *path.relative_to(PACKAGE).with_suffix("").parts))
                cls = getattr(__import__(module, fromlist=[node.name]), node.name)
                assert issubclass(cls, SwarmError), f"{module}.{node.name}"


#: What each lower layer may import of the package (besides itself): the shared layer holds only
#: what the algorithms share, the storage layer only reads and writes files.
LOWER_LAYERS = {"common": {"envs", "errors", "storage", "lia"},
                "storage": {"envs", "errors"},
                "lia": set(),
                "envs": {"errors"}}


@pytest.mark.parametrize("layer", sorted(LOWER_LAYERS))
def test_lower_layers_import_no_higher_one(layer):
    for path in (PACKAGE / layer).glob("*.py"):
        for module in imported_modules(path):
            parts = module.split(".")
            if parts[0] == "sb3_swarm" and len(parts) > 1 and parts[1] != layer:
                assert parts[1] in LOWER_LAYERS[layer], f"{path} imports {module}"
