import numpy as np
import pytest
import torch as th

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.envs import make_swarm_vec_env
from sb3_swarm.mappo import LIA_MAPPO, MAPPO, MAPPORolloutBuffer, ValueNormalizer
from sb3_swarm.storage.metadata import ModelMismatchError, read_metadata

ALGOS = [MAPPO, LIA_MAPPO]
TINY = {"n_steps": 20, "batch_size": 32, "n_epochs": 2, "policy_kwargs": {"hidden": 32}}


def tiny_env(n=4, m=2, seed=0, n_swarms=1, **kwargs):
    fields = {"n_robots": n, "n_tasks": m, "seed": seed, "max_cycles": 20, "n_swarms": n_swarms,
              "action_type": "discrete", "reward_mode": "utility", "phi3": 0.0, **kwargs}
    return make_swarm_vec_env(**fields)


@pytest.mark.parametrize("cls", ALGOS)
def test_learns_a_few_hundred_steps(cls):
    model = cls("MlpPolicy", tiny_env(n_swarms=2), seed=0, **TINY)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(400)
    assert model.num_timesteps >= 400 and model._n_updates > 0
    assert any(not th.equal(a, b) for a, b in zip(before, model.policy.parameters()))
    assert model.policy.value_normalizer.debias.item() > 0  # value normalisation ran
    assert np.isfinite(model.logger.name_to_value["train/value_loss"])
    expected = "lia_mappo" if cls is LIA_MAPPO else "mappo"
    assert model.centralized_value == ("lia" if cls is LIA_MAPPO else "global")
    assert model.swarm_metadata["algo"] == expected and ALGORITHMS[expected].cls is cls


@pytest.mark.parametrize("cls", ALGOS)
def test_save_load_same_actions_and_other_n(cls, tmp_path):
    env = tiny_env(n=3)
    model = cls("MlpPolicy", env, seed=0, **TINY)
    model.learn(120)
    obs = env.reset()
    before, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "model.zip"
    model.save(path)
    assert read_metadata(path)["algo"] == model.swarm_metadata["algo"]
    loaded = ALGORITHMS[read_metadata(path)["algo"]].cls.load(path, env=tiny_env(n=3))
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    assert th.equal(loaded.policy.value_normalizer.std, model.policy.value_normalizer.std)
    # a model trained at N=3 acts and keeps training at N=5 (contexts do not grow with N)
    bigger_env = tiny_env(n=5, seed=1)
    bigger = cls.load(path, env=bigger_env)
    assert bigger.n_robots == 5 and bigger.n_envs == 5
    actions, _ = bigger.predict(bigger_env.reset(), deterministic=True)
    assert actions.shape == (5,)
    bigger.learn(200, reset_num_timesteps=False)
    assert bigger.num_timesteps >= 320 and bigger.rollout_buffer.n_envs == 5


def test_set_env_refreshes_the_swarm_size():
    model = MAPPO("MlpPolicy", tiny_env(n=3, n_swarms=2), seed=0, **TINY)
    model.set_env(tiny_env(n=6))  # same number of sub-envs, other N
    assert model.n_robots == 6
    model.learn(120)


@pytest.mark.parametrize("cls, arch", [(MAPPO, "per_task"), (LIA_MAPPO, "mlp")])
def test_padded_task_slots_are_never_chosen(cls, arch):
    env = tiny_env(n=4, m=2, max_tasks=4)
    model = cls("MlpPolicy", env, seed=0, ent_coef=0.0,
                **{**TINY, "policy_kwargs": {"hidden": 32, "actor_arch": arch}})
    assert model.action_space.n == 4
    if arch == "mlp":
        with th.no_grad():  # make the padded slots the most attractive ones
            model.policy.actor.net.out.bias[2:].fill_(50.0)
    model.learn(200)
    assert set(np.unique(model.rollout_buffer.actions)) <= {0, 1}
    obs = env.reset()
    for _ in range(20):
        actions, _ = model.predict(obs, deterministic=False)
        assert actions.max() < 2
        obs, *_ = env.step(actions)
    probs = model.policy.get_distribution(th.as_tensor(obs)).distribution.probs
    assert th.all(probs[:, 2:] == 0)


