"""DAgger from a teacher of the ladder (sb3_swarm.imitation.dagger) and the set-encoder actor."""

import numpy as np
import pytest
import torch as th

from sb3_swarm import LIA_MADDPG, make_swarm_vec_env
from sb3_swarm.common.observation import ObservationView
from sb3_swarm.common.torch_layers import SwarmActor
from sb3_swarm.envs import make_config
from sb3_swarm.envs.layout import observation_size
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import evaluate_methods
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.imitation.dagger import (
    ActorPolicy,
    DAggerConfig,
    agreement,
    bid_choices,
    collect,
    dagger,
    imitate,
)
from sb3_swarm.imitation.losses import contest_loss
from sb3_swarm.storage.metadata import config_for_model


def new_actor(config, arch="per_task", seed=0):
    th.manual_seed(seed)
    view = ObservationView(config.max_tasks, config.alpha, observation_size(config),
                           bind_distance=config.d_bind / config.field_size)
    return SwarmActor(view, observation_size(config), 64, 2, "layer", arch)


def dagger_student(seed, config):
    """A fresh actor (initialised with ``seed``) after 3 DAgger rounds of 6 episodes of the oracle
    (episodes and minibatch order from ``seed``), its agreement with the oracle on validation
    episodes 90000-90001 before and after, and the rounds' history."""
    actor = new_actor(config, seed=seed)
    before = agreement(actor, config, [90_000, 90_001])
    history = dagger(actor, [config], "oracle", DAggerConfig(rounds=3, episodes=6, epochs=4), seed=seed)
    return actor, before, agreement(actor, config, [90_000, 90_001]), history


def test_dagger_learns_the_teachers_choices():
    """Behaviour over five seeds, not timing: N20-M4, 3 rounds of 6 episodes a seed. Share of
    free robots choosing the oracle's task, on student-driven validation episodes, after DAgger
    per seed 0-4 on an AMD EPYC: AVX2 kernels (its own, and ATEN_CPU_CAPABILITY=avx2) 0.694,
    0.668, 0.680, 0.759, 0.788 (mean 0.718); ATEN_CPU_CAPABILITY=default 0.694, 0.685, 0.680,
    0.754, 0.788 (mean 0.720). The untrained actors (the baseline, the same on every kernel)
    agree on 0.341, 0.213, 0.170, 0.231, 0.139 (mean 0.219). So: the mean over the five above
    0.65, every seed above 0.6 and 0.3 above its own untrained actor (the smallest figures
    above: a mean 0.718, a seed 0.668, a gain 0.353 at seed 0); the untrained actors fail all
    three."""
    config = make_config(n_robots=20, n_tasks=4)
    results = [dagger_student(seed, config) for seed in range(5)]
    before, after = np.array([r[1] for r in results]), np.array([r[2] for r in results])
    history = results[0][3]
    assert [row["round"] for row in history] == [0, 1, 2]
    assert history[1]["samples"] > history[0]["samples"]
    assert after.mean() > 0.65 and after.min() > 0.6 and (after - before).min() > 0.3, (after, before)


