"""What a newcomer copies from the README: the recommended configuration, the ladder's order."""

import ast
import inspect
import re
from pathlib import Path

import yaml

from sb3_swarm import LIA_MADDPG
from sb3_swarm.heuristics import LADDER

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
NOT_KEYWORDS = ("policy", "n_timesteps", "n_envs", "env_kwargs")  # yaml keys given elsewhere


def _value(node: ast.AST):
    if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "dict":
        return {k.arg: _value(k.value) for k in node.keywords}
    return ast.literal_eval(node)


def lia_maddpg_keywords(source: str) -> dict:
    """The literal keywords of the ``LIA_MADDPG(...)`` call in ``source``."""
    call = next(node for node in ast.walk(ast.parse(source)) if isinstance(node, ast.Call)
                and getattr(node.func, "id", None) == "LIA_MADDPG")
    return {k.arg: _value(k.value) for k in call.keywords if k.arg != "seed"}


def test_the_snippet_trains_the_recommended_configuration_on_one_thread():
    snippet = next(block for block in re.findall(r"```python\n(.*?)```", README, re.S)
                   if "LIA_MADDPG(" in block)
    entry = yaml.safe_load((ROOT / "zoo_configs" / "lia_maddpg.yml").read_text())["N30-M5"]
    expected = {k: v for k, v in entry.items() if k not in NOT_KEYWORDS}
    expected["policy_kwargs"] = eval(expected["policy_kwargs"])  # the yaml's "dict(...)" string
    given = lia_maddpg_keywords(snippet)
    defaults = inspect.signature(LIA_MADDPG).parameters
    assert {k: given.get(k, defaults[k].default) for k in expected} == expected  # as trained
    assert set(given) <= set(expected)
    assert "torch.set_num_threads(1)" in snippet and 'preset="N30-M5"' in snippet
    for key, value in entry["env_kwargs"].items():
        assert re.search(rf"{key}=['\"]?{value}['\"]?[,)]", snippet), key


def test_the_results_table_shows_the_ladder_in_order():
    table = README[README.index("## Results"):README.index("## Decisions")]
    rows = [line.split("|")[1].strip() for line in table.splitlines() if line.startswith("| ")]
    heuristics = [row.split(" ")[0] for row in rows if row.split(" ")[0] in LADDER]
    assert heuristics == list(LADDER)
    assert "judged against local_auction first" in table.replace("`", "")
