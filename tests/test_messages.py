"""Learned messages between neighbours (issue 22): neighbour identities from the observations,
the communicating actor, its SB3 policy and its DAgger training."""

import numpy as np
import pytest
import torch as th

from sb3_swarm import LIA_MADDPG, make_swarm_vec_env
from sb3_swarm.common.observation import ObservationView
from sb3_swarm.common.torch_layers import SwarmActor
from sb3_swarm.envs import make_config, parallel_env
from sb3_swarm.envs.layout import observation_size
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import evaluate_methods
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.imitation import warm_start_comm
from sb3_swarm.imitation.dagger import DAggerConfig, agreement, dagger

SCOPES = ["robot", "task", "price", "bids"]
#: Scopes with learned rounds of their own (``bids`` has only the consensus of the bids).
LEARNED_ROUNDS = ["robot", "task", "price"]


def view_of(config):
    return ObservationView(config.max_tasks, config.alpha, observation_size(config),
                           bind_distance=config.d_bind / config.field_size)


def comm_actor(config, rounds=2, scope="robot", seed=0):
    th.manual_seed(seed)
    return SwarmActor(view_of(config), observation_size(config), 32, 2, "layer", "comm",
                      comm_rounds=rounds, message_width=8, message_scope=scope)


def states(config, seed, steps=4):
    """Observations of ``steps`` successive states of a greedy_utility episode, and the
    world's own neighbour indices in each."""
    world, policy = SwarmWorld(config), make_heuristic("greedy_utility")
    world.reset(seed)
    out = []
    for _ in range(steps):
        out.append((th.as_tensor(world.observe().copy()), world.neighbors()[0].copy()))
        world.step(policy.act(world, None))
    return out


def test_neighbor_rows_recover_the_worlds_neighbours_in_one_swarm_and_in_copies():
    config = make_config(n_robots=40, n_tasks=4)
    view = view_of(config)
    first, second = states(config, 0), states(config, 1)
    for (obs, want), (other, other_want) in zip(first, second):
        assert np.array_equal(view.neighbor_rows(obs).numpy(), want)
        both = view.neighbor_rows(th.stack([obs, other])).numpy()  # (2, N, alpha)
        assert np.array_equal(both[0], want) and np.array_equal(both[1], other_want)
        # a VecEnv batch: two copies stacked copy-major in one (2N, obs_dim) batch
        stacked = view.neighbor_rows(th.cat([obs, other])).numpy()
        assert np.array_equal(stacked, np.concatenate([want, other_want + config.n_robots]))


def test_neighbor_rows_refuse_a_batch_that_is_not_whole_swarms():
    config = make_config(n_robots=20, n_tasks=3)
    obs, _ = states(config, 0, steps=1)[0]
    with pytest.raises(ValueError, match="not whole swarms.*pass every robot of each swarm copy"):
        view_of(config).neighbor_rows(obs[1:])


def test_neighbor_rows_tell_co_located_robots_apart_by_their_target():
    config = make_config(n_robots=12, n_tasks=3)
    world = SwarmWorld(config)
    world.reset(0)
    world.robot_pos[[1, 2]] = world.robot_pos[0]
    world.robot_target[:] = 0
    world.robot_target[2] = 1
    world._neighbors_cache = None
    rows = view_of(config).neighbor_rows(th.as_tensor(world.observe().copy())).numpy()
    want = world.neighbors()[0]
    # robots 0 and 1 are indistinguishable (same place, same target); 2 differs by its target
    assert np.array_equal(np.sort(rows, 1), np.sort(want, 1))
    assert np.array_equal(rows == 2, want == 2)


@pytest.mark.parametrize("arch", ["per_task", "set", "mlp", "comm"])
def test_logits_of_some_robots_are_theirs_in_the_whole_swarm(arch):
    """``logits(obs, where=free)`` (how training and DAgger ask for the free robots) gives the
    rows of the whole swarm's logits: a comm actor still hears the robots left out."""
    config = make_config(n_robots=24, n_tasks=4)
    th.manual_seed(0)
    actor = SwarmActor(view_of(config), observation_size(config), 32, 2, "layer", arch,
                       comm_rounds=2, message_width=8)
    obs = th.stack([states(config, 3)[k][0] for k in (1, 3)])  # two swarm steps
    free = th.rand(obs.shape[:2], generator=th.Generator().manual_seed(1)) < 0.4
    with th.no_grad():
        assert th.allclose(actor.logits(obs, where=free), actor.logits(obs)[free], atol=1e-6)


