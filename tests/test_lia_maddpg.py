import json
import zipfile

import numpy as np
import pytest
import torch as th
from torch.nn import functional as F

from sb3_swarm.envs import make_config, make_swarm_vec_env
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods
from sb3_swarm.lia import nearest_robots, pairwise_distances
from sb3_swarm.lia_maddpg import LIA_MADDPG, JointReplayBuffer
from sb3_swarm.storage.metadata import ModelMismatchError


def small_env(n=6, m=3, seed=0, **kwargs):
    return make_swarm_vec_env(**{"n_robots": n, "n_tasks": m, "seed": seed, "max_cycles": 40,
                                 **kwargs})


def filled_model(n_fill=120, **kwargs):
    """A model whose buffer holds ``n_fill`` timesteps of uniform scores, not yet trained."""
    model = LIA_MADDPG("MlpPolicy", small_env(), learning_starts=10 * n_fill, batch_size=16, seed=0,
                       policy_kwargs={"hidden": 32}, **kwargs)
    model.learn(n_fill)
    assert model._n_updates == 0
    return model


def fixed_batch_td(model, data):
    """Mean squared TD error of the critic on ``data`` (free robots)."""
    with th.no_grad():
        obs = data.observations
        actions = model._effective_actions(obs, data.actions)
        target = model._target_q(data, actions)
        q = model.critic(obs, actions)
        free = model.view.free(obs).float()
        return float(((q - target).pow(2) * free).sum() / free.sum())


@pytest.mark.parametrize("critic_input", ["lia", "global_mean", "joint", "none"])
def test_each_critic_input_fits_its_td_targets(critic_input):
    model = filled_model(critic_input=critic_input)
    th.manual_seed(0)
    data = model.replay_buffer.sample(32)
    before = fixed_batch_td(model, data)
    model.train(gradient_steps=60, batch_size=16)
    assert model._n_updates == 60
    assert fixed_batch_td(model, data) < 0.7 * before, critic_input


def test_expected_actor_update_and_bad_options():
    expected = filled_model(actor_update="expected", gumbel_temperature=0.3)
    actor = [p.detach().clone() for p in expected.actor.parameters()]
    expected.train(gradient_steps=5, batch_size=8)
    assert any(not th.equal(a, p) for a, p in zip(actor, expected.actor.parameters()))
    with pytest.raises(ValueError, match="actor_update"):
        LIA_MADDPG("MlpPolicy", small_env(), actor_update="sometimes")
    with pytest.raises(ValueError, match="critic_input"):
        LIA_MADDPG("MlpPolicy", small_env(), critic_input="everything")
    with pytest.raises(ValueError, match="critic_competition"):
        LIA_MADDPG("MlpPolicy", small_env(), critic_input="none", critic_competition=True)


@pytest.mark.parametrize("actor_update", ["gumbel", "expected"])
def test_actor_update_climbs_the_critic(actor_update):
    """With the critic frozen (learning rate 0), actor updates move the actor's choices most of
    the way to the critic's best task (the straight-through Gumbel-softmax is the paper's, eq. 20)."""
    model = filled_model(actor_update=actor_update, learning_rate=0.0, gumbel_temperature=0.3)
    th.manual_seed(0)
    data = model.replay_buffer.sample(64)
    obs, free = data.observations, model.view.free(data.observations).float()
    stored, t = model._effective_actions(obs, data.actions), model.view.max_tasks

    def q_of(rows):
        """(B, N) Q of robot i on rows[i], the others on their stored tasks."""
        rows = th.where(free > 0, rows, stored)
        with th.no_grad():
            return model.critic.score(model.critic.encode(obs, stored), rows[..., None])[..., 0]

    def gap():
        every = th.stack([q_of(th.full_like(stored, task)) for task in range(t)], -1)
        best = (every.max(-1).values * free).sum() / free.sum()
        return float(best - (q_of(model.actor.logits(obs).argmax(-1)) * free).sum() / free.sum())

    before = gap()
    model.train(gradient_steps=40, batch_size=16)
    assert before > 0 and gap() < 0.4 * before, (actor_update, before, gap())