@pytest.mark.parametrize("cls", ALGOS)
def test_mismatched_env_is_refused(cls, tmp_path):
    model = cls("MlpPolicy", tiny_env(), seed=0, **TINY)
    path = tmp_path / "model.zip"
    model.save(path)
    with pytest.raises(ModelMismatchError, match="max_tasks: model 2, env 3"):
        cls.load(path, env=tiny_env(m=2, max_tasks=3))
    with pytest.raises(ValueError, match="action_type='discrete'"):
        cls.load(path, env=tiny_env(action_type="continuous"))
    with pytest.raises(ModelMismatchError, match="max_tasks"):
        model.set_env(tiny_env(n=4, m=3))


def test_continuous_env_is_refused_at_construction():
    with pytest.raises(ValueError, match="action_type='discrete'"):
        MAPPO("MlpPolicy", tiny_env(action_type="continuous"))


def test_contexts_do_not_grow_with_n_and_match_their_definition():
    model = LIA_MAPPO("MlpPolicy", tiny_env(n=4), seed=0, lia_alpha=1, **TINY)
    policy = model.policy
    joint = th.as_tensor(tiny_env(n=4).reset())[None]
    widths = {policy.context(th.as_tensor(tiny_env(n=n).reset())[None]).shape[-1] for n in (2, 4, 6)}
    assert widths == {policy.context_dim}
    # LIA: robot i aggregates its nearest robot and those with its target (none yet: no targets)
    positions = joint[0, :, 0:2]
    distances = th.cdist(positions, positions) + th.eye(4) * 1e9
    nearest = distances.argmin(-1)
    context = policy.context(joint)[0]
    obs_dim = joint.shape[-1]
    for i in range(4):
        th.testing.assert_close(context[i, :obs_dim], joint[0, nearest[i]])
    glob = MAPPO("MlpPolicy", tiny_env(n=4), seed=0, **TINY).policy
    pooled = glob.context(joint)[0]
    th.testing.assert_close(pooled[0], th.cat([joint[0].mean(0), joint[0].amax(0)]))
    assert th.equal(pooled[0], pooled[3])


def test_value_normalizer_preserves_values_popart_style():
    model = MAPPO("MlpPolicy", tiny_env(), seed=0, **TINY)
    policy = model.policy
    obs = th.as_tensor(tiny_env().reset())
    before = policy.joint_values(obs[None])
    policy.update_value_normalizer(th.tensor([5.0, 7.0, 9.0, 11.0]))
    th.testing.assert_close(policy.joint_values(obs[None]), before, rtol=1e-4, atol=1e-4)
    assert abs(policy.value_normalizer.mean.item() - 8.0) < 1e-5
    identity = ValueNormalizer()
    assert identity.mean.item() == 0.0 and identity.std.item() == 1.0


def test_bound_robots_have_zero_value_and_stay_out_of_minibatches():
    model = MAPPO("MlpPolicy", tiny_env(), seed=0, **TINY)
    obs = th.as_tensor(tiny_env().reset())
    obs[1, 5] = 0.0  # robot 1 bound
    assert model.policy.joint_values(obs[None])[0, 1] == 0.0
    buffer = MAPPORolloutBuffer(3, model.observation_space, model.action_space, n_envs=4,
                                context_dim=model.policy.context_dim)
    for _ in range(3):
        buffer.add(obs.numpy(), np.zeros((4, 1)), np.ones(4), np.zeros(4), th.zeros(4))
    free = th.ones(3, 4, dtype=th.bool)
    free[1:, 0] = False  # robot 0 binds after the first step
    buffer.set_values(th.zeros(3, 4), th.zeros(3, 4, model.policy.context_dim), free)
    buffer.compute_returns_and_advantage(th.zeros(4), np.zeros(4, dtype=bool))
    seen = sum(len(batch.actions) for batch in buffer.get(5))
    assert seen == 3 * 4 - 2