@pytest.mark.parametrize("scope", SCOPES)
def test_comm_actor_is_invariant_to_the_order_of_neighbour_slots(scope):
    config = make_config(n_robots=24, n_tasks=4)
    actor, view = comm_actor(config, scope=scope), view_of(config)
    obs, _ = states(config, 3)[2]
    width = view.layout.neighbor_width
    start = view.neighbors_start
    order = th.randperm(config.alpha, generator=th.Generator().manual_seed(0))
    shuffled = obs.clone()
    blocks = obs[:, start:start + config.alpha * width].reshape(-1, config.alpha, width)
    shuffled[:, start:start + config.alpha * width] = blocks[:, order].reshape(len(obs), -1)
    with th.no_grad():
        assert th.allclose(actor.logits(obs), actor.logits(shuffled), atol=1e-5)


@pytest.mark.parametrize("scope", SCOPES)
def test_messages_carry_what_only_a_neighbour_observes(scope):
    """Change robot j's private rewards (only j observes them): with K >= 1 the logits of a
    robot that observes j change; with K = 0 only j's own logits do, and with K = 1 only j's
    and its observers' (decentralized: nothing reaches a robot but its neighbours' messages)."""
    config = make_config(n_robots=24, n_tasks=4)
    view = view_of(config)
    obs, neighbours = states(config, 5)[1]
    j = int(neighbours[0, 0])
    changed = obs.clone()
    tasks = changed[j, view.tasks_start:view.neighbors_start].view(config.max_tasks, -1)
    tasks[:, view.task_feature("reward")] = th.tensor([0.9, 0.1, 0.5, 0.3])
    hears_j = th.as_tensor((neighbours == j).any(1))
    for rounds in (0, 1, 2):
        actor = comm_actor(config, rounds=rounds, scope=scope)
        with th.no_grad():
            moved = (actor.logits(obs) - actor.logits(changed)).abs().amax(-1) > 1e-6
        assert moved[j]
        if rounds == 0:
            assert moved.sum() == 1
        else:
            assert moved[hears_j].all()
            assert actor.messages.floats_sent(config.n_tasks) == rounds * 8 * (
                1 if scope == "robot" else config.n_tasks)
        if rounds == 1:
            assert not moved[~hears_j & (th.arange(config.n_robots) != j)].any()


def comm_model(n=12, m=3, n_swarms=1, scope="robot", policy_kwargs=None, **kwargs):
    venv = make_swarm_vec_env(n_robots=n, n_tasks=m, n_swarms=n_swarms, seed=0, max_cycles=30)
    policy_kwargs = policy_kwargs or dict(actor_arch="comm", comm_rounds=2, message_width=8,
                                          message_scope=scope)
    return LIA_MADDPG("MlpPolicy", venv, learning_starts=60, batch_size=4, seed=0,
                      policy_kwargs=policy_kwargs, **kwargs), venv


@pytest.mark.parametrize("scope", SCOPES)
def test_comm_model_predicts_on_vecenv_copies_trains_saves_and_loads(tmp_path, scope):
    model, venv = comm_model(n_swarms=2, scope=scope, teacher_kl=1.0)
    obs = venv.reset()
    actions, _ = model.predict(obs, deterministic=True)
    assert actions.shape == (24, 3)
    # each copy's actions are those of that copy alone
    alone, _ = model.predict(obs[12:], deterministic=True)
    assert np.allclose(actions[12:], alone, atol=1e-6)
    with pytest.raises(ValueError, match="not whole swarms"):
        model.predict(obs[1:], deterministic=True)
    model.learn(240)  # warm-up, then critic and actor updates with the teacher's KL
    assert model._n_updates > 0 and model.teacher is not None
    model.save(tmp_path / "comm.zip")
    loaded = LIA_MADDPG.load(tmp_path / "comm.zip")
    assert loaded.policy.actor.arch == "comm" and loaded.policy.message_scope == scope
    obs = venv.reset()
    assert np.array_equal(loaded.predict(obs, deterministic=True)[0],
                          model.predict(obs, deterministic=True)[0])