def test_imitation_beats_greedy_utility_where_coordination_matters():
    """At N60-M10 a coordination-free policy (greedy_utility, or any near-task rule) loses to
    the oracle by 0.2 of the bound; a student of the oracle must recover part of that.
    Behaviour over five seeds, not timing: 3 DAgger rounds of 6 episodes a seed, NATU on 6
    validation scenarios, where greedy_utility gets 0.699 (greedy 0.488, random -1.616).
    Students per seed 0-4 on an AMD EPYC: AVX2 kernels (its own, and ATEN_CPU_CAPABILITY=avx2)
    0.745, 0.764, 0.737, 0.741, 0.742 (mean 0.746); ATEN_CPU_CAPABILITY=default 0.748, 0.768,
    0.737, 0.761, 0.744 (mean 0.752); the untrained actors -0.921, -0.523, -2.242, -0.780,
    -1.052. So: the mean over the five beats greedy_utility by 0.03 and every seed beats it (the
    smallest figures above: a mean 0.047 over it, a seed 0.038 over it)."""
    config = make_config(preset="N60-M10")
    students = [(f"seed {seed}", ActorPolicy(dagger_student(seed, config)[0])) for seed in range(5)]
    _, summary = evaluate_methods([*students, "greedy_utility"], config, n_scenarios=6,
                                  first_seed=90_000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    student, baseline = np.array([natu[name] for name, _ in students]), natu["greedy_utility"]
    assert student.mean() > baseline + 0.03 and student.min() > baseline, (student, baseline)


@pytest.mark.parametrize("protocol", ["cbaa", "price"])
def test_bid_rounds_let_the_learned_bid_auction_drive_the_students_episodes(protocol):
    """With ``bid_rounds`` the student-driven episode is the one its learned-bid auction drives
    (a hand-run loop of :func:`bid_choices` with the protocol), not the one its argmax drives;
    labels stay the teacher's."""
    model = LIA_MADDPG.load("policies/seeds/lia_maddpg-imitation-N60-M10.zip")
    config = config_for_model(model.swarm_metadata, make_config(n_robots=12, n_tasks=3))
    actor = model.policy.actor
    oracle = make_heuristic("oracle")
    by_bids = collect(actor, oracle, config, 5, teacher_drives=False, bid_rounds=3, bid_protocol=protocol)
    by_argmax = collect(actor, oracle, config, 5, teacher_drives=False)
    world = SwarmWorld(config)
    world.reset(5)
    oracle.reset(5)
    observations, labels = [], []
    while not world.done:
        observations.append(world.observe().copy())
        labels.append(oracle.act(world, None))
        world.step(bid_choices(actor, world, observations[-1], 3, protocol=protocol))
    assert np.array_equal(by_bids.observations, np.stack(observations))
    assert np.array_equal(by_bids.labels, np.stack(labels))
    assert by_bids.observations.shape != by_argmax.observations.shape or not np.array_equal(
        by_bids.observations, by_argmax.observations)


def test_contest_loss_asks_each_assignee_to_outbid_the_free_rivals_for_its_task():
    """Two swarm steps of 3 robots, 3 task slots (the last padded): the term is the mean over
    the free robots of -log softmax over the free robots of that step of their bids (row
    log-softmax of the logits) on the robot's label; bound robots are not rivals."""
    logits = th.tensor([[[2.0, 0.0, -float("inf")], [1.0, 1.5, -float("inf")], [9.0, 9.0, -float("inf")]],
                        [[0.0, 3.0, -float("inf")], [0.5, 0.0, -float("inf")], [0.0, 0.0, -float("inf")]]])
    free = th.tensor([[True, True, False], [True, True, True]])
    labels = th.tensor([[0, 1, 0], [1, 0, 1]])
    flat = logits[free].clone().requires_grad_(True)
    loss = contest_loss(flat, free, labels)
    bids = th.log_softmax(logits[..., :2], -1)
    expected = []
    for step, robot in free.nonzero().tolist():
        rivals = bids[step][free[step]]
        expected.append(-th.log_softmax(rivals[:, labels[step, robot]], 0)[free[step][:robot].sum()])
    assert th.allclose(loss, th.stack(expected).mean())
    loss.backward()
    # the assignee of task 0 in step 0 (robot 0) gains by bidding more on it; its rival (robot 1,
    # sent to task 1) gains the assignee's point by bidding less on task 0
    assert flat.grad[0, 0] < 0 and flat.grad[1, 0] > 0
    bound_changed = logits.clone()
    bound_changed[0, 2] = th.tensor([-5.0, 7.0, -float("inf")])
    assert th.allclose(contest_loss(bound_changed[free], free, labels), loss.detach())


def test_set_actor_sees_neighbours_relative_to_each_task():
    config = make_config(n_robots=12, n_tasks=3)
    actor = new_actor(config, arch="set")
    world = SwarmWorld(config)
    world.reset(0)
    world.step(np.zeros(12, dtype=np.int64))
    obs = th.as_tensor(world.observe().copy())
    features, valid = actor.view.neighbor_task(obs)
    assert features.shape == (12, 3, config.alpha, 8) and valid.all()
    # feature 2: neighbour k's previous target is task j; everyone went for task 0
    assert (features[:, 0, :, 2] == 1).all() and (features[:, 1:, :, 2] == 0).all()
    # the set encoder's summary changes when only the neighbours' previous targets change
    moved = obs.clone()
    start = actor.view.neighbors_start
    width = 4 + config.max_tasks + 2
    for k in range(config.alpha):
        moved[:, start + k * width + 4:start + k * width + 4 + 3] = th.tensor([0.0, 1.0, 0.0])
    with th.no_grad():
        assert not th.allclose(actor.neighbors(obs), actor.neighbors(moved))


def test_imitate_trains_a_models_actor_and_its_target():
    venv = make_swarm_vec_env(n_robots=12, n_tasks=3, seed=0)
    model = LIA_MADDPG("MlpPolicy", venv, learning_starts=0, seed=0,
                       policy_kwargs=dict(actor_arch="set"))
    before = [p.detach().clone() for p in model.actor.parameters()]
    history = imitate(model, rounds=1, episodes=2, epochs=1)
    assert history[0]["samples"] > 0
    changed = any(not th.equal(a, b) for a, b in zip(before, model.actor.parameters()))
    assert changed
    for mine, target in zip(model.actor.parameters(), model.actor_target.parameters()):
        assert th.equal(mine, target)


@pytest.mark.parametrize("field,value", [("rounds", 0), ("episodes", -1), ("epochs", 1.5),
                                         ("learning_rate", 0.0), ("bid_rounds", -1),
                                         ("contest_weight", -0.5), ("contest_weight", float("nan")),
                                         ("bid_protocol", "vickrey")])
def test_bad_dagger_settings_name_the_field(field, value):
    with pytest.raises(ValueError, match=field):
        DAggerConfig(**{field: value})


def test_unknown_teacher_is_refused():
    config = make_config(n_robots=8, n_tasks=2)
    with pytest.raises(ValueError, match="unknown heuristic"):
        dagger(new_actor(config), [config], "sage")


@pytest.mark.parametrize("algo", ["lia_maddpg", "lia_mappo"])
def test_actor_learning_starts_keeps_a_pretrained_actor_while_the_critic_learns(algo):
    from sb3_swarm.mappo import LIA_MAPPO

    def build(actor_learning_starts):
        if algo == "lia_maddpg":
            venv = make_swarm_vec_env(n_robots=8, n_tasks=2, seed=0)
            return LIA_MADDPG("MlpPolicy", venv, learning_starts=0, batch_size=4, seed=0,
                              actor_learning_starts=actor_learning_starts)
        venv = make_swarm_vec_env(n_robots=8, n_tasks=2, action_type="discrete", seed=0)
        return LIA_MAPPO("MlpPolicy", venv, n_steps=20, batch_size=64, n_epochs=2, seed=0,
                         actor_learning_starts=actor_learning_starts)

    def changed(before, module):
        return any(not th.equal(a, b) for a, b in zip(before, module.parameters()))

    for starts, actor_moves in [(10_000, False), (0, True)]:
        model = build(starts)
        critic = model.policy.critic if algo == "lia_maddpg" else model.policy.value_net
        actor_before = [p.detach().clone() for p in model.policy.actor.parameters()]
        critic_before = [p.detach().clone() for p in critic.parameters()]
        model.learn(320)
        assert changed(critic_before, critic)
        assert changed(actor_before, model.policy.actor) == actor_moves


def test_actor_learning_starts_is_validated():
    venv = make_swarm_vec_env(n_robots=8, n_tasks=2, seed=0)
    with pytest.raises(ValueError, match="actor_learning_starts"):
        LIA_MADDPG("MlpPolicy", venv, actor_learning_starts=-1)


IMITATION_YAML = """
N12-M3:
  policy: MlpPolicy
  n_timesteps: 240
  centralized_value: lia
  n_steps: 20
  batch_size: 64
  n_epochs: 1
  actor_learning_starts: 10000
  policy_kwargs: "dict(actor_arch='set')"
  imitation: {IMITATION}
  env_kwargs:
    reward_mode: utility
    phi3: 0.0
"""


def test_zoo_yaml_imitation_runs_before_rl(tmp_path, capsys):
    from sb3_swarm.cli import main
    from sb3_swarm.mappo import LIA_MAPPO

    conf = tmp_path / "lia_mappo.yml"
    conf.write_text(IMITATION_YAML.replace("{IMITATION}", "{teacher: oracle, rounds: 2, "
                                           "episodes: 4, epochs: 4}"))
    argv = ["train", "--algo", "lia_mappo", "--env", "N12-M3", "--conf", str(conf), "--seed", "0",
            "-f", str(tmp_path / "logs"), "--eval-freq", "100000"]
    assert main(argv) == 0
    assert "Imitation of oracle" in capsys.readouterr().out
    with np.load(next((tmp_path / "logs").rglob("evaluations.npz"))) as data:
        assert data["timesteps"][0] == 0  # the imitation policy is validated before RL
    model = LIA_MAPPO.load(next((tmp_path / "logs").rglob("N12-M3.zip")))
    assert model.imitation_history[-1]["samples"] > 0
    config = make_config(n_robots=12, n_tasks=3)
    fresh = new_actor(config, arch="set")
    assert agreement(model.policy.actor, config, [90_000]) > agreement(fresh, config, [90_000]) + 0.2


def refused_training(tmp_path, capsys, imitation: str) -> str:
    """What ``sb3-swarm train`` prints on stderr for ``IMITATION_YAML`` with ``imitation`` (the
    rest of the entry may follow it), after checking that it refused the yaml (exit code 2)."""
    from sb3_swarm.cli import main

    conf = tmp_path / "lia_mappo.yml"
    conf.write_text(IMITATION_YAML.replace("{IMITATION}", imitation))
    argv = ["train", "--algo", "lia_mappo", "--env", "N12-M3", "--conf", str(conf),
            "-f", str(tmp_path / "logs")]
    assert main(argv) == 2
    return capsys.readouterr().err.strip()


def test_zoo_yaml_bad_imitation_is_one_line(tmp_path, capsys):
    err = refused_training(tmp_path, capsys, "{teacher: oracle, round: 2}")
    assert "'round'" in err and "\n" not in err
