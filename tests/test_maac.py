import numpy as np
import pytest
import torch as th

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.envs import make_config, make_swarm_vec_env
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods
from sb3_swarm.lia import lia_weights, pairwise_distances, related_set
from sb3_swarm.maac import LIA_MAAC, MAAC
from sb3_swarm.storage.metadata import ModelMismatchError, read_metadata

ALGOS = [MAAC, LIA_MAAC]
TINY = {"learning_starts": 40, "batch_size": 8, "policy_kwargs": {"hidden": 32, "actor_hidden": 16}}


def tiny_env(n=4, m=2, seed=0, **kwargs):
    fields = {"n_robots": n, "n_tasks": m, "seed": seed, "max_cycles": 20, "action_type": "discrete",
              "reward_mode": "utility", "phi3": 0.0, **kwargs}
    return make_swarm_vec_env(**fields)


@pytest.mark.parametrize("cls", ALGOS)
def test_learns_a_few_hundred_steps(cls):
    model = cls("MlpPolicy", tiny_env(n_swarms=2), seed=0, **TINY)
    before = [p.detach().clone() for p in model.policy.parameters()]
    model.learn(400)
    assert model.num_timesteps >= 400 and model._n_updates > 0
    assert any(not th.equal(a, b) for a, b in zip(before, model.policy.parameters()))
    for key in ("critic_loss", "actor_loss", "entropy"):
        assert np.isfinite(model.logger.name_to_value[f"train/{key}"]), key
    expected = "lia_maac" if cls is LIA_MAAC else "maac"
    assert model.attention == ("lia" if cls is LIA_MAAC else "dense")
    assert model.swarm_metadata["algo"] == expected and ALGORITHMS[expected].cls is cls


@pytest.mark.parametrize("cls", ALGOS)
def test_free_robot_targets_and_summed_q_head_equal_the_all_robot_formulas(cls):
    model = cls("MlpPolicy", tiny_env(n=6, n_swarms=2), seed=0, **TINY)
    model.learn(300)
    data = model.replay_buffer.sample(16)
    next_obs, policy = data.next_observations.clone(), model.policy
    next_obs[:, ::2, 5] = 0.0  # every other robot bound: its rows are skipped
    data = data._replace(next_observations=next_obs)
    th.manual_seed(1)
    fast = model._target_q(data)
    th.manual_seed(1)
    with th.no_grad():  # the soft target of every robot, the critic on the concatenated input
        log_probs = policy.log_probs(model.actor_target, next_obs)
        next_actions = model._effective(next_obs, policy.sample(log_probs))
        mixed, tasks = model.critic_target.context(next_obs, next_actions)
        rows = th.cat([mixed[..., None, :].expand(*tasks.shape[:-1], -1), tasks], -1)
        next_q = model.critic_target.q_head(rows)[..., 0]
        next_v = (log_probs.exp() * (next_q - model.ent_coef * log_probs)).sum(-1)
        continues = model.view.free(next_obs).float() * (1.0 - data.terminated[:, None])
        slow = data.rewards + data.discounts[:, None] * continues * next_v
    th.testing.assert_close(fast, slow)
    th.testing.assert_close(model.critic_target.score(mixed, tasks), next_q)  # with gradients


def test_bound_robots_act_on_their_target_and_padded_tasks_are_never_chosen():
    env = tiny_env(n=4, m=2, max_tasks=4)
    model = MAAC("MlpPolicy", env, seed=0, **TINY)
    obs = th.as_tensor(env.reset())
    obs[1, 5] = 0.0  # robot 1 bound to task 1
    obs[1, 6:10] = th.tensor([0.0, 1.0, 0.0, 0.0])
    effective = model._effective(obs[None], th.zeros(1, 4, dtype=th.long))
    assert effective.tolist() == [[0, 1, 0, 0]]
    with th.no_grad():  # make the padded slots the most attractive ones
        model.actor.net.out.bias.fill_(50.0)
    model.learn(200)
    assert set(np.unique(model.replay_buffer.actions[:model.replay_buffer.pos])) <= {0.0, 1.0}
    log_probs = model.policy.log_probs(model.actor, obs)
    assert th.all(log_probs[:, 2:].exp() == 0)
    for _ in range(10):
        actions, _ = model.predict(env.reset(), deterministic=False)
        assert actions.max() < 2


