import numpy as np
import pytest
import torch as th

from sb3_swarm.algorithms import ALGORITHMS
from sb3_swarm.cli import main as cli_main
from sb3_swarm.envs import make_config, make_swarm_vec_env
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods
from sb3_swarm.linda_qmix import LINDA_QMIX
from sb3_swarm.linda_qmix.policies import neighbor_indices
from sb3_swarm.qmix import QMIX, MonotonicMixer
from sb3_swarm.qmix.policies import masked_q
from sb3_swarm.storage.metadata import ModelMismatchError, read_metadata

ALGOS = [QMIX, LINDA_QMIX]
TINY = {"learning_starts": 40, "batch_size": 8, "target_update_interval": 40,
        "policy_kwargs": {"hidden": 32}}


def tiny_env(n=4, m=2, seed=0, **kwargs):
    fields = {"n_robots": n, "n_tasks": m, "seed": seed, "max_cycles": 20,
              "action_type": "discrete", "reward_mode": "utility", "phi3": 0.0, **kwargs}
    return make_swarm_vec_env(**fields)


def parameters(model):
    return th.cat([p.detach().flatten() for p in model.policy.parameters()])


@pytest.mark.parametrize("cls", ALGOS)
def test_learns_a_few_hundred_steps(cls):
    model = cls("MlpPolicy", tiny_env(n_swarms=2), seed=0, **TINY)
    before = parameters(model)
    model.learn(400)
    assert model.num_timesteps >= 400 and model._n_updates > 0
    assert not th.equal(before, parameters(model))
    assert np.isfinite(model.logger.name_to_value["train/loss"])
    assert model.exploration_rate < 1.0
    if cls is LINDA_QMIX:
        assert model.logger.name_to_value["train/auxiliary_loss"] >= 0.0  # the awareness KL
    assert ALGORITHMS[cls.algo_name].cls is cls and ALGORITHMS[cls.algo_name].action_type == "discrete"
    assert model.swarm_metadata["algo"] == cls.algo_name


@pytest.mark.parametrize("n", [3, 7])
def test_mixer_is_monotonic_and_ignores_bound_robots(n):
    th.manual_seed(0)
    obs = th.as_tensor(tiny_env(n=n).reset())[None].repeat(5, 1, 1)
    mixer = MonotonicMixer(obs.shape[-1])
    for p in mixer.parameters():  # weights far from their initial range
        th.nn.init.normal_(p, std=1.0)
    free = th.ones(5, n)
    free[:, 0] = 0.0  # robot 0 is bound
    q = th.randn(5, n, requires_grad=True)
    total = mixer(q, obs, free)
    assert total.shape == (5,)
    (gradient,) = th.autograd.grad(total.sum(), q)  # swarm steps are independent: dQ_tot_b/dq_bi
    assert th.all(gradient[:, 1:] >= 0) and th.any(gradient[:, 1:] > 0)
    assert th.all(gradient[:, 0] == 0)


@pytest.mark.parametrize("cls", ALGOS)
@pytest.mark.parametrize("q_arch", ["per_task", "mlp"])
def test_q_of_given_actions_is_the_full_q_at_those_actions(cls, q_arch):
    env = tiny_env(n=5, m=3)
    model = cls("MlpPolicy", env, seed=0, **{**TINY, "policy_kwargs": {"hidden": 32, "q_arch": q_arch}})
    obs = th.as_tensor(env.reset())[None]
    actions = th.randint(0, 3, (1, 5))
    with th.no_grad():
        full = model.policy.q_net(obs)
        th.testing.assert_close(model.policy.q_net(obs, actions=actions),
                                full.gather(-1, actions[..., None])[..., 0])


@pytest.mark.parametrize("cls", ALGOS)
def test_double_q_and_summed_input_layer_equal_the_plain_networks(cls):
    env = tiny_env(n=7, m=3)
    model = cls("MlpPolicy", env, seed=0, **TINY)
    obs = th.as_tensor(env.reset())[None].repeat(300, 1, 1)  # in slices of SCORE_ROWS rows
    policy, q_net = model.policy, model.policy.q_net
    with th.no_grad():
        greedy = masked_q(policy.view, obs, q_net(obs)).argmax(-1)
        th.testing.assert_close(policy.double_q(obs), policy.q_net_target(obs, actions=greedy))
        if cls is LINDA_QMIX:  # the awareness term of the input layer, once per robot
            _, mean, _, valid = q_net.awareness(obs)
            extra = (mean * valid[..., None]).flatten(-2)
            inputs = policy.view.per_task(obs)
            plain = q_net.q.net(th.cat([inputs, extra[..., None, :].expand(*inputs.shape[:-1], -1)], -1))
            th.testing.assert_close(q_net(obs), plain[..., 0])


