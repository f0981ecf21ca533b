import numpy as np
import pytest
import torch as th

from sb3_swarm.common.metadata import ModelMismatchError
from sb3_swarm.envs import make_config, make_swarm_vec_env
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods
from sb3_swarm.lia_maddpg import LIA_MADDPG, JointReplayBuffer


def small_env(n=6, m=3, seed=0, **kwargs):
    return make_swarm_vec_env(**{"n_robots": n, "n_tasks": m, "seed": seed, "max_cycles": 40,
                                 **kwargs})


@pytest.mark.parametrize("critic_input", ["lia", "global_mean", "joint", "none"])
def test_each_critic_input_learns_a_few_hundred_steps(critic_input):
    model = LIA_MADDPG("MlpPolicy", small_env(), critic_input=critic_input, learning_starts=60,
                       batch_size=8, seed=0, policy_kwargs={"hidden": 32})
    model.learn(300)
    assert model.num_timesteps >= 300 and model._n_updates > 0


def test_commit_bootstrap_and_bad_options():
    model = LIA_MADDPG("MlpPolicy", small_env(), learning_starts=60, batch_size=8, seed=0,
                       bootstrap="commit", n_steps=5, policy_kwargs={"hidden": 32})
    model.learn(200)
    assert model._n_updates > 0
    expected = LIA_MADDPG("MlpPolicy", small_env(), learning_starts=60, batch_size=8, seed=0,
                          actor_update="expected", gumbel_temperature=0.3,
                          policy_kwargs={"hidden": 32})
    expected.learn(200)
    assert expected._n_updates > 0
    with pytest.raises(ValueError, match="actor_update"):
        LIA_MADDPG("MlpPolicy", small_env(), actor_update="sometimes")
    with pytest.raises(ValueError, match="bootstrap"):
        LIA_MADDPG("MlpPolicy", small_env(), bootstrap="sometimes")
    with pytest.raises(ValueError, match="critic_input"):
        LIA_MADDPG("MlpPolicy", small_env(), critic_input="everything")


def test_prioritized_replay_trains():
    model = LIA_MADDPG("MlpPolicy", small_env(), learning_starts=60, batch_size=8, seed=0,
                       prioritized_replay=True, policy_kwargs={"hidden": 32})
    model.learn(300)
    assert model.replay_buffer.priorities.max() > 0


def test_same_seed_same_training_run():
    def run():
        model = LIA_MADDPG("MlpPolicy", small_env(seed=1), learning_starts=60, batch_size=8,
                           seed=3, policy_kwargs={"hidden": 32})
        model.learn(360)
        return th.cat([p.detach().flatten() for p in model.policy.parameters()])
    assert th.equal(run(), run())


def test_save_load_same_actions_and_other_n(tmp_path):
    env = small_env(n=3)
    model = LIA_MADDPG("MlpPolicy", env, learning_starts=30, batch_size=4, seed=0,
                       policy_kwargs={"hidden": 32})
    model.learn(150)
    obs = env.reset()
    before, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "model.zip"
    model.save(path)
    loaded = LIA_MADDPG.load(path, env=small_env(n=3))
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    bigger = LIA_MADDPG.load(path, env=small_env(n=7))
    assert bigger.n_robots == 7 and bigger.n_envs == 7
    bigger.learn(200, reset_num_timesteps=False)
    assert bigger.replay_buffer.n_robots == 7
    fewer_tasks = LIA_MADDPG.load(path, env=small_env(n=4, m=2, max_tasks=3))
    fewer_tasks.learn(100)


def test_mismatched_env_is_refused(tmp_path):
    model = LIA_MADDPG("MlpPolicy", small_env(), learning_starts=30, batch_size=4, seed=0,
                       policy_kwargs={"hidden": 32})
    path = tmp_path / "model.zip"
    model.save(path)
    with pytest.raises(ModelMismatchError, match="max_tasks"):
        LIA_MADDPG.load(path, env=small_env(m=4))
    joint = LIA_MADDPG("MlpPolicy", small_env(), critic_input="joint", learning_starts=30,
                       batch_size=4, seed=0, policy_kwargs={"hidden": 32})
    joint.save(tmp_path / "joint.zip")
    with pytest.raises(ModelMismatchError, match="n_robots"):
        LIA_MADDPG.load(tmp_path / "joint.zip", env=small_env(n=5))
    with pytest.raises(ValueError, match="continuous"):
        LIA_MADDPG("MlpPolicy", small_env(action_type="discrete"))