@pytest.mark.parametrize("arch", ["per_task", "mlp"])
def test_rollout_values_contexts_and_features_are_those_of_each_step(arch):
    """The rollout evaluates values and contexts once it is full, and keeps the actor's
    per-task features: they must be what each step's observations give."""
    model = LIA_MAPPO("MlpPolicy", tiny_env(n=4, n_swarms=2), seed=0,
                      **{**TINY, "policy_kwargs": {"hidden": 32, "actor_arch": arch}})
    model.learn(TINY["n_steps"] * 8)  # one rollout and update: value normaliser and weights set
    _, callback = model._setup_learn(1, None, reset_num_timesteps=False)
    model.collect_rollouts(model.env, callback, model.rollout_buffer, TINY["n_steps"])
    buffer, policy = model.rollout_buffer, model.policy
    obs = th.as_tensor(buffer.observations)  # (steps, copies * N, obs_dim)
    with th.no_grad():
        for step in range(TINY["n_steps"]):
            joint = obs[step].reshape(2, 4, -1)
            context = policy.context(joint)
            th.testing.assert_close(th.as_tensor(buffer.contexts[step]), context.reshape(8, -1))
            th.testing.assert_close(th.as_tensor(buffer.values[step]),
                                    policy.values(joint, context).reshape(8))
            np.testing.assert_array_equal(buffer.free[step], policy.view.free(obs[step]).numpy())
            if arch == "mlp":
                assert buffer.per_task is None
            else:
                th.testing.assert_close(th.as_tensor(buffer.per_task[step]),
                                        policy.view.per_task(obs[step]))


def test_time_limit_is_bootstrapped_with_terminal_values():
    model = MAPPO("MlpPolicy", tiny_env(max_cycles=5), seed=0, n_steps=5, batch_size=10,
                  n_epochs=1, policy_kwargs={"hidden": 32})
    env = model.env
    obs = env.reset()
    obs, _, dones, infos = env.step(np.zeros(4, dtype=np.int64))
    values = model._terminal_values(np.ones(4, dtype=bool),
                                    [{"TimeLimit.truncated": True, "terminal_observation": o}
                                     for o in obs])
    expected = model.policy.joint_values(th.as_tensor(obs)[None])[0]
    np.testing.assert_allclose([values[i] for i in range(4)], expected.detach().numpy(), rtol=1e-5)
    assert model._terminal_values(dones, infos) == {}


@pytest.mark.parametrize("algo", ["mappo", "lia_mappo"])
def test_yaml_trains_through_the_launcher(algo, tmp_path):
    from sb3_swarm.train import train

    result = train(["--algo", algo, "--env", "N30-M5", "--conf", f"zoo_configs/{algo}.yml",
                    "-n", "300", "--seed", "0", "-f", str(tmp_path), "--eval-freq", "0",
                    "--verbose", "0", "-params", "n_steps:10", "batch_size:100",
                    "--env-kwargs", "max_cycles:20"])
    assert result.model_path.is_file()
    assert read_metadata(result.model_path)["algo"] == algo
    loaded = ALGORITHMS[algo].cls.load(result.model_path)
    assert loaded.policy.centralized_value == ("lia" if algo == "lia_mappo" else "global")


def test_normalized_observations_are_refused():
    """MAPPO reads positions and task flags from the raw observations."""
    from stable_baselines3.common.vec_env import VecNormalize

    with pytest.raises(ValueError, match="norm_obs=False"):
        MAPPO("MlpPolicy", VecNormalize(tiny_env(), norm_obs=True))
    model = MAPPO("MlpPolicy", VecNormalize(tiny_env(), norm_obs=False), **TINY)
    assert model.swarm_metadata["algo"] == "mappo"