def test_prioritized_replay_follows_td_errors():
    model = filled_model(prioritized_replay=True)
    buffer = model.replay_buffer
    assert np.all(buffer.priorities[:buffer.pos] == 1.0)  # new entries get the top priority
    model.train(gradient_steps=20, batch_size=16)
    stored = buffer.priorities[:buffer.pos].ravel()
    assert len(np.unique(stored)) > 2, "sampled entries carry their TD errors"
    buffer.priorities[:buffer.pos] = 0.01
    buffer.priorities[5, 0] = 1.0  # (1 / 0.01) ** priority_alpha = 16 times as likely as another
    np.random.seed(0)
    sample = buffer.sample(256)
    hot = sample.indices == 5 * buffer.n_copies
    assert 0.3 < hot.mean() < 0.6, hot.mean()  # 16 / (16 + 18 others) = 0.47; uniform: 1 / 19
    assert th.all(sample.weights[hot] < sample.weights[~hot].min()), "importance weights"


# ---------------------------------------------------------------- the critic's context (eq. 14-17)
POSITIONS = [(0.10, 0.10), (0.12, 0.10), (0.10, 0.13), (0.80, 0.80), (0.85, 0.80), (0.80, 0.85),
             (0.90, 0.90), (0.70, 0.90)]
ACTIONS = [0, 1, 1, 2, 2, 2, 2, 2]  # robot 0 on task 0; its two nearest (1, 2) on task 1


def critic_q(critic, obs, actions):
    """(N,) Q of every robot of one swarm step with ``actions``."""
    actions = th.as_tensor([actions])
    with th.no_grad():
        return critic(obs, actions)[0]


def swarm_step_critic(critic_input, **options):
    """A fresh critic and one swarm step of 8 free robots at ``POSITIONS`` (lia_alpha = 2)."""
    obs = th.as_tensor(small_env(n=8, m=3).reset(), dtype=th.float32)[None]
    obs[0, :, 0:2] = th.tensor(POSITIONS)
    obs[0, :, 5] = 1.0
    th.manual_seed(0)
    options = {"policy_kwargs": {"hidden": 32}, **options}
    model = LIA_MADDPG("MlpPolicy", small_env(n=8, m=3), critic_input=critic_input, lia_alpha=2,
                       seed=0, **options)
    model.critic.train(False)
    return model.critic, obs


def changed(critic, obs, robot, task):
    """How much robot 0's Q moves when ``robot`` switches to ``task``."""
    actions = list(ACTIONS)
    before = critic_q(critic, obs, actions)[0]
    actions[robot] = task
    return float((critic_q(critic, obs, actions)[0] - before).abs())


@pytest.mark.parametrize("options", [{"critic_task_features": False, "critic_competition": False},
                                     {}, {"policy_kwargs": {"normalization": "batch", "hidden": 32}}])
def test_lia_critic_reads_related_robots_actions_only(options):
    critic, obs = swarm_step_critic("lia", **options)
    assert changed(critic, obs, robot=1, task=2) > 1e-4, "a near neighbour's action is in phi_0(a)"
    assert changed(critic, obs, robot=5, task=1) < 1e-6, "a far robot on another task is not related"
    assert changed(critic, obs, robot=5, task=0) > 1e-4, "a far robot on robot 0's task is related"


def test_actor_update_replaces_only_robot_is_action():
    """Discrete MADDPG: robot i's Q with a new action a_i (its related set follows a_i) and the
    others' stored actions, for every robot at once."""
    critic, obs = swarm_step_critic("lia")
    stored = th.as_tensor([ACTIONS])
    rows = th.full_like(stored, 2)  # every robot evaluated on task 2, the far robots' task
    with th.no_grad():
        q_rows = critic.score(critic.encode(obs, stored), rows[..., None])[0, :, 0]
    swapped = list(ACTIONS)
    swapped[0] = 2
    assert th.allclose(q_rows[0], critic_q(critic, obs, swapped)[0])
    assert not th.allclose(q_rows[0], critic_q(critic, obs, ACTIONS)[0])


