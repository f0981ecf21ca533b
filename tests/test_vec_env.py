import numpy as np
import pytest
from sb3_contrib import MaskablePPO
from stable_baselines3 import DDPG, DQN, PPO

from sb3_swarm.envs import make_swarm_vec_env


def test_layout_seeding_and_truncation():
    venv = make_swarm_vec_env(n_robots=4, n_tasks=2, n_swarms=2, seed=3, max_cycles=5)
    assert venv.num_envs == 8 and venv.n_robots == 4
    obs = venv.reset()
    again = make_swarm_vec_env(n_robots=4, n_tasks=2, n_swarms=2, seed=3, max_cycles=5).reset()
    assert np.array_equal(obs, again)
    assert not np.array_equal(obs[:4], obs[4:]), "swarm copies must get independent scenarios"
    other = make_swarm_vec_env(n_robots=4, n_tasks=2, n_swarms=2, seed=4, max_cycles=5).reset()
    assert not np.array_equal(obs[:4], other[4:]), "seed 3 copy 1 must differ from seed 4 copy 0"
    for _ in range(5):
        obs, rewards, dones, infos = venv.step(np.full((8, 2), [1.0, -1.0], np.float32))
    done_free = [i for i in range(8) if dones[i]]
    assert done_free
    for i in done_free:
        assert "terminal_observation" in infos[i]
        assert isinstance(infos[i]["TimeLimit.truncated"], bool)
    assert any(infos[i]["TimeLimit.truncated"] for i in done_free)
    assert "episode" in infos[0]


def test_action_masks_and_attrs():
    venv = make_swarm_vec_env(n_robots=3, n_tasks=2, max_tasks=4, action_type="discrete")
    masks = venv.env_method("action_masks")
    assert np.stack(masks).shape == (3, 4) and np.stack(masks)[:, 2:].sum() == 0
    assert venv.get_attr("config")[0].max_tasks == 4
    assert venv.get_attr("render_mode") == [None] * 3


def test_full_infos():
    venv = make_swarm_vec_env(n_robots=3, n_tasks=2, infos="full", seed=0)
    venv.reset()
    _, _, _, infos = venv.step(np.zeros((3, 2), np.float32))
    assert {"reward_travel", "reward_congestion", "reward_task"} <= set(infos[0])
    with pytest.raises(ValueError, match="infos"):
        make_swarm_vec_env(n_robots=3, n_tasks=2, infos="everything")


@pytest.mark.parametrize("algo,action_type,kwargs", [
    (DQN, "discrete", {"learning_starts": 50}),
    (PPO, "discrete", {"n_steps": 16, "batch_size": 32}),
    (MaskablePPO, "discrete", {"n_steps": 16, "batch_size": 32}),
    (DDPG, "continuous", {"learning_starts": 50}),
])
def test_sb3_algorithms_train(algo, action_type, kwargs):
    venv = make_swarm_vec_env(n_robots=4, n_tasks=2, n_swarms=2, action_type=action_type,
                              max_cycles=20)
    model = algo("MlpPolicy", venv, seed=0, **kwargs).learn(300)
    assert model.num_timesteps >= 300
