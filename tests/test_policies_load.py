"""Every zip under policies/ loads with this version and acts at another scale."""

from pathlib import Path

import pytest

from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import evaluate_methods

ZIPS = sorted(str(path) for path in (Path(__file__).parent.parent / "policies").rglob("*.zip"))


def test_there_are_shipped_policies():
    assert any(Path(path).parent.name == "policies" for path in ZIPS)


@pytest.mark.parametrize("path", ZIPS, ids=[Path(p).name for p in ZIPS])
def test_policy_loads_and_runs(path):
    _, summary = evaluate_methods([path], make_config(preset="N30-M5"), n_scenarios=1)
    row = next(row for row in summary if row["method"] == path)
    assert row["scenarios"] == 1 and row["natu_mean"] > -2