def test_joint_and_independent_critics_read_every_action_or_none():
    joint, obs = swarm_step_critic("joint")
    assert changed(joint, obs, robot=5, task=1) > 1e-4
    independent, obs = swarm_step_critic("none")
    assert max(changed(independent, obs, robot=r, task=t) for r, t in ((1, 2), (5, 1), (5, 0))) == 0


def without_critic_options(path, out):
    """A copy of a LIA_MADDPG zip as saved before the critic options: without their keys."""
    with zipfile.ZipFile(path) as source, zipfile.ZipFile(out, "w") as target:
        for item in source.infolist():
            content = source.read(item.filename)
            if item.filename == "data":
                data = json.loads(content)
                for where in (data, data["policy_kwargs"]):
                    del where["critic_task_features"], where["critic_competition"]
                content = json.dumps(data).encode()
            target.writestr(item, content)
    return out


def test_critic_options_shape_the_inputs_and_old_models_keep_theirs(tmp_path):
    paper, _ = swarm_step_critic("lia", critic_task_features=False, critic_competition=False)
    project, _ = swarm_step_critic("lia")
    extras = paper.view.per_task_input - 6  # the chosen task's features
    assert project.q_net.inp.in_features == paper.q_net.inp.in_features + extras + 1
    joint_on, _ = swarm_step_critic("joint", critic_competition=True)
    joint, _ = swarm_step_critic("joint")
    assert joint_on.q_net.inp.in_features == joint.q_net.inp.in_features + 1
    env = small_env()
    model = LIA_MADDPG("MlpPolicy", env, critic_task_features=False, critic_competition=False,
                       policy_kwargs={"hidden": 32})
    model.save(tmp_path / "paper.zip")
    loaded = LIA_MADDPG.load(tmp_path / "paper.zip", env=small_env())
    assert not loaded.critic.task_features and not loaded.critic.use_competition
    project = LIA_MADDPG("MlpPolicy", env, policy_kwargs={"hidden": 32}, seed=0)
    project.save(tmp_path / "project.zip")
    old = LIA_MADDPG.load(without_critic_options(tmp_path / "project.zip", tmp_path / "old.zip"),
                          env=small_env())
    assert old.critic.task_features and old.critic.use_competition
    obs = th.as_tensor(env.reset())[None]
    actions = th.zeros(1, 6, dtype=th.long)
    with th.no_grad():
        for critic in (project.critic, old.critic):
            critic.train(False)
        q = [c(obs, actions) for c in (project.critic, old.critic)]
    assert th.equal(*q), "an old zip's critic computes what it did"


def test_the_papers_configuration_trains_from_the_launcher(tmp_path):
    """zoo_configs/lia_maddpg_paper.yml: the paper's sections 3-4 (its N30-M5 entry on a tiny swarm)."""
    import yaml

    from sb3_swarm.train import train

    entry = yaml.safe_load(open("zoo_configs/lia_maddpg_paper.yml"))["N30-M5"]
    conf = tmp_path / "paper.yml"
    conf.write_text(yaml.safe_dump({"N8-M2": entry}))
    result = train(["--algo", "lia_maddpg", "--env", "N8-M2", "--conf", str(conf), "-n", "320",
                    "-f", str(tmp_path / "logs"), "--seed", "0", "--eval-freq", "320",
                    "--eval-episodes", "1", "--verbose", "0", "--env-kwargs", "max_cycles:20",
                    "-params", "learning_starts:80", "batch_size:8", "buffer_size:4000"])
    model = result.model
    assert model._n_updates > 0 and model.swarm_metadata["reward_mode"] == "paper"
    assert not model.critic.task_features and not model.critic.use_competition
    assert model.critic.critic_input == "lia"
    assert model.actor.arch == "mlp" and isinstance(model.critic.q_net.norms[0], th.nn.BatchNorm1d)
    assert (model.actor_update, model.n_steps, model.batch_size) == ("gumbel", 1, 8)
    assert model.prioritized_replay and model.gamma == 0.95 and model.tau == 0.01