def joint_obs_and_actions(n=6):
    """One swarm step, robot 0 on task 0 and every other robot on task 1."""
    obs = th.as_tensor(tiny_env(n=n, m=2).reset())[None]
    actions = th.ones(1, n, dtype=th.long)
    actions[0, 0] = 0
    return obs, actions


def test_lia_attention_only_reads_the_related_set():
    obs, actions = joint_obs_and_actions()
    lia = LIA_MAAC("MlpPolicy", tiny_env(n=6), lia_alpha=1, seed=0, **TINY).critic
    dense = MAAC("MlpPolicy", tiny_env(n=6), seed=0, **TINY).critic
    # G_0 = robot 0's nearest robot only (nobody shares its task)
    mask = related_set(pairwise_distances(obs[..., 0:2]), actions, 1)[0, 0]
    outside = int(th.nonzero(~mask)[-1, 0])
    assert outside != 0 and mask.sum() == 1
    changed = obs.clone()  # robot `outside` changes its encoding, not its position or task
    changed[0, outside, 2] += 0.5
    changed[0, outside, 6 + 2:] += 0.3
    with th.no_grad():
        for critic, same in ((lia, True), (dense, False)):
            before, after = critic(obs, actions), critic(changed, actions)
            assert th.equal(before[0, 0], after[0, 0]) is same
            assert not th.equal(before[0, outside], after[0, outside])


def test_lia_attention_is_attention_over_the_related_set_with_the_eq16_prior():
    """Both ways of computing it (masked dense, used at N=9; gathered nearest plus per-task
    blocks) equal
    dense attention restricted to G_i with log w_ik (eq. 16) added to the logits."""
    obs = th.as_tensor(tiny_env(n=9, m=3, seed=2).reset())[None].repeat(2, 1, 1)
    actions = th.tensor([[0, 0, 1, 2, 2, 2, 1, 0, 2], [1, 1, 1, 1, 1, 1, 1, 1, 0]])
    critic = LIA_MAAC("MlpPolicy", tiny_env(n=9, m=3), lia_alpha=2, seed=0, **TINY).critic
    with th.no_grad():
        _, query, key, value = critic.encode(obs, actions, critic.view.task_part(critic.view.per_task(obs)))
        masked_dense = critic._related_masked(obs, actions, query, key, value)
        gathered = critic._related_gathered(obs, actions, query, key, value)
        assert th.equal(critic._related(obs, actions, query, key, value), masked_dense)
        distances = pairwise_distances(obs[..., 0:2])
        mask = related_set(distances, actions, 2)
        prior = lia_weights(distances, mask).clamp_min(1e-30).log()[:, None]
        logits = th.einsum("bihd,bjhd->bhij", query, key) / query.shape[-1] ** 0.5 + prior
        weights = th.softmax(logits.masked_fill(~mask[:, None], float("-inf")), -1)
        expected = th.einsum("bhij,bjhd->bihd", weights, value)
    th.testing.assert_close(masked_dense, expected)
    th.testing.assert_close(gathered, expected)


@pytest.mark.parametrize("cls", ALGOS)
def test_save_load_same_actions_and_other_n(cls, tmp_path):
    env = tiny_env(n=3)
    model = cls("MlpPolicy", env, seed=0, **TINY)
    model.learn(150)
    obs = env.reset()
    before, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "model.zip"
    model.save(path)
    loaded = ALGORITHMS[read_metadata(path)["algo"]].cls.load(path, env=tiny_env(n=3))
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    assert loaded.attention == model.attention
    # trained at N=3, acts and keeps training at N=7 (the critic attends over any N)
    bigger_env = tiny_env(n=7, seed=1)
    bigger = cls.load(path, env=bigger_env)
    assert bigger.n_robots == 7 and bigger.n_envs == 7
    actions, _ = bigger.predict(bigger_env.reset(), deterministic=True)
    assert actions.shape == (7,)
    bigger.learn(200, reset_num_timesteps=False)
    assert bigger.replay_buffer.n_robots == 7 and bigger._n_updates > loaded._n_updates


def test_mismatched_env_and_bad_options_are_refused(tmp_path):
    model = MAAC("MlpPolicy", tiny_env(), seed=0, **TINY)
    path = tmp_path / "model.zip"
    model.save(path)
    with pytest.raises(ModelMismatchError, match="max_tasks: model 2, env 3"):
        MAAC.load(path, env=tiny_env(m=2, max_tasks=3))
    with pytest.raises(ValueError, match="action_type='discrete'"):
        MAAC.load(path, env=tiny_env(action_type="continuous"))
    with pytest.raises(ValueError, match="action_type='discrete'"):
        LIA_MAAC("MlpPolicy", tiny_env(action_type="continuous"))
    with pytest.raises(ValueError, match="attention"):
        MAAC("MlpPolicy", tiny_env(), attention="sparse")
    with pytest.raises(ValueError, match="attention_heads"):
        MAAC("MlpPolicy", tiny_env(), attention_heads=3, policy_kwargs={"hidden": 32})