@pytest.mark.parametrize("cls", ALGOS)
def test_save_load_same_actions_and_other_n(cls, tmp_path):
    env = tiny_env(n=3)
    model = cls("MlpPolicy", env, seed=0, **TINY)
    model.learn(150)
    obs = env.reset()
    before, _ = model.predict(obs, deterministic=True)
    path = tmp_path / "model.zip"
    model.save(path)
    assert read_metadata(path)["algo"] == cls.algo_name
    loaded = ALGORITHMS[read_metadata(path)["algo"]].cls.load(path, env=tiny_env(n=3))
    after, _ = loaded.predict(obs, deterministic=True)
    np.testing.assert_array_equal(before, after)
    assert loaded.exploration_rate == model.exploration_rate
    model.save_replay_buffer(tmp_path / "buffer.pkl")
    loaded.load_replay_buffer(tmp_path / "buffer.pkl")
    assert loaded.replay_buffer.pos == model.replay_buffer.pos
    # trained at N=3, it acts and keeps training at N=7 (mixer and awareness do not grow with N)
    bigger_env = tiny_env(n=7, seed=1)
    bigger = cls.load(path, env=bigger_env)
    assert bigger.n_robots == 7 and bigger.n_envs == 7
    actions, _ = bigger.predict(bigger_env.reset(), deterministic=True)
    assert actions.shape == (7,)
    bigger.learn(200, reset_num_timesteps=False)
    assert bigger.replay_buffer.n_robots == 7 and bigger._n_updates > model._n_updates


@pytest.mark.parametrize("cls", ALGOS)
def test_padded_task_slots_are_never_chosen(cls):
    env = tiny_env(n=4, m=2, max_tasks=4)
    model = cls("MlpPolicy", env, seed=0, **{**TINY, "policy_kwargs": {"hidden": 32, "q_arch": "mlp"}})
    with th.no_grad():  # make the padded slots the most attractive ones
        model.policy.q_net_target.load_state_dict(model.policy.q_net.state_dict())
        net = model.policy.q_net if cls is QMIX else model.policy.q_net.q
        net.net.out.bias[2:].fill_(50.0)
    model.learn(200)
    stored = model.replay_buffer.actions[:model.replay_buffer.pos]
    assert stored.max() < 2
    actions, _ = model.predict(env.reset(), deterministic=True)
    assert actions.max() < 2


@pytest.mark.parametrize("cls", ALGOS)
def test_mismatched_env_is_refused(cls, tmp_path):
    model = cls("MlpPolicy", tiny_env(), seed=0, **TINY)
    path = tmp_path / "model.zip"
    model.save(path)
    with pytest.raises(ModelMismatchError, match="max_tasks: model 2, env 3"):
        cls.load(path, env=tiny_env(m=2, max_tasks=3))
    with pytest.raises(ValueError, match="action_type='discrete'"):
        cls.load(path, env=tiny_env(action_type="continuous"))
    with pytest.raises(ValueError, match="action_type='discrete'"):
        cls("MlpPolicy", tiny_env(action_type="continuous"))
    with pytest.raises(ValueError, match="exploration"):
        cls("MlpPolicy", tiny_env(), exploration_initial_eps=0.1, exploration_final_eps=0.5)


def test_linda_neighbour_slots_are_the_worlds_neighbours():
    env = tiny_env(n=9, alpha=3)
    model = LINDA_QMIX("MlpPolicy", env, seed=0, **TINY)
    obs = th.as_tensor(env.reset())[None]
    world_neighbors, _ = env.unwrapped.worlds()[0].neighbors()
    np.testing.assert_array_equal(neighbor_indices(model.policy.view, obs)[0].numpy(),
                                  world_neighbors)
    q, kl = model.policy.training_q(obs, th.zeros(1, 9, dtype=th.long), model.view.free(obs))
    assert q.shape == (1, 9) and kl.item() >= 0.0
    with pytest.raises(ValueError, match="alpha >= 1"):
        LINDA_QMIX("MlpPolicy", tiny_env(alpha=0))


