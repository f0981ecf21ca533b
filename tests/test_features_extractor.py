"""The per-task encoder as an SB3 features extractor, in SB3's own DQN, PPO, MaskablePPO, DDPG."""

import numpy as np
import pytest
import torch as th
import yaml
from sb3_contrib import MaskablePPO
from stable_baselines3 import DDPG, DQN, PPO

from sb3_swarm.common.features_extractor import PADDED_SCORE, PerTaskExtractor, infer_max_tasks
from sb3_swarm.common.observation import ObservationView
from sb3_swarm.envs import make_swarm_vec_env

ZOO = {"dqn": DQN, "ppo": PPO, "ddpg": DDPG}


def env_of(action_type, m=3, max_tasks=None, obs_layout="v2"):
    return make_swarm_vec_env(n_robots=6, n_tasks=m, max_tasks=max_tasks or m, max_cycles=30, seed=0,
                              action_type=action_type, obs_layout=obs_layout)


def permute_tasks(obs, view, order):
    """Observations with task slot ``order[k]`` moved to slot k (own target, task blocks and
    the neighbours' previous-target one-hots)."""
    t, out = view.max_tasks, obs.clone()
    out[..., 6:6 + t] = obs[..., 6:6 + t][..., order]
    tasks = view.tasks(obs)[..., order, :]
    out[..., view.tasks_start:view.neighbors_start] = tasks.flatten(-2)
    width = 4 + t + 2
    for k in range(view.alpha):
        start = view.neighbors_start + k * width + 4
        out[..., start:start + t] = obs[..., start:start + t][..., order]
    return out


@pytest.mark.parametrize("obs_layout", ["v1", "v2"])
def test_scores_follow_their_task_slot(obs_layout):
    env = env_of("discrete", m=4, obs_layout=obs_layout)
    obs = env.reset()
    for _ in range(5):  # some robots with targets
        obs, *_ = env.step(np.random.default_rng(0).integers(0, 4, env.num_envs))
    extractor = PerTaskExtractor(env.observation_space)
    assert extractor.features_dim == 4 and extractor.view.max_tasks == 4
    obs = th.as_tensor(obs)
    order = th.tensor([2, 0, 3, 1])
    with th.no_grad():
        scores = extractor(obs)
        permuted = extractor(permute_tasks(obs, extractor.view, order))
    assert th.allclose(permuted, scores[:, order], atol=1e-5)
    assert not th.allclose(scores[:, 0], scores[:, 1])


def test_padded_slots_and_embeddings():
    env = env_of("discrete", m=2, max_tasks=4)
    obs = th.as_tensor(env.reset())
    scores = PerTaskExtractor(env.observation_space)(obs)
    assert th.all(scores[:, 2:] == PADDED_SCORE) and th.all(scores[:, :2] != PADDED_SCORE)
    embeddings = PerTaskExtractor(env.observation_space, output="embeddings", embedding_dim=8)
    assert embeddings.features_dim == 32
    assert th.all(embeddings(obs).unflatten(-1, (4, 8))[:, 2:] == 0)
    with pytest.raises(ValueError, match="output"):
        PerTaskExtractor(env.observation_space, output="both")


def test_max_tasks_is_read_off_the_observation_size():
    for layout, features in (("v1", 10), ("v2", 11)):
        obs_dim = env_of("discrete", m=5, obs_layout=layout).observation_space.shape[0]
        assert infer_max_tasks(obs_dim, alpha=10) == 5
        assert ObservationView(5, 10, obs_dim).task_features == features
    with pytest.raises(ValueError, match="give max_tasks"):
        infer_max_tasks(7, alpha=10)


@pytest.mark.parametrize("cls, action_type, net_arch", [
    (DQN, "discrete", []), (PPO, "discrete", dict(pi=[], vf=[32])),
    (MaskablePPO, "discrete", dict(pi=[], vf=[32])), (DDPG, "continuous", dict(pi=[], qf=[32]))])
def test_sb3_algorithms_train_with_it(cls, action_type, net_arch):
    env = env_of(action_type, m=2, max_tasks=3)  # a padded slot: MaskablePPO masks it
    kwargs = {"n_steps": 30, "batch_size": 60} if cls in (PPO, MaskablePPO) else {"learning_starts": 60}
    model = cls("MlpPolicy", env, seed=0, policy_kwargs=dict(
        features_extractor_class=PerTaskExtractor, net_arch=net_arch), **kwargs)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(240)
    assert any(not th.equal(a, p) for a, p in zip(before, model.policy.parameters()))
    assert any(isinstance(m, PerTaskExtractor) for m in model.policy.modules())
    if cls is MaskablePPO:
        actions, _ = model.predict(env.reset(), action_masks=env.action_masks(), deterministic=True)
        assert np.all(actions < 2), "the padded slot is masked"


@pytest.mark.parametrize("algo", sorted(ZOO))
def test_zoo_yamls_use_it_and_the_mlp_rows_do_not(algo):
    import importlib  # noqa: F401  (in scope of the zoo's eval of policy_kwargs, as in rl_zoo3)

    from torch import nn  # noqa: F401

    for name, uses in ((algo, True), (f"{algo}_mlp", False)):
        raw = yaml.safe_load(open(f"zoo_configs/{name}.yml"))
        for entry in raw.values():
            kwargs = eval(entry["policy_kwargs"])
            assert (kwargs.get("features_extractor_class") is PerTaskExtractor) is uses, name


def test_the_launcher_fits_the_extractor_to_the_env(tmp_path):
    """A non-default alpha and binding distance reach SB3's DQN through the zoo yaml."""
    from sb3_swarm.train import train

    entry = yaml.safe_load(open("zoo_configs/dqn.yml"))["N30-M5"]
    conf = tmp_path / "dqn.yml"
    conf.write_text(yaml.safe_dump({"N6-M2": {**entry, "n_timesteps": 60}}))
    result = train(["--algo", "dqn", "--env", "N6-M2", "--conf", str(conf), "-f", str(tmp_path),
                    "--seed", "0", "--eval-freq", "-1", "--verbose", "0",
                    "--env-kwargs", "max_cycles:10", "alpha:3", "d_bind:60.0",
                    "-params", "learning_starts:20", "batch_size:4", "buffer_size:500"])
    extractor = next(m for m in result.model.policy.modules() if isinstance(m, PerTaskExtractor))
    assert extractor.view.alpha == 3 and extractor.view.bind_distance == pytest.approx(0.06)