@pytest.mark.parametrize("scope", ["robot", "bids"])
def test_comm_model_runs_in_evaluate_and_the_pettingzoo_env_at_another_scale(tmp_path, scope):
    model, _ = comm_model(scope=scope)
    path = str(tmp_path / "comm.zip")
    model.save(path)
    _, summary = evaluate_methods([path, path + "+pi"], make_config(n_robots=30, n_tasks=3),
                                  n_scenarios=1)
    assert {row["method"] for row in summary} >= {path, path + "+pi"}
    env = parallel_env(n_robots=20, n_tasks=3)
    observations, _ = env.reset(seed=0)
    stacked = np.stack([observations[agent] for agent in env.agents])
    actions, _ = LIA_MADDPG.load(path).predict(stacked, deterministic=True)
    assert actions.shape == (20, 3)
    env.step(dict(zip(env.agents, actions)))


def test_dagger_on_whole_swarm_steps_learns_the_oracles_choices():
    config = make_config(n_robots=16, n_tasks=3, max_cycles=60)
    actor = comm_actor(config, rounds=1)
    before = agreement(actor, config, [90_000, 90_001])
    history = dagger(actor, [config], "oracle", DAggerConfig(rounds=2, episodes=3, epochs=3,
                                                             batch_size=256), seed=0)
    assert history[1]["samples"] > history[0]["samples"]
    after = agreement(actor, config, [90_000, 90_001])
    assert after > before + 0.2 and after > 0.55, (before, after)


@pytest.mark.parametrize("scope", SCOPES)
def test_a_warm_started_comm_actor_scores_as_its_set_actor_then_its_messages_train(scope):
    """Copied into a comm actor, a set actor's weights give the comm actor its logits exactly
    (the message state enters with zero weight); one DAgger fit then moves the message layers."""
    config = make_config(n_robots=16, n_tasks=3, max_cycles=40)
    view = view_of(config)
    th.manual_seed(1)
    set_actor = SwarmActor(view, observation_size(config), 32, 2, "layer", "set")
    actor = comm_actor(config, rounds=2, scope=scope)
    warm_start_comm(actor, set_actor)
    obs = th.stack([state for state, _ in states(config, 3)])
    with th.no_grad():
        assert th.equal(actor.logits(obs), set_actor.logits(obs))
    messages = [p.detach().clone() for p in actor.messages.parameters()]
    reads_messages = actor.net.inp.weight[:, -actor.messages.state_width:]
    assert not reads_messages.any()
    dagger(actor, [config], "oracle", DAggerConfig(rounds=1, episodes=1, epochs=2, batch_size=64),
           seed=0)
    assert reads_messages.any()
    if scope in LEARNED_ROUNDS:
        assert any(not th.equal(a, b) for a, b in zip(messages, actor.messages.parameters()))
    with th.no_grad():
        assert not th.equal(actor.logits(obs), set_actor.logits(obs))


def test_warm_start_refuses_what_it_cannot_copy():
    config = make_config(n_robots=16, n_tasks=3)
    view = view_of(config)
    with pytest.raises(ValueError, match="'set' actor into a 'comm' actor"):
        warm_start_comm(comm_actor(config), comm_actor(config))
    wider = SwarmActor(view, observation_size(config), 64, 2, "layer", "set")
    with pytest.raises(ValueError, match="other hidden sizes"):
        warm_start_comm(comm_actor(config), wider)


