"""The contract every registered algorithm keeps (``sb3_swarm.algorithms.ALGORITHMS``).

A model saved at one swarm size loads, acts and continues training at another (or refuses,
naming ``n_robots``, when its critic is sized to N: MADDPG's joint critic); a model loaded into
an env whose observations differ is refused, naming the field; the same seed gives the same
training run, parameter for parameter.
"""

import numpy as np
import pytest
import torch as th

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.envs import make_swarm_vec_env
from sb3_swarm.storage.metadata import ModelMismatchError

_OFF_POLICY = {"learning_starts": 40, "batch_size": 8}
#: A few hundred timesteps' worth of settings for each registered algorithm.
TINY = {
    "lia_maddpg": {"learning_starts": 30, "batch_size": 4, "policy_kwargs": {"hidden": 32}},
    "maddpg": {"learning_starts": 30, "batch_size": 4, "critic_input": "joint",
               "policy_kwargs": {"hidden": 32}},
    "mappo": {"n_steps": 20, "batch_size": 32, "n_epochs": 2, "policy_kwargs": {"hidden": 32}},
    "lia_mappo": {"n_steps": 20, "batch_size": 32, "n_epochs": 2, "policy_kwargs": {"hidden": 32}},
    "qmix": {**_OFF_POLICY, "target_update_interval": 40, "policy_kwargs": {"hidden": 32}},
    "linda_qmix": {**_OFF_POLICY, "target_update_interval": 40, "policy_kwargs": {"hidden": 32}},
    "maac": {**_OFF_POLICY, "policy_kwargs": {"hidden": 32, "actor_hidden": 16}},
    "lia_maac": {**_OFF_POLICY, "policy_kwargs": {"hidden": 32, "actor_hidden": 16}},
    "dqn": {**_OFF_POLICY, "buffer_size": 2000, "policy_kwargs": {"net_arch": [32]}},
    "ddpg": {**_OFF_POLICY, "buffer_size": 2000, "policy_kwargs": {"net_arch": [32]}},
    "ppo": {"n_steps": 16, "batch_size": 32, "n_epochs": 1, "policy_kwargs": {"net_arch": [32]}},
}
#: Algorithms whose critic reads every robot, so a model is tied to its N.
FIXED_N = {"maddpg"}


def test_every_registered_algorithm_has_a_contract_entry():
    assert set(TINY) == set(ALGORITHMS)


def make(name, n=4, m=2, seed=0, **env_kwargs):
    entry = ALGORITHMS[name]
    env = make_swarm_vec_env(n_robots=n, n_tasks=m, seed=seed, max_cycles=20,
                             action_type=entry.action_type, reward_mode="utility", phi3=0.0,
                             **env_kwargs)
    return entry, env


def parameters(model) -> th.Tensor:
    return th.cat([p.detach().flatten() for p in model.policy.parameters()])


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_saved_model_runs_and_keeps_training_at_another_n(name, tmp_path):
    entry, env = make(name, n=3)
    model = entry.cls("MlpPolicy", env, seed=0, **TINY[name])
    model.learn(160)
    obs = env.reset()
    before, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "model.zip"
    model.save(path)
    loaded = entry.cls.load(path, env=make(name, n=3)[1])
    np.testing.assert_array_equal(before, loaded.predict(obs, deterministic=True)[0])
    _, bigger_env = make(name, n=6, seed=1)
    if name in FIXED_N:
        with pytest.raises(ModelMismatchError, match="n_robots"):
            entry.cls.load(path, env=bigger_env)
        return
    bigger = entry.cls.load(path, env=bigger_env)
    actions, _ = bigger.predict(bigger_env.reset(), deterministic=True)
    assert len(actions) == 6 and bigger.n_envs == 6
    trained = bigger.num_timesteps
    bigger.learn(120, reset_num_timesteps=False)
    assert bigger.num_timesteps >= trained + 120


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_mismatched_env_is_refused_naming_the_field(name, tmp_path):
    entry, env = make(name)
    model = entry.cls("MlpPolicy", env, seed=0, **TINY[name])
    model.save(tmp_path / "model.zip")
    _, wider = make(name, max_tasks=3)
    # this project's algorithms name the field; SB3's own say the observation spaces differ
    message = "max_tasks: model 2, env 3" if hasattr(entry.cls, "algo_name") else "Observation spaces"
    with pytest.raises(ValueError, match=message):
        entry.cls.load(tmp_path / "model.zip", env=wider)


@pytest.mark.parametrize("name", sorted(ALGORITHMS))
def test_same_seed_same_training_run(name):
    def run() -> th.Tensor:
        entry, env = make(name, seed=1)
        model = entry.cls("MlpPolicy", env, seed=3, **TINY[name])
        model.learn(200)
        return parameters(model)

    first, second = run(), run()
    assert th.equal(first, second)


@pytest.mark.parametrize("name", sorted(n for n, a in ALGORITHMS.items() if hasattr(a.cls, "algo_name")))
def test_networks_use_the_envs_binding_distance(name, tmp_path):
    """Positions are in units of field_size: d_bind 45 m on a 1000 m field is 0.045, and a model
    loaded into the default world (30 m) uses 0.03 there."""
    entry, env = make(name, d_bind=45.0)
    model = entry.cls("MlpPolicy", env, seed=0, **TINY[name])
    views = [m.view for m in model.policy.modules() if hasattr(m, "view")] + [model.policy.view]
    assert [view.bind_distance for view in views] == pytest.approx([0.045] * len(views))
    model.save(tmp_path / "model.zip")
    loaded = entry.cls.load(tmp_path / "model.zip", env=make(name)[1])
    assert loaded.policy.view.bind_distance == pytest.approx(0.03)


@pytest.mark.parametrize("name", sorted(n for n, a in ALGORITHMS.items() if hasattr(a.cls, "algo_name")))
def test_env_contract_is_checked_alike_on_construction_set_env_and_load(name, tmp_path):
    """Every project algorithm states its action type once (``cls.action_type``, which the
    registry reads) and refuses, the same way at each entry point, normalised observations and
    the other action type."""
    from stable_baselines3.common.vec_env import VecNormalize

    entry, env = make(name)
    assert entry.action_type == entry.cls.action_type
    model = entry.cls("MlpPolicy", env, seed=0, **TINY[name])
    model.save(tmp_path / "model.zip")
    other = "continuous" if entry.action_type == "discrete" else "discrete"
    refusals = {"norm_obs=False": VecNormalize(make(name)[1], norm_obs=True, norm_reward=False),
                f"action_type='{entry.action_type}'": make_swarm_vec_env(
                    n_robots=4, n_tasks=2, max_cycles=20, action_type=other)}
    for message, bad in refusals.items():
        with pytest.raises(ValueError, match=message):
            entry.cls("MlpPolicy", bad, seed=0, **TINY[name])
        with pytest.raises(ValueError, match=message):
            model.set_env(bad)
        with pytest.raises(ValueError, match=message):
            entry.cls.load(tmp_path / "model.zip", env=bad)
    model.set_env(VecNormalize(make(name)[1], norm_obs=False, norm_reward=True))  # rewards only: fine
