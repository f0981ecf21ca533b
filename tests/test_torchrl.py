"""The default env in TorchRL (and so BenchMARL): ``PettingZooWrapper(parallel_env(...))``."""

import numpy as np
import pytest
import torch
from torchrl.envs.libs.pettingzoo import PettingZooWrapper
from torchrl.envs.utils import check_env_specs

from sb3_swarm.envs import parallel_env
from sb3_swarm.envs.swarm_env import EPISODE_SUMMARY_KEYS

pytestmark = pytest.mark.filterwarnings("ignore:PettingZoo in TorchRL is tested:UserWarning")

REWARD_KEYS = ("reward_travel", "reward_congestion", "reward_task")


def wrapped(action_type: str, **fields) -> PettingZooWrapper:
    env = parallel_env(preset="N6-M2", max_tasks=3, max_cycles=4, action_type=action_type, **fields)
    return PettingZooWrapper(env, use_mask=True, categorical_actions=True)


@pytest.mark.parametrize("action_type", ["discrete", "continuous"])
def test_check_env_specs_passes(action_type):
    env = wrapped(action_type)
    check_env_specs(env, seed=0)
    info = env.observation_spec["robot", "info"]
    assert {*REWARD_KEYS, *EPISODE_SUMMARY_KEYS, "valid_tasks"} <= set(info.keys())
    # the valid-task flags are TorchRL's action mask for categorical actions only
    assert (("robot", "action_mask") in env.observation_spec.keys(True)) == (action_type == "discrete")


@pytest.mark.parametrize("action_type", ["discrete", "continuous"])
def test_rollout_across_an_episode_end(action_type):
    env = wrapped(action_type)
    rollout = env.rollout(10, break_when_any_done=False)  # two episodes of 4 steps and 2 more
    assert rollout.batch_size == torch.Size([10])
    done = rollout["next", "done"].flatten()
    assert done.tolist() == [False, False, False, True] * 2 + [False, False]
    info = rollout["next", "robot", "info"]
    assert info["swarm_episode_length"][:, 0].tolist() == [1, 2, 3, 4, 1, 2, 3, 4, 1, 2]
    assert info["swarm_episode_truncated"][done].all()
    assert rollout["next", "robot", "reward"].shape == (10, 6, 1)
    reward_terms = sum(info[key] for key in REWARD_KEYS)
    # the env's reward is the sum of its terms
    np.testing.assert_allclose(reward_terms, rollout["next", "robot", "reward"][..., 0], atol=1e-5)


def test_the_action_mask_masks_padded_task_slots():
    env = wrapped("discrete")
    rollout = env.rollout(6, break_when_any_done=False)
    mask = rollout["robot", "action_mask"]
    assert mask.shape == (6, 6, 3)
    assert mask[..., :2].all() and not mask[..., 2].any()
    assert (rollout["robot", "action"] < 2).all()  # random actions drawn from the masked spec
