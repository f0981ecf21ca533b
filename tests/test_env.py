import numpy as np
import pytest
from pettingzoo.test import parallel_api_test, parallel_seed_test
from pettingzoo.test.state_test import test_state as state_test

from sb3_swarm.envs import SwarmTaskAllocationEnv, env, parallel_env


@pytest.mark.parametrize("action_type", ["discrete", "continuous"])
def test_parallel_api(action_type):
    par = parallel_env(n_robots=6, n_tasks=3, max_tasks=4, action_type=action_type)
    parallel_api_test(par, num_cycles=200)  # raises on any API violation
    assert par.max_cycles == 200 and par.config.max_cycles == 200  # the test's setter took
    obs, infos = par.reset(seed=1)
    assert set(obs) == set(par.possible_agents) == set(infos)
    assert all(par.observation_space(a).contains(o) for a, o in obs.items())
    parallel_seed_test(lambda: parallel_env(n_robots=6, n_tasks=3, action_type=action_type))


def test_aec_env_and_state():
    aec = env(n_robots=5, n_tasks=2)
    state_test(aec, 50)
    par = parallel_env(n_robots=5, n_tasks=2)
    par.reset(seed=0)
    assert par.state_space.contains(par.state())


def test_bit_exact_replay_of_seeded_episode():
    def episode(seed):
        e = parallel_env(n_robots=8, n_tasks=3, action_type="discrete")
        obs, _ = e.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = []
        while e.agents:
            actions = {a: int(rng.integers(3)) for a in e.agents}
            obs, rew, term, trunc, info = e.step(actions)
            out.append((np.stack(list(obs.values())), np.array(list(rew.values()))))
        return out
    a, b = episode(3), episode(3)
    assert len(a) == len(b) and all(np.array_equal(x[0], y[0]) and np.array_equal(x[1], y[1])
                                    for x, y in zip(a, b))


def test_unseeded_resets_continue_the_seeded_stream():
    e1, e2 = parallel_env(n_robots=4, n_tasks=2), parallel_env(n_robots=4, n_tasks=2)
    e1.reset(seed=5)
    e2.reset(seed=5)
    o1, _ = e1.reset()
    o2, _ = e2.reset()
    assert np.array_equal(o1["robot_0"], o2["robot_0"])


def test_termination_and_truncation():
    e = parallel_env(n_robots=4, n_tasks=2, max_cycles=3)
    e.reset(seed=0)
    for _ in range(3):
        _, _, term, trunc, info = e.step({a: e.action_space(a).sample() for a in e.agents})
    assert all(trunc.values()) and not any(term.values()) and not e.agents
    assert info["robot_0"]["swarm_episode_length"] == 3 and info["robot_0"]["swarm_episode_truncated"]
    e = parallel_env(n_robots=1, n_tasks=1, max_cycles=150)
    e.reset(seed=0)
    while e.agents:
        _, _, term, trunc, _ = e.step({"robot_0": np.ones(1, np.float32)})
    assert all(term.values()) and not any(trunc.values())


def test_infos_full():
    e = parallel_env(n_robots=5, n_tasks=3, max_tasks=4, alpha=3)
    _, infos = e.reset(seed=0)
    info = infos["robot_2"]
    assert info["target"] == -1 and info["bound"] is False
    assert info["neighbors"].shape == (3,) and 2 not in info["neighbors"]
    assert info["valid_tasks"].tolist() == [True, True, True, False]
    assert "action_mask" not in info  # continuous scores are no masked actions
    assert info["swarm_episode_length"] == 0 and info["swarm_episode_bind_step"] == -1
    _, _, _, _, step_infos = e.step({a: e.action_space(a).sample() for a in e.agents})
    assert set(step_infos["robot_0"]) == set(info)  # the same keys at every step
    assert {"reward_travel", "reward_congestion", "reward_task"} <= set(info)
    assert step_infos["robot_0"]["swarm_episode_length"] == 1
    # flat: arrays and scalars only (TorchRL's PettingZooWrapper reads them as tensors)
    assert all(isinstance(value, (np.ndarray, int, float, bool)) for value in info.values())
    discrete = parallel_env(n_robots=5, n_tasks=3, max_tasks=4, alpha=3, action_type="discrete")
    _, infos = discrete.reset(seed=0)
    assert infos["robot_2"]["action_mask"].tolist() == [True, True, True, False]


def test_lean_infos_have_the_flat_episode_summary_at_the_end():
    from sb3_swarm.envs.swarm_env import EPISODE_SUMMARY_KEYS
    e = parallel_env(n_robots=4, n_tasks=2, max_cycles=2, info_level="lean")
    _, infos = e.reset(seed=0)
    assert infos["robot_0"] == {}
    _, _, _, _, infos = e.step({a: e.action_space(a).sample() for a in e.agents})
    assert infos["robot_0"] == {}
    _, _, _, _, infos = e.step({a: e.action_space(a).sample() for a in e.agents})
    assert set(infos["robot_0"]) == set(EPISODE_SUMMARY_KEYS)
    assert infos["robot_0"]["swarm_episode_length"] == 2


@pytest.mark.parametrize("bad", [np.array([np.nan, 0, 0]), np.array([2.0, 0, 0]), np.zeros(4)])
def test_bad_continuous_actions_raise(bad):
    e = parallel_env(n_robots=2, n_tasks=3)
    e.reset(seed=0)
    with pytest.raises(ValueError):
        e.step({"robot_0": bad, "robot_1": np.zeros(3)})


def test_bad_discrete_and_missing_actions_raise():
    e = parallel_env(n_robots=2, n_tasks=3, action_type="discrete")
    e.reset(seed=0)
    with pytest.raises(ValueError):
        e.step({"robot_0": 5, "robot_1": 0})
    with pytest.raises(ValueError, match="missing"):
        e.step({"robot_0": 1})


def test_padded_discrete_choice_keeps_previous_target():
    e = parallel_env(n_robots=2, n_tasks=2, max_tasks=4, action_type="discrete")
    e.reset(seed=0)
    e.step({"robot_0": 1, "robot_1": 3})
    snap = e.snapshot()
    nearest = np.argmin(np.linalg.norm(snap.task_pos - snap.robot_pos[1], axis=1))
    assert snap.robot_target[0] == 1 and snap.robot_target[1] in (0, 1)
    e.step({"robot_0": 3, "robot_1": 0})
    assert e.snapshot().robot_target[0] == 1
    assert nearest in (0, 1)


def test_render_rgb_array_changes():
    e = parallel_env(n_robots=10, n_tasks=3, render_mode="rgb_array")
    e.reset(seed=0)
    first = e.render()
    for _ in range(10):
        e.step({a: e.action_space(a).sample() for a in e.agents})
    assert first.shape == (480, 480, 3) and first.dtype == np.uint8
    assert not np.array_equal(first, e.render())


def test_env_is_picklable():
    import pickle

    e = pickle.loads(pickle.dumps(SwarmTaskAllocationEnv(n_robots=3, n_tasks=2)))
    assert e.config.n_robots == 3


def test_bad_constructor_args():
    with pytest.raises(ValueError, match="render_mode"):
        parallel_env(n_robots=3, n_tasks=2, render_mode="human")
    with pytest.raises(ValueError, match="n_tasks"):
        parallel_env(n_robots=3, n_tasks=0)