def test_critic_target_uses_the_next_steps_related_sets():
    """Eq. 18: G' at t+1 on phi_i^{t+1}, from the next positions and the target actor's next
    actions, never the stored step's (docs/design.md §4)."""
    model = filled_model()
    data = model.replay_buffer.sample(16)
    seen = []
    original = model.critic_target.encode

    def encode(obs, actions, *args, **kwargs):
        batch = original(obs, actions, *args, **kwargs)
        seen.append((obs, actions, batch.geometry))
        return batch

    model.critic_target.encode = encode
    actions = model._effective_actions(data.observations, data.actions)
    target = model._target_q(data, actions)
    obs, next_actions, geometry = seen[0]
    next_obs = data.next_observations
    assert th.equal(obs, next_obs)
    assert th.allclose(geometry.distances, pairwise_distances(model.view.positions(next_obs)))
    assert not th.allclose(geometry.distances, pairwise_distances(model.view.positions(data.observations)))
    assert th.equal(geometry.nearest, nearest_robots(geometry.distances, model.critic.lia_alpha))
    assert th.equal(next_actions, model._effective_actions(next_obs, model.actor_target(next_obs)))
    moved = data._replace(observations=data.observations.flip(1))  # the stored step, shuffled
    assert th.equal(model._target_q(moved, actions.flip(1)), target), "the target reads t+1 only"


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
    scores, _ = fewer_tasks.predict(small_env(n=4, m=2, max_tasks=3).reset(), deterministic=True)
    assert scores.shape == (4, 3) and np.all(scores[:, 2] == -1.0), "the padded slot is never chosen"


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


def short_training_utility(seed: int, config) -> tuple[float, float]:
    """Mean validation utility (30 scenarios) of LIA_MADDPG after 30,000 timesteps on ``config``
    with training seed ``seed``, and greedy's on the same scenarios."""
    env = make_swarm_vec_env(n_robots=8, n_tasks=2, max_cycles=80, seed=seed, reward_mode="utility",
                             phi3=0.0)
    model = LIA_MADDPG("MlpPolicy", env, learning_starts=160, batch_size=16, seed=seed, gamma=1.0,
                       n_steps=25, actor_update="expected", gumbel_temperature=0.3,
                       policy_kwargs={"hidden": 64})
    model.learn(30_000)
    _, summary = evaluate_methods([("lia", ModelPolicy(model, model.swarm_metadata))], config,
                                  n_scenarios=30, first_seed=90000)
    utility = {row["method"]: row["utility_mean"] for row in summary}
    return utility["lia"], utility["greedy"]


def test_short_training_beats_greedy_where_capacity_binds():
    """Behaviour over five seeds, not timing: N8-M2 (capacity 4, so robots must split), 30,000
    timesteps a seed (about 25 CPU-seconds each). On these 30 validation scenarios greedy's mean
    utility is 0.415, greedy_utility's 0.53, local_auction's 0.82; always task 0 gets -1.50, the
    nearest task -0.01. A seed either learns to split or stays near greedy's level, and which
    seeds do changes with the CPU's kernels. Measured per seed 0-4 on an AMD EPYC (the critic on
    whole observations): AVX2 kernels (its own) 0.490, 0.692, 0.619, 0.550, 0.610 (mean 0.592);
    ATEN_CPU_CAPABILITY=default 0.462, 0.586, 0.414, 0.581, 0.610 (mean 0.531). So: the mean
    over the five beats greedy, the best seed beats it by 0.1 and every seed beats the trivial
    policies by 0.3 (the smallest figures above: a mean 0.12 over greedy, a best seed 0.20 over
    it, a worst seed 0.11 over 0.3)."""
    config = make_config(n_robots=8, n_tasks=2, max_cycles=80)
    results = [short_training_utility(seed, config) for seed in range(5)]
    utilities, greedy = np.array([r[0] for r in results]), results[0][1]
    assert utilities.mean() > greedy and utilities.max() > greedy + 0.1 and utilities.min() > 0.3, \
        (utilities, greedy)