def test_joint_buffer_keeps_swarm_steps_and_terminal_observations():
    env = small_env(n=3, n_swarms=2, max_cycles=4)
    buffer = JointReplayBuffer(3 * 2 * 10, env.observation_space, env.action_space,
                               n_envs=6, n_robots=3)
    obs = env.reset()
    stored = []
    for _ in range(6):
        actions = np.random.uniform(-1, 1, (6, 3)).astype(np.float32)
        new_obs, rewards, dones, infos = env.step(actions)
        next_obs = new_obs.copy()
        for i, done in enumerate(dones):
            if done:
                next_obs[i] = infos[i]["terminal_observation"]
        buffer.add(obs, next_obs, actions, rewards, dones, infos)
        stored.append((obs.copy(), next_obs.copy(), dones.copy()))
        obs = new_obs
    # entry (step 3, copy 1) ended by the time limit: next obs is its terminal obs, not reset obs
    sample = buffer._get_samples(np.array([3 * 2 + 1, 0]), np.ones(2))
    np.testing.assert_array_equal(sample.next_observations[0].numpy(), stored[3][1][3:6])
    np.testing.assert_array_equal(sample.observations[1].numpy(), stored[0][0][0:3])
    np.testing.assert_array_equal(sample.next_observations[1].numpy(), stored[1][0][0:3])
    assert sample.terminated[0] == 0.0, "a time-limit end is not a termination"
    raw = 3 * env.observation_space.shape[0] * 4
    assert buffer.nbytes() / (buffer.buffer_size * 6) < 1.2 * raw / 3


def test_n_step_returns_stop_at_episode_end():
    env = small_env(n=2, max_cycles=3)
    buffer = JointReplayBuffer(2 * 10, env.observation_space, env.action_space, n_envs=2,
                               n_robots=2, n_steps=5, gamma=0.5)
    obs = env.reset()
    rewards_seen = []
    for _ in range(5):
        actions = np.zeros((2, 3), np.float32)
        new_obs, rewards, dones, infos = env.step(actions)
        next_obs = np.stack([info.get("terminal_observation", o) for info, o in zip(infos, new_obs)])
        buffer.add(obs, next_obs, actions, rewards, dones, infos)
        rewards_seen.append(rewards.copy())
        obs = new_obs
    sample = buffer._get_samples(np.array([0, 3]), np.ones(2))
    expected = rewards_seen[0] + 0.5 * rewards_seen[1] + 0.25 * rewards_seen[2]
    np.testing.assert_allclose(sample.rewards[0].numpy(), expected, rtol=1e-6)
    assert np.isclose(sample.discounts[0].item(), 0.125)
    # entry 3 starts the second episode: only entry 3 is complete before the newest (4)
    np.testing.assert_allclose(sample.rewards[1].numpy(), rewards_seen[3], rtol=1e-6)
    assert np.isclose(sample.discounts[1].item(), 0.5)


def test_short_training_beats_random_on_fixed_seeds():
    """Behaviour, not timing: a fixed small instance and budget, fixed seeds."""
    config = make_config(n_robots=6, n_tasks=2, max_cycles=40)
    env = make_swarm_vec_env(n_robots=6, n_tasks=2, max_cycles=40, seed=0, n_swarms=2,
                             reward_mode="utility", phi3=0.0)
    model = LIA_MADDPG("MlpPolicy", env, learning_starts=600, batch_size=16, seed=0,
                       gamma=1.0, n_steps=10, policy_kwargs={"hidden": 32})
    model.learn(3000)
    _, summary = evaluate_methods([("lia", ModelPolicy(model, model.swarm_metadata)), "random"],
                                  config, n_scenarios=20, first_seed=90000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    assert natu["lia"] > natu["random"] + 0.5, natu