@pytest.mark.parametrize("algo", ["maac", "lia_maac"])
def test_yaml_trains_through_the_launcher(algo, tmp_path):
    from sb3_swarm.cli import main as cli_main
    from sb3_swarm.train import train

    result = train(["--algo", algo, "--env", "N30-M5", "--conf", f"zoo_configs/{algo}.yml",
                    "-n", "600", "--seed", "0", "-f", str(tmp_path), "--eval-freq", "0",
                    "--verbose", "0", "-params", "learning_starts:120", "batch_size:4",
                    "buffer_size:3000", "policy_kwargs:dict(hidden=32)",
                    "--env-kwargs", "max_cycles:20"])
    assert result.model.num_timesteps >= 600 and result.model._n_updates > 0
    assert read_metadata(result.model_path)["algo"] == algo
    assert read_metadata(result.model_path)["reward_mode"] == "utility"
    rc = cli_main(["evaluate", "--env", "N30-M5", "--env-kwargs", "max_cycles:20", "--methods",
                   str(result.model_path), "--scenarios", "1", "--first-seed", "90000",
                   "--out", str(tmp_path / "eval")])
    assert rc == 0


def short_training_model(seed):
    """MAAC after 3,000 timesteps on N6-M2 (two swarms, 40 steps), environment and model seeded
    with ``seed``."""
    env = make_swarm_vec_env(n_robots=6, n_tasks=2, max_cycles=40, seed=seed, n_swarms=2,
                             action_type="discrete", reward_mode="utility", phi3=0.0)
    model = MAAC("MlpPolicy", env, learning_starts=600, batch_size=16, seed=seed, gamma=1.0,
                 n_steps=10, ent_coef=0.05, policy_kwargs={"hidden": 32})
    model.learn(3000)
    return model


def test_short_training_beats_random_on_fixed_seeds():
    """Behaviour over five seeds, not timing: N6-M2, 3,000 timesteps a seed, NATU on 20
    validation scenarios, where random gets -1.767 and greedy -0.723. Per seed 0-4 on an AMD
    EPYC: AVX2 kernels (its own, and ATEN_CPU_CAPABILITY=avx2) -0.526, -0.531, -0.725, -0.569,
    -0.675 (mean -0.605); ATEN_CPU_CAPABILITY=default -0.526, -0.531, -0.725, -0.621, -0.675
    (mean -0.616); untrained models -1.397, -1.528, -1.905, -1.334, -1.615 (mean -1.556). So:
    the mean over the five beats random by 0.9, every seed beats it by 0.7 and the best seed
    beats greedy by 0.1 (the smallest figures above: a mean 1.151 over random, a seed 1.042 over
    it, a best seed 0.197 over greedy); the untrained models fail all three."""
    config = make_config(n_robots=6, n_tasks=2, max_cycles=40, action_type="discrete")
    models = [short_training_model(seed) for seed in range(5)]
    methods = [(f"seed {seed}", ModelPolicy(model, model.swarm_metadata))
               for seed, model in enumerate(models)]
    _, summary = evaluate_methods([*methods, "random"], config, n_scenarios=20, first_seed=90000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    maac, random, greedy = np.array([natu[name] for name, _ in methods]), natu["random"], natu["greedy"]
    assert maac.mean() > random + 0.9 and maac.min() > random + 0.7 and maac.max() > greedy + 0.1, natu


def test_speed_benchmarks_run():
    from sb3_swarm.bench.train_speed import run_attention_benchmark, run_maac_benchmark

    rows = run_maac_benchmark(sizes=(4, 8), n_tasks=2, batch_size=4, repeats=1)
    expected = {(algo, n) for algo in ("maac", "lia_maac") for n in (4, 8)}
    assert {(r["algo"], r["n_robots"]) for r in rows} == expected
    rows = run_attention_benchmark(sizes=(8, 16), n_tasks=3, batch_size=2, repeats=1)
    assert len(rows) == 6 and all(r["seconds"] > 0 for r in rows)