def test_closer_competitors_leave_out_robots_within_binding_distance():
    """A neighbour heading for the task and closer to it than me counts as a competitor unless
    it is within the world's binding distance of it (then it is bound there, or about to be)."""
    from sb3_swarm.common.observation import ObservationView, bind_distance_of

    config = make_config(n_robots=2, n_tasks=1, alpha=1, max_cycles=5, d_bind=60.0)
    obs = th.zeros(6 + 1 + 11 + 1 * (4 + 1 + 2))  # layout v2, one task, one neighbour
    view = ObservationView(1, 1, obs.shape[0], bind_distance_of(config))
    obs[view.tasks_start + 6] = 0.2  # the task is 0.2 (200 m) from me, at (0.2, 0)
    obs[view.tasks_start] = 0.2
    obs[view.tasks_start + 10] = 1.0  # valid
    neighbour = view.neighbors_start
    obs[neighbour:neighbour + 2] = th.tensor([0.155, 0.0])  # 45 m from the task
    obs[neighbour + 4] = 1.0  # it last chose the task
    obs[neighbour + 6] = 1.0  # valid neighbour
    closer = view.per_task(obs[None])[0, 0, -1]
    assert closer == 0.0, "45 m is within d_bind = 60 m: bound there, no competitor"
    default = ObservationView(1, 1, obs.shape[0])  # 30 m
    assert default.per_task(obs[None])[0, 0, -1] == 1.0


def test_expected_update_adds_the_entropy_bonus():
    """``entropy_coefficient`` adds c times the entropy of softmax(logits / temperature)."""
    model = filled_model(actor_update="expected", gumbel_temperature=0.5)
    data = model.replay_buffer.sample(8)
    obs = data.observations
    actions = model._effective_actions(obs, data.actions)
    free = model.view.free(obs)
    with th.no_grad():
        logits = model.actor.logits(obs[free])
        batch = model.critic.encode(obs, actions)
        model.entropy_coefficient = 0.0
        plain = model._expected_q(batch, logits, free)
        model.entropy_coefficient = 0.5
        bonus = model._expected_q(batch, logits, free)
    probs = th.softmax(logits / 0.5, -1)
    entropy = -(probs * th.log(probs.clamp_min(1e-8))).sum(-1)
    assert entropy.min() > 0
    assert th.allclose(bonus - plain, 0.5 * entropy, atol=1e-5)


def reference_q(critic, obs, stored, rows):
    """(B, N) Q of robot i on ``rows[i]``, the others on ``stored``, the slow way: the critic's
    network on its whole concatenated input, the context built robot by robot."""
    from sb3_swarm.lia import aggregate, lia_weights, mean_weights, related_set

    t, (batch, n) = critic.view.max_tasks, stored.shape
    values = th.cat([obs, F.one_hot(stored, t).float()], -1)
    parts = [obs, F.one_hot(rows, t).float()]
    if critic.task_features:
        tasks = critic.view.task_part(critic.view.per_task(obs))
        parts.append(tasks.gather(2, rows[..., None, None].expand(-1, -1, 1, tasks.shape[-1]))[:, :, 0])
    if critic.critic_input == "lia":
        distances = pairwise_distances(critic.view.positions(obs))
        weights = lia_weights(distances, related_set(distances, stored, critic.lia_alpha, rows),
                              critic.lia_beta, critic.min_distance)
        parts.append(aggregate(weights, values))
    elif critic.critic_input == "global_mean":
        parts.append(aggregate(mean_weights(batch, n), values))
    elif critic.critic_input == "joint":
        embeddings = []
        for robot in range(n):  # robot i's own action replaced in the joint input
            joint = values.clone()
            joint[:, robot, obs.shape[-1]:] = F.one_hot(rows[:, robot], t).float()
            embeddings.append(critic.joint_embed(joint.reshape(batch, -1)))
        parts.append(th.stack(embeddings, 1))
    if critic.use_competition:
        distance = critic.view.task_distances(obs)  # (B, N, T)
        theirs = distance.gather(2, rows[:, None, :].expand(-1, n, -1)).transpose(1, 2)  # [b, i, k]
        mine = distance.gather(2, rows[..., None])
        rivals = (rows[:, :, None] == stored[:, None, :]) & critic.view.free(obs)[:, None, :]
        parts.append((rivals & (theirs < mine)).sum(-1, keepdim=True).float() / 10.0)
    return critic.q_net(th.cat(parts, -1))[..., 0]


