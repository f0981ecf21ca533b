"""benchmarks/torchrl_peer.py: TorchRL's MAPPO trains on the env and the evaluation scores it."""

import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("torchrl")

from sb3_swarm.envs import make_config  # noqa: E402
from sb3_swarm.evaluation import evaluate_methods  # noqa: E402

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "torchrl_peer.py"


@pytest.fixture(scope="module")
def peer():
    spec = importlib.util.spec_from_file_location("torchrl_peer", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    yield module
    del sys.modules[spec.name]


@pytest.mark.parametrize("critic", ["mappo", "ippo"])
def test_a_tiny_training_gives_a_policy_the_evaluation_scores(peer, critic, tmp_path):
    config = peer.PeerConfig(frames_per_batch=8, minibatch_frames=4, epochs=1, hidden=16, critic=critic)
    policy, record = peer.train(96, seed=0, preset="N6-M2", config=config, log=None)
    assert record["timesteps"] == 96  # two batches of 8 swarm steps of 6 robots
    path = tmp_path / "peer.pt"
    peer.save(str(path), policy, record)
    loaded, saved_record = peer.load(str(path))
    assert saved_record["timesteps"] == 96
    _, summary = evaluate_methods([("peer", loaded)], make_config(preset="N6-M2"), n_scenarios=2)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    assert set(natu) == {"peer", "greedy"} and math.isfinite(natu["peer"])
    world_obs = np.zeros((6, policy.obs_size), dtype=np.float32)
    with pytest.raises(ValueError, match="observations of"):
        loaded.act(None, world_obs[:, :-1])