@pytest.mark.parametrize("scope", LEARNED_ROUNDS)
def test_tied_rounds_repeat_one_rounds_weights_and_carry_further(scope, tmp_path):
    """With ``message_tied`` every round runs the same weights: the parameters do not grow
    with the rounds, three tied rounds are the one round applied three times (a robot two hops
    from a change hears it), and a tied model saves and loads as such."""
    config = make_config(n_robots=24, n_tasks=4)
    view = view_of(config)

    def actor(rounds):
        th.manual_seed(0)
        return SwarmActor(view, observation_size(config), 32, 2, "layer", "comm", comm_rounds=rounds,
                          message_width=8, message_scope=scope, message_tied=True)

    one, three = actor(1), actor(3)
    assert sum(p.numel() for p in one.parameters()) == sum(p.numel() for p in three.parameters())
    three.load_state_dict(one.state_dict())
    assert three.messages.floats_sent(config.n_tasks) == 3 * one.messages.floats_sent(config.n_tasks)
    obs, neighbours = states(config, 5)[1]
    j = int(neighbours[0, 0])
    changed = obs.clone()
    tasks = changed[j, view.tasks_start:view.neighbors_start].view(config.max_tasks, -1)
    tasks[:, view.task_feature("reward")] = th.tensor([0.9, 0.1, 0.5, 0.3])
    hears_j = (neighbours == j).any(1)
    two_hops = np.isin(neighbours, np.flatnonzero(hears_j)).any(1) & ~hears_j
    two_hops[j] = False
    assert two_hops.any()
    with th.no_grad():
        moved = {k: ((a.logits(obs) - a.logits(changed)).abs().amax(-1) > 1e-6).numpy()
                 for k, a in ((1, one), (3, three))}
    assert not moved[1][two_hops].any() and moved[3][two_hops].all()
    for scope_tied in (scope, "bids"):
        with pytest.raises(ValueError, match="message_tied"):
            SwarmActor(view, observation_size(config), 32, 2, "layer", "comm", message_tied=1,
                       message_scope=scope_tied)
    model, _ = comm_model(scope=scope)
    tied, _ = comm_model(scope=scope, policy_kwargs=dict(actor_arch="comm", comm_rounds=3,
                                                         message_width=8, message_scope=scope,
                                                         message_tied=True))
    assert len(tied.policy.actor.messages.rounds) == 1 < len(model.policy.actor.messages.rounds)
    tied.save(tmp_path / "tied.zip")
    loaded = LIA_MADDPG.load(tmp_path / "tied.zip")
    assert loaded.policy.actor.messages.tied and loaded.policy.actor.messages.n_rounds == 3


def test_a_price_round_reads_the_robots_own_net_utilities_on_its_valid_tasks_only():
    """PriceRound: a robot's update reads its utility (net of its price estimate) for each
    valid task; a padded task's utility changes nothing."""
    from sb3_swarm.common.messages import PriceRound

    th.manual_seed(0)
    price_round = PriceRound(hidden=16, width=4)
    s, context = th.randn(1, 5, 3, 4), th.randn(1, 5, 3, 16)
    utility = th.rand(1, 5, 3)
    rows = th.tensor([[[1, 2], [0, 2], [3, -1], [4, 0], [1, 3]]])
    valid_tasks = th.tensor([True, True, False]).expand(1, 5, 3)
    with th.no_grad():
        before = price_round(s, context, utility, rows, rows >= 0, valid_tasks)
        on_valid, on_padded = utility.clone(), utility.clone()
        on_valid[0, 2, 1] += 0.5
        on_padded[0, 2, 2] += 0.5
        moved = price_round(s, context, on_valid, rows, rows >= 0, valid_tasks)
        unmoved = price_round(s, context, on_padded, rows, rows >= 0, valid_tasks)
    changed = (moved - before).abs().amax((-1, -2))[0] > 1e-6
    assert changed.tolist() == [False, False, True, False, False]  # only that robot's update
    assert th.equal(unmoved, before)


def test_bid_lists_hold_the_highest_distinct_bids_of_the_k_hop_neighbourhood():
    """After K rounds a robot's list for task t is the ``width`` highest bids on t among the
    robots within K hops of it (itself, the robots it observes, those they observe, ...), each
    robot's bid once however many paths bring it; a robot that is not free sends none, and what
    a robot reads counts the bids above its own against the task's room."""
    from sb3_swarm.common.messages import BidConsensus

    config = make_config(n_robots=24, n_tasks=4)
    view = view_of(config)
    obs, neighbours = states(config, 5)[1]
    obs = obs.clone()
    obs[3, view.layout.self_index("free")] = 0.0  # robot 3 is bound: it sends no bid
    bids = th.log_softmax(th.randn(config.n_robots, config.max_tasks,
                                   generator=th.Generator().manual_seed(0)), -1)
    width = 6
    for rounds in (0, 1, 2):
        consensus = BidConsensus(view, rounds, width)
        heard = consensus.lists(obs, bids.masked_fill(~view.free(obs)[:, None], float("-inf")))
        reach = [{i} for i in range(config.n_robots)]
        for _ in range(rounds):
            reach = [reach[i].union(*(reach[int(j)] for j in neighbours[i])) for i in range(len(reach))]
        for i, robots in enumerate(reach):
            senders = sorted(robots - {3})
            expected = bids[senders].sort(0, descending=True).values[:width].T
            expected = th.nn.functional.pad(expected, (0, width - expected.shape[1]),
                                            value=float("-inf"))
            assert th.equal(heard[i], expected), (rounds, i)
    features = BidConsensus(view, 2, width)(obs, bids)
    above = (heard > bids[..., None]).sum(-1)
    room = view.tasks(obs)[..., view.task_feature("room")]
    assert th.allclose(features[..., 2], above / config.alpha)
    assert th.allclose(features[..., 1], room - above / config.alpha)
    assert th.equal(features[..., 0] > 0, above < (room * config.alpha).round())
    assert consensus.floats_sent(config.n_tasks) == 2 * width * config.n_tasks