@pytest.mark.parametrize("options", [
    {}, {"critic_task_features": False, "critic_competition": False},
    {"critic_input": "global_mean"}, {"critic_input": "joint"},
    {"critic_input": "joint", "critic_competition": True}, {"critic_input": "none"}])
def test_the_critic_sums_its_input_layer_as_the_whole_network_would(options):
    """The critic computes its input layer as a sum of terms, the observation's once per batch
    (LIACritic.score): every candidate's Q must be the network's on the concatenated input."""
    model = filled_model(lia_alpha=2, **options)  # 2 of 5 others near: the related set depends on a_i
    critic = model.critic.train(False)
    th.manual_seed(1)
    data = model.replay_buffer.sample(6)
    obs, stored = data.observations, model._effective_actions(data.observations, data.actions)
    assert (~model.view.free(obs)).any() and model.view.free(obs).any()
    candidates = th.randint(0, model.view.max_tasks, (*stored.shape, 3))
    with th.no_grad():
        batch = critic.encode(obs, stored)
        q = critic.score(batch, candidates)
        want = th.stack([reference_q(critic, obs, stored, candidates[..., k]) for k in range(3)], -1)
        assert th.allclose(q, want, atol=1e-5), (q - want).abs().max()
        free = model.view.free(obs)
        assert th.allclose(critic.score(batch, candidates, where=free), q[free], atol=1e-6)
        assert th.allclose(critic(obs, stored), reference_q(critic, obs, stored, stored), atol=1e-5)


def test_teacher_kl_keeps_the_actor_near_its_first_copy_and_is_saved(tmp_path):
    """Kickstarting: with ``teacher_kl`` the actor loss adds KL(teacher || actor), the teacher
    being the actor at its first update; the actor then drifts less from it, and a saved
    model keeps its teacher."""
    def drift(**kwargs):
        model = filled_model(actor_update="expected", gumbel_temperature=0.3, **kwargs)
        start = [p.detach().clone() for p in model.actor.parameters()]
        model.train(gradient_steps=60, batch_size=16)
        moved = sum(float((p.detach() - s).pow(2).sum()) for p, s in zip(model.actor.parameters(), start))
        return model, moved

    plain, free_drift = drift()
    assert plain.teacher is None
    kept, kept_drift = drift(teacher_kl=50.0)
    assert kept.teacher is not None and kept.teacher_start == kept.num_timesteps
    assert kept_drift < 0.5 * free_drift, (kept_drift, free_drift)
    data = kept.replay_buffer.sample(8)
    free = kept.view.free(data.observations)
    obs, per_task = data.observations, kept.view.per_task(data.observations)
    with th.no_grad():
        teacher_logits = kept.teacher.logits(obs, per_task, where=free)
        assert kept._teacher_kl(obs, per_task, teacher_logits, free).abs() < 1e-6
        assert kept._teacher_kl(obs, per_task, kept.actor.logits(obs, per_task, where=free), free) > 0
    kept.save(tmp_path / "kept.zip")
    loaded = LIA_MADDPG.load(tmp_path / "kept.zip", env=small_env())
    assert loaded.teacher_start == kept.teacher_start
    for mine, theirs in zip(loaded.teacher.parameters(), kept.teacher.parameters()):
        assert th.equal(mine, theirs)
    decaying = filled_model(teacher_kl=2.0, teacher_kl_decay=1000)
    assert decaying._teacher_weight() == 2.0
    decaying.num_timesteps += 500
    assert decaying._teacher_weight() == 1.0
    with pytest.raises(ValueError, match="teacher_kl"):
        LIA_MADDPG("MlpPolicy", small_env(), teacher_kl=-1.0)