@pytest.mark.parametrize("algo", ["qmix", "linda_qmix"])
def test_yaml_trains_through_the_launcher(algo, tmp_path):
    from sb3_swarm.train import train

    result = train(["--algo", algo, "--env", "N30-M5", "--conf", f"zoo_configs/{algo}.yml",
                    "-n", "300", "--seed", "0", "-f", str(tmp_path), "--eval-freq", "0",
                    "--verbose", "0", "-params", "learning_starts:60", "batch_size:4",
                    "--env-kwargs", "max_cycles:20"])
    assert result.model_path.is_file()
    meta = read_metadata(result.model_path)
    assert meta["algo"] == algo and meta["reward_mode"] == "utility"
    loaded = ALGORITHMS[algo].cls.load(result.model_path)
    assert loaded._n_updates > 0
    rc = cli_main(["evaluate", "--env", "N30-M5", "--env-kwargs", "max_cycles:20", "--methods",
                   str(result.model_path), "--scenarios", "1", "--first-seed", "90000",
                   "--out", str(tmp_path / "eval")])
    assert rc == 0 and (tmp_path / "eval" / "summary.csv").is_file()


def test_batch_norm_statistics_reach_the_target_network():
    kwargs = {**TINY, "target_update_interval": 4,
              "policy_kwargs": {"hidden": 32, "normalization": "batch"}}
    model = QMIX("MlpPolicy", tiny_env(), seed=0, **kwargs)
    model.learn(200)
    model._on_step()  # a target update (every VecEnv step here)
    online, target = model.policy.q_net.net.norms[0], model.policy.q_net_target.net.norms[0]
    assert not th.all(online.running_mean == 0)
    assert th.equal(online.running_mean, target.running_mean)


def short_training_model(cls, seed, fields):
    """``cls`` after 3,000 timesteps (learning rate 1e-3) on ``fields`` with two swarms,
    environment and model seeded with ``seed``."""
    env = make_swarm_vec_env(**fields, seed=seed, n_swarms=2, action_type="discrete",
                             reward_mode="utility", phi3=0.0)
    model = cls("MlpPolicy", env, learning_starts=600, batch_size=16, seed=seed, n_steps=10, tau=0.01,
                target_update_interval=1, learning_rate=1e-3, policy_kwargs={"hidden": 32})
    model.learn(3000)
    return model


@pytest.mark.parametrize("cls", ALGOS)
def test_short_training_beats_random_on_fixed_seeds(cls):
    """Behaviour over five seeds, not timing: N6-M2 in a 300 m field (so that every task is
    reachable within 40 steps), 3,000 timesteps a seed at learning rate 1e-3 (at the default
    5e-4 LINDA_QMIX's mean was only 0.28 above its untrained models'), NATU on 20 validation
    scenarios, where random gets -0.946 and greedy 0.290. Per seed 0-4 on an AMD EPYC:
    QMIX with AVX2 kernels (its own, and ATEN_CPU_CAPABILITY=avx2) 0.181, 0.063, 0.183, -0.277,
    0.202 (mean 0.070), with ATEN_CPU_CAPABILITY=default 0.181, 0.081, 0.183, -0.263, 0.202 (mean
    0.077), untrained -0.931, -0.975, -0.587, -0.413, 0.072 (mean -0.567); LINDA_QMIX with AVX2
    -0.207, 0.043, -0.062, -0.008, -0.078 (mean -0.062), with default -0.201, 0.071, -0.073,
    -0.008, -0.090 (mean -0.060), untrained -0.519, -0.125, -0.301, -1.155, -0.379 (mean -0.496).
    So: the mean over the five beats random by 0.65 and every seed beats it by 0.3 (the smallest
    figures above: a mean 0.884 over random, a seed 0.669 over it); the untrained models of both
    fail both (means 0.379 and 0.450 over random, worst seeds below it)."""
    fields = {"n_robots": 6, "n_tasks": 2, "max_cycles": 40, "field_size": 300.0}
    models = [short_training_model(cls, seed, fields) for seed in range(5)]
    methods = [(f"seed {seed}", ModelPolicy(model, model.swarm_metadata))
               for seed, model in enumerate(models)]
    _, summary = evaluate_methods([*methods, "random"], make_config(**fields, action_type="discrete"),
                                  n_scenarios=20, first_seed=90000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    trained, random = np.array([natu[name] for name, _ in methods]), natu["random"]
    assert trained.mean() > random + 0.65 and trained.min() > random + 0.3, natu


def test_update_benchmark_rows():
    from sb3_swarm.bench.train_speed import run_qmix_benchmark

    rows = run_qmix_benchmark(sizes=(6, 12), repeats=1, batch_size=4)
    assert [(r["algo"], r["n_robots"]) for r in rows] == [
        ("qmix", 6), ("qmix", 12), ("linda_qmix", 6), ("linda_qmix", 12)]
    assert all(r["grad_step_s"] > 0 and r["growth_vs_smallest"] > 0 for r in rows)
    assert [r["n_ratio"] for r in rows] == [1.0, 2.0, 1.0, 2.0]
    assert rows[0]["ratio_vs_qmix"] == 1.0 and rows[3]["ratio_vs_qmix"] > 0