def test_robots_that_hear_their_neighbours_bids_agree_more_with_the_oracle():
    """The same DAgger budget from the oracle, K = 2 rounds of bid lists against K = 0 (a
    robot's list holds only its own bid): the robots that hear their neighbours' bids choose
    the oracle's task more often on validation episodes. Over seeds 0-6 the agreement rose
    by 0.055-0.168 (0.745-0.833 -> 0.850-0.913); this runs seed 0 and asks for 0.03."""
    config = make_config(n_robots=20, n_tasks=4, max_cycles=60)
    shares = {}
    for rounds in (0, 2):
        th.manual_seed(0)
        actor = SwarmActor(view_of(config), observation_size(config), 32, 2, "layer", "comm",
                           comm_rounds=rounds, message_width=8, message_scope="bids")
        dagger(actor, [config], "oracle", DAggerConfig(rounds=3, episodes=4, epochs=4,
                                                       batch_size=256), seed=0)
        shares[rounds] = agreement(actor, config, range(90_000, 90_004))
    assert shares[2] > shares[0] + 0.03, shares


def test_dagger_fits_both_scorings_of_a_bids_actor():
    """With ``message_scope="bids"`` the imitation loss fits the first scoring (whose
    log-probabilities are the bids sent) as well as the choice; other actors, their logits."""
    from sb3_swarm.imitation.losses import fitted_scorings

    config = make_config(n_robots=24, n_tasks=4)
    obs = th.stack([state for state, _ in states(config, 5)])
    free = th.ones(obs.shape[:2], dtype=th.bool)
    free[0, :5] = False
    per_task = view_of(config).per_task(obs)
    actor = comm_actor(config, scope="bids")
    first, second = actor.bid_scorings(obs, per_task)
    fitted = fitted_scorings(actor, obs, per_task, free, None)
    assert len(fitted) == 2 and th.equal(fitted[0], first[free]) and th.equal(fitted[1], second[free])
    assert not th.equal(first, second)
    robot = comm_actor(config, scope="robot")
    assert th.equal(fitted_scorings(robot, obs, per_task, free, None)[0], robot.logits(obs)[free])


def test_imitation_starts_a_comm_actor_from_a_saved_set_actor(tmp_path):
    """``imitation.warm_start``: a saved model's ``set`` actor is copied into the comm actor
    before DAgger (its weights are those the copy starts from, moved only by the fit), and a
    path that is not a saved model is refused, naming the key."""
    from sb3_swarm.imitation import imitate
    from sb3_swarm.imitation.dagger import check_imitation_settings

    venv = make_swarm_vec_env(n_robots=12, n_tasks=3, seed=0, max_cycles=30)
    source = LIA_MADDPG("MlpPolicy", venv, seed=1, policy_kwargs=dict(actor_arch="set"))
    source.save(tmp_path / "set.zip")
    copied = source.policy.actor.neighbors.embed[0].weight.detach()
    budget = dict(rounds=1, episodes=1, epochs=1, scales=["N12-M3"])
    gaps = {}
    for warm in (True, False):
        model, _ = comm_model(scope="bids")
        imitate(model, warm_start=str(tmp_path / "set.zip") if warm else None, **budget)
        gaps[warm] = (model.policy.actor.neighbors.embed[0].weight - copied).abs().amax().item()
    assert gaps[True] < 0.01 < gaps[False], gaps
    with pytest.raises(ValueError, match="imitation.warm_start"):
        check_imitation_settings({"warm_start": str(tmp_path / "missing.zip")})
