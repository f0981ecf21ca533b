"""Centralized training, decentralized execution from a teacher: DAgger on the swarm world.

A teacher (any heuristic of the ladder, by default the centralized ``oracle``) labels the
states a student actor visits; the student learns the teacher's choice of every free robot
from that robot's own observation only (cross-entropy over its valid task slots). Round 0
is driven by the teacher, later rounds by the student (DAgger, Ross et al. 2011), and the
data of every round are kept. The student is any module with ``logits(obs) -> (..., max_tasks)``
(the actor of LIA_MADDPG, MAPPO, MAAC, ...), so every algorithm can start from it. An actor
that exchanges messages with its neighbours (``needs_whole_swarm``, ``actor_arch="comm"``)
learns from whole swarm steps: each robot's own observation and what its neighbours send it.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass

import numpy as np
import torch as th
from torch import nn

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics import cbaa_choices, make_heuristic, price_auction_choices
from sb3_swarm.heuristics.regrets import oracle_prices, oracle_regrets, regret_targets
from sb3_swarm.imitation.losses import imitation_loss, swarm_loss
from sb3_swarm.imitation.model_actor import swarm_actor, sync_actor_target, trained_scales
from sb3_swarm.imitation.warm_start import warm_start_comm

BID_PROTOCOLS = ("cbaa", "price")

TRAINING_SEED_BASE = 10_000  # DAgger episodes draw seeds 10_000 + ..., below validation's 90_000


def learned_bids(actor: nn.Module, obs: np.ndarray, n_tasks: int,
                 device: th.device | str = "cpu") -> np.ndarray:
    """(N, n_tasks) each robot's bids of the learned-bid auctions: the log-softmax of the
    actor's logits over the tasks (the actor on ``device``)."""
    with th.no_grad():
        logits = actor.logits(th.as_tensor(obs, dtype=th.float32, device=device))
        return th.log_softmax(logits[:, :n_tasks], -1).cpu().numpy()


def bid_choices(actor: nn.Module, world: SwarmWorld, obs: np.ndarray, rounds: int,
                device: th.device | str = "cpu", protocol: str = "cbaa") -> np.ndarray:
    """(N,) the learned-bid auction: ``rounds`` of bidding and consensus in which each free
    robot bids on every slot of task j the actor's log-probability of j (:func:`learned_bids`);
    a robot that wins no slot takes the actor's argmax. ``protocol``: cbaa's rounds
    (``ZIP+cbaa``) or the price auction's (``"price"``, ``ZIP+price``)."""
    bids = learned_bids(actor, obs, world.n_tasks, device)
    if protocol == "price":
        return price_auction_choices(world, bids, bids.argmax(-1), rounds)
    return cbaa_choices(world, bids, bids.argmax(-1), rounds)


class ActorPolicy:
    """A student actor as a :class:`~sb3_swarm.heuristics.SwarmPolicy`: argmax of its logits,
    or with ``bid_rounds`` > 0 its learned-bid auction of ``bid_protocol`` (:func:`bid_choices`)."""

    needs_obs = True
    reward_mode = "utility"

    def __init__(self, actor: nn.Module, bid_rounds: int = 0, bid_protocol: str = "cbaa") -> None:
        if bid_protocol not in BID_PROTOCOLS:
            raise ValueError(f"bid_protocol={bid_protocol!r}: must be one of {BID_PROTOCOLS}")
        self.actor, self.bid_rounds, self.bid_protocol = actor, bid_rounds, bid_protocol

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        if self.bid_rounds:
            return bid_choices(self.actor, world, obs, self.bid_rounds, protocol=self.bid_protocol)
        with th.no_grad():
            logits = self.actor.logits(th.as_tensor(obs))
        choices = logits.argmax(-1).numpy()
        return np.where(world.robot_bound, world.robot_target, choices)


@dataclass
class DAggerConfig:
    """Budgets of :func:`dagger`.

    Parameters
    ----------
    rounds
        Data-collection rounds (round 0 driven by the teacher, the rest by the student).
    episodes
        Episodes collected per round, cycling through the training configs.
    epochs
        Passes over the aggregated data after each round.
    batch_size, learning_rate
        Minibatch size (free-robot samples; for an actor that needs whole swarms, whole swarm
        steps holding about that many free robots) and Adam learning rate.
    max_samples
        Cap on the aggregated data; the oldest samples are dropped first.
    bid_rounds
        0: the student's argmax drives rounds 1+; K > 0: its learned-bid auction with K rounds
        (:func:`bid_choices`) drives them, so that a student meant to run as ``ZIP+cbaa`` learns
        on the states that auction visits.
    bid_protocol
        The auction of ``bid_rounds``: ``"cbaa"`` (``ZIP+cbaa``) or ``"price"`` (``ZIP+price``).
    contest_weight
        Weight of the slot-contest term (:func:`contest_loss`): for every task, cross-entropy
        over the free robots of a swarm step of their bids on it, the teacher's assignees as
        targets, so that bids compare across robots as the auction compares them (0: off;
        > 0 trains on whole swarm steps).
    label_temperature
        0: each free robot learns the teacher's choice (cross-entropy on one label); T > 0
        (teacher ``oracle`` only): it learns ``softmax(-regret / T)`` over its tasks, the regret
        of a task being what the oracle's planned total loses when the robot heads there
        (:func:`~sb3_swarm.heuristics.regrets.oracle_regrets`), so that costly mistakes weigh
        more than near-ties.
    price_weight
        Weight of the price term (a ``comm`` actor with ``message_scope="task"`` or ``"price"``,
        teacher ``oracle``): a linear readout of each free robot's message state for each task,
        used in training only (``"price"``: the price estimate its vector starts with, before
        the first round and after each), is fitted to the task prices that support the oracle's plan
        (:func:`~sb3_swarm.heuristics.regrets.oracle_prices`; squared error after removing
        each robot's mean error over the tasks with room, since prices are set up to a
        constant), so that the messages learn to carry what the swarm's plan prices each
        task at: robots taking their best task at those prices agree with the oracle on
        91-97 % of free robots (0: off).
    """

    rounds: int = 3
    episodes: int = 8
    epochs: int = 4
    batch_size: int = 1024
    learning_rate: float = 1e-3
    max_samples: int = 400_000
    bid_rounds: int = 0
    bid_protocol: str = "cbaa"
    contest_weight: float = 0.0
    label_temperature: float = 0.0
    price_weight: float = 0.0

    def __post_init__(self) -> None:
        for name in ("rounds", "episodes", "epochs", "batch_size", "max_samples", "bid_rounds"):
            value, least = getattr(self, name), 0 if name == "bid_rounds" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise ValueError(f"DAggerConfig.{name}={value!r}: must be an integer >= {least}")
        if not self.learning_rate > 0:
            raise ValueError(f"DAggerConfig.learning_rate={self.learning_rate!r}: must be > 0")
        if self.bid_protocol not in BID_PROTOCOLS:
            raise ValueError(f"DAggerConfig.bid_protocol={self.bid_protocol!r}: must be one of "
                             f"{BID_PROTOCOLS}")
        for name in ("contest_weight", "label_temperature", "price_weight"):
            value = getattr(self, name)
            if isinstance(value, bool) or not value >= 0:
                raise ValueError(f"DAggerConfig.{name}={value!r}: must be >= 0")


@dataclass
class SwarmSteps:
    """One episode as :func:`collect` keeps it: every world step's observations of all N robots,
    the teacher's choices for them and which were free (only their choices are labels)."""

    observations: np.ndarray  # (S, N, obs_dim) float32
    labels: np.ndarray  # (S, N) int
    free: np.ndarray  # (S, N) bool
    targets: np.ndarray | None = None  # (S, N, max_tasks) float32 soft targets, or none
    prices: np.ndarray | None = None  # (S, max_tasks) the oracle's task prices (NaN: none), or none

    @property
    def samples(self) -> int:
        """Free-robot samples (labels) it holds."""
        return int(self.free.sum())

    def free_rows(self) -> tuple[np.ndarray, np.ndarray]:
        """(F, obs_dim) the free robots' observations, step by step, and what they learn: (F,)
        labels, or (F, max_tasks) soft targets where the episode has them."""
        learned = self.labels if self.targets is None else self.targets
        return self.observations[self.free], learned[self.free]

    def without_first(self, samples: int) -> SwarmSteps:
        """The episode without its first steps, as few as drop at least ``samples`` samples."""
        cut = int(np.searchsorted(self.free.sum(1).cumsum(), samples)) + 1
        targets = None if self.targets is None else self.targets[cut:]
        prices = None if self.prices is None else self.prices[cut:]
        return SwarmSteps(self.observations[cut:], self.labels[cut:], self.free[cut:], targets, prices)


def collect(actor: nn.Module, teacher, config: SwarmConfig, seed: int,
            teacher_drives: bool, bid_rounds: int = 0, bid_protocol: str = "cbaa",
            label_temperature: float = 0.0, prices: bool = False) -> SwarmSteps:
    """One episode: every robot's observations and the teacher's choices, world step by step
    (with ``label_temperature`` > 0 also the soft targets of the oracle's regrets, with
    ``prices`` the oracle's task prices, see :class:`DAggerConfig`); driven by the teacher or by
    the student (its argmax, or its learned-bid auction with ``bid_rounds`` > 0)."""
    world = SwarmWorld(config)
    world.reset(seed)
    teacher.reset(seed)
    student = ActorPolicy(actor, bid_rounds, bid_protocol)
    observations, labels, free, targets, task_prices = [], [], [], [], []
    while not world.done:
        obs = world.observe()
        target = teacher.act(world, None)
        observations.append(obs.copy())
        labels.append(np.array(target))
        free.append(~world.robot_bound)
        if label_temperature:
            rows, regrets = oracle_regrets(world)
            soft = np.zeros((world.n_robots, config.max_tasks), np.float32)
            soft[rows] = regret_targets(regrets, label_temperature, config.max_tasks)
            targets.append(soft)
        if prices:
            task_prices.append(np.pad(oracle_prices(world), (0, config.max_tasks - world.n_tasks),
                                      constant_values=np.nan).astype(np.float32))
        world.step(target if teacher_drives else student.act(world, obs))
    return SwarmSteps(np.stack(observations), np.stack(labels), np.stack(free),
                      np.stack(targets) if targets else None,
                      np.stack(task_prices) if task_prices else None)


def format_row(row: dict) -> str:
    """A history row on one line (floats to 3 decimals), as ``verbose`` prints it."""
    return ", ".join(f"{key} {value:.3f}" if isinstance(value, float) else f"{key} {value}"
                     for key, value in row.items())


def descend(actor: nn.Module, epoch_losses: Callable[[], Iterable[th.Tensor]], epochs: int,
            optimizer: th.optim.Optimizer) -> float:
    """``epochs`` passes of one optimizer step per minibatch loss that ``epoch_losses()`` yields
    (called once per pass, so it draws that pass's order); the mean loss."""
    losses = []
    actor.train(True)
    for _ in range(epochs):
        for loss in epoch_losses():
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            losses.append(loss.item())
    actor.train(False)
    return float(np.mean(losses))


def fit(actor: nn.Module, observations: np.ndarray, labels: np.ndarray,
        settings: DAggerConfig, optimizer: th.optim.Optimizer, rng: np.random.Generator) -> float:
    """``settings.epochs`` passes of cross-entropy on (observation, teacher choice), or on
    soft targets (``labels`` (F, max_tasks) floats, :func:`imitation_loss`); the mean loss."""
    obs_t = th.as_tensor(observations)
    labels_t = th.as_tensor(labels, dtype=th.float32 if labels.ndim == 2 else th.long)

    def epoch_losses() -> Iterator[th.Tensor]:
        order = rng.permutation(len(labels))
        for start in range(0, len(order), settings.batch_size):
            index = th.as_tensor(order[start:start + settings.batch_size])
            yield imitation_loss(actor.logits(obs_t[index]), labels_t[index])

    return descend(actor, epoch_losses, settings.epochs, optimizer)


def swarm_batches(episodes: Sequence[SwarmSteps], batch_size: int,
                  rng: np.random.Generator) -> list[list[tuple[int, int]]]:
    """One epoch's minibatches of (episode, step) pairs, in random order: each of steps of one
    swarm size, as many as hold about ``batch_size`` free robots on average."""
    groups: dict[int, list[tuple[int, int]]] = {}
    for e, episode in enumerate(episodes):
        groups.setdefault(episode.free.shape[1], []).extend((e, s) for s in range(len(episode.free)))
    batches = []
    for _, pairs in sorted(groups.items()):
        samples = sum(int(episodes[e].free[s].sum()) for e, s in pairs)
        per_batch = max(1, round(batch_size * len(pairs) / max(samples, 1)))
        order = rng.permutation(len(pairs))
        batches += [[pairs[i] for i in order[start:start + per_batch]]
                    for start in range(0, len(order), per_batch)]
    return [batches[i] for i in rng.permutation(len(batches))]


def fit_swarms(actor: nn.Module, episodes: Sequence[SwarmSteps], settings: DAggerConfig,
               optimizer: th.optim.Optimizer, rng: np.random.Generator,
               price_head: nn.Module | None = None) -> float:
    """:func:`fit` on whole swarm steps (an actor that needs them, or the slot-contest term):
    minibatches of swarm steps (:func:`swarm_batches`), the actor run on every robot, and
    :func:`~sb3_swarm.imitation.losses.swarm_loss` of each (the imitation loss over the free
    robots and the configured slot-contest and price terms)."""

    def epoch_losses() -> Iterator[th.Tensor]:
        for batch in swarm_batches(episodes, settings.batch_size, rng):
            free = th.as_tensor(np.stack([episodes[e].free[s] for e, s in batch]))
            if not free.any():
                continue
            obs = th.as_tensor(np.stack([episodes[e].observations[s] for e, s in batch]))
            labels = th.as_tensor(np.stack([episodes[e].labels[s] for e, s in batch]), dtype=th.long)
            targets = None if episodes[batch[0][0]].targets is None else \
                th.as_tensor(np.stack([episodes[e].targets[s] for e, s in batch]))
            prices = th.as_tensor(np.stack([episodes[e].prices[s] for e, s in batch])) \
                if settings.price_weight else None
            yield swarm_loss(actor, obs, free, labels, targets, prices, settings.contest_weight,
                             settings.price_weight, price_head)

    return descend(actor, epoch_losses, settings.epochs, optimizer)


def keep_last(episodes: Sequence[SwarmSteps], max_samples: int) -> list[SwarmSteps]:
    """The newest episodes holding at most ``max_samples`` samples (the oldest steps dropped)."""
    kept, total = [], 0
    for episode in reversed(episodes):
        if total + episode.samples > max_samples:
            if total < max_samples:
                kept.append(episode.without_first(total + episode.samples - max_samples))
            break
        kept.append(episode)
        total += episode.samples
    return kept[::-1]


def validate(actor: nn.Module, configs: Sequence[SwarmConfig], scenarios: int,
             baseline: str | None = "local_auction") -> dict[str, float]:
    """Validation NATU (seeds 90000+) of the student (``natu SCALE``) and of ``baseline``, a
    heuristic (``local_auction SCALE``; ``None``: the student only), at each config."""
    from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods

    result = {}
    for config in configs:
        methods = [("student", ActorPolicy(actor))] + ([baseline] if baseline else [])
        _, summary = evaluate_methods(methods, config, n_scenarios=scenarios,
                                      first_seed=VALIDATION_FIRST_SEED)
        natu = {row["method"]: row["natu_mean"] for row in summary}
        scale = f"N{config.n_robots}-M{config.n_tasks}"
        result[f"natu {scale}"] = natu["student"]
        if baseline:
            result[f"{baseline} {scale}"] = natu[baseline]
    return result


def agreement(actor: nn.Module, config: SwarmConfig, seeds: Iterable[int],
              teacher: str = "oracle") -> float:
    """Share of free robots whose choice (the actor's argmax) equals the teacher's, on episodes
    the actor drives from ``seeds`` (:func:`collect`): how well an imitation generalizes to its
    own states."""
    expert = make_heuristic(teacher)
    same = total = 0
    for seed in seeds:
        steps = collect(actor, expert, config, seed, teacher_drives=False)
        with th.no_grad():
            choices = actor.logits(th.as_tensor(steps.observations)).argmax(-1).numpy()
        same += int((choices == steps.labels)[steps.free].sum())
        total += steps.samples
    return same / total


def dagger(actor: nn.Module, configs: Sequence[SwarmConfig], teacher: str = "oracle",
           settings: DAggerConfig | None = None, seed: int = 0, verbose: int = 0,
           validation: Sequence[SwarmConfig] = (), validation_scenarios: int = 10) -> list[dict]:
    """Train ``actor`` by DAgger against ``teacher`` on episodes of ``configs``.

    Parameters
    ----------
    actor
        A module with ``logits(obs)``; trained in place.
    configs
        The worlds to collect in (their observation fields must fit the actor); episodes
        cycle through them.
    teacher
        A heuristic name of the ladder (``oracle``, ``cbaa``, ``cbaa:rounds=30``, ...).
    settings
        Budgets (:class:`DAggerConfig`).
    seed
        Fixes the episodes (seeds below the validation range) and the minibatch order.
    validation, validation_scenarios
        Configs at which the student and local_auction are evaluated after each round, on
        that many validation scenarios (not timed in ``seconds``).

    Returns
    -------
    One dict per round: ``round``, ``samples``, ``loss``, ``seconds`` (training wall-clock
    so far) and, with ``validation``, ``natu <scale>`` and ``local_auction <scale>``.
    """
    settings = settings or DAggerConfig()
    if not configs:
        raise ValueError("dagger needs at least one config to collect in")
    for name in ("label_temperature", "price_weight"):
        if getattr(settings, name) and teacher != "oracle":
            raise ValueError(f"DAggerConfig.{name}={getattr(settings, name)!r} learns from the "
                             f"oracle's plan: it needs teacher='oracle', not {teacher!r}")
    scope = getattr(getattr(actor, "messages", None), "scope", None)
    if settings.price_weight and scope not in ("task", "price"):
        raise ValueError("DAggerConfig.price_weight needs a comm actor with per-task messages "
                         "(actor_arch='comm', message_scope='task' or 'price')")
    # message_scope="price": the rounds' own estimates are fitted, no readout
    price_head = nn.Linear(actor.messages.hidden, 1) if settings.price_weight and scope == "task" else None
    teacher_policy = make_heuristic(teacher)
    trained = [*actor.parameters(), *(price_head.parameters() if price_head else ())]
    optimizer = th.optim.Adam(trained, lr=settings.learning_rate)
    rng = np.random.default_rng([seed, 7])
    whole_swarms = getattr(actor, "needs_whole_swarm", False) or settings.contest_weight > 0
    episodes: list[SwarmSteps] = []  # whole swarm steps (see fit_swarms)
    data_obs: list[np.ndarray] = []  # other actors: the free robots' rows only
    data_labels: list[np.ndarray] = []
    history = []
    seconds = 0.0
    for round_index in range(settings.rounds):
        start = time.perf_counter()
        for episode in range(settings.episodes):
            config = configs[episode % len(configs)]
            episode_seed = TRAINING_SEED_BASE + 1000 * seed + settings.episodes * round_index + episode
            steps = collect(actor, teacher_policy, config, episode_seed,
                            teacher_drives=round_index == 0, bid_rounds=settings.bid_rounds,
                            bid_protocol=settings.bid_protocol,
                            label_temperature=settings.label_temperature,
                            prices=settings.price_weight > 0)
            if whole_swarms:
                episodes.append(steps)
            else:
                obs, labels = steps.free_rows()
                data_obs.append(obs)
                data_labels.append(labels)
        if whole_swarms:
            episodes = keep_last(episodes, settings.max_samples)
            samples = sum(steps.samples for steps in episodes)
            loss = fit_swarms(actor, episodes, settings, optimizer, rng, price_head)
        else:
            all_obs, all_labels = np.concatenate(data_obs), np.concatenate(data_labels)
            if len(all_labels) > settings.max_samples:
                all_obs, all_labels = all_obs[-settings.max_samples:], all_labels[-settings.max_samples:]
                data_obs, data_labels = [all_obs], [all_labels]
            samples = len(all_labels)
            loss = fit(actor, all_obs, all_labels, settings, optimizer, rng)
        seconds += time.perf_counter() - start
        row = {"round": round_index, "samples": int(samples), "loss": loss,
               "seconds": seconds, **validate(actor, validation, validation_scenarios)}
        history.append(row)
        if verbose:
            print(format_row(row), flush=True)
    return history


def check_imitation_settings(settings: dict) -> None:
    """Refuse (``ValueError``, naming the key) settings that :func:`imitate` cannot take."""
    if not isinstance(settings, dict):
        raise ValueError(f"imitation must be a mapping of settings, got {settings!r}")
    known = {f.name for f in dataclasses.fields(DAggerConfig)} | {
        "scales", "teacher", "validation_scales", "validation_scenarios", "warm_start"}
    unknown = sorted(set(settings) - known)
    if unknown:
        raise ValueError(f"unknown imitation setting(s) {unknown}; known: {sorted(known)}")
    for key in ("scales", "validation_scales"):
        scales = settings.get(key)
        if scales is not None and (not isinstance(scales, (list, tuple))
                                   or not all(isinstance(scale, str) for scale in scales)):
            raise ValueError(f"imitation.{key}={scales!r}: must be a list of presets such as N60-M10")
    warm_start = settings.get("warm_start")
    if warm_start is not None and not (isinstance(warm_start, str) and os.path.isfile(warm_start)):
        raise ValueError(f"imitation.warm_start={warm_start!r}: must be the path of a saved model")
    DAggerConfig(**{key: value for key, value in settings.items() if key not in known - {
        f.name for f in dataclasses.fields(DAggerConfig)}})
    make_heuristic(settings.get("teacher", "oracle"))


def imitate(model, scales: Sequence[str] | None = None, teacher: str = "oracle",
            seed: int = 0, verbose: int = 0, validation_scales: Sequence[str] = (),
            validation_scenarios: int = 10, warm_start: str | None = None, **settings) -> list[dict]:
    """DAgger pre-training of a swarm model's actor before (or instead of) RL.

    Works for every model of this project whose policy has an ``actor`` with ``logits``
    (LIA_MADDPG and its MADDPG ablations, MAPPO / LIA_MAPPO, MAAC / LIA_MAAC); the actor's
    target network, if any, is synchronised afterwards, and the rounds' history is kept as
    ``model.imitation_history`` (saved with the model).

    Parameters
    ----------
    model
        The model; its ``swarm_metadata`` fixes the observation fields of the worlds.
    scales
        Presets to collect in (``["N60-M10"]``, ...); ``None``: the scale the model was built for.
    teacher
        A heuristic of the ladder (default ``oracle``).
    seed, verbose
        As in :func:`dagger`.
    validation_scales, validation_scenarios
        Presets at which the student and local_auction are evaluated after each round.
    warm_start
        A zip of the model's class with an ``actor_arch="set"`` actor whose weights a ``comm``
        actor starts from (:func:`~sb3_swarm.imitation.warm_start.warm_start_comm`).
    **settings
        :class:`DAggerConfig` fields (``rounds``, ``episodes``, ``epochs``, ...).
    """
    from sb3_swarm.storage.metadata import preset_configs

    check_imitation_settings({"scales": scales, "teacher": teacher,
                              "validation_scales": list(validation_scales), **settings})
    meta, actor = model.swarm_metadata, swarm_actor(model, "imitate into")
    if warm_start is not None:
        warm_start_comm(actor, type(model).load(warm_start, device="cpu").policy.actor)
    scales = trained_scales(model) if scales is None else scales
    history = dagger(actor, preset_configs(meta, scales), teacher, DAggerConfig(**settings), seed,
                     verbose, preset_configs(meta, validation_scales), validation_scenarios)
    sync_actor_target(model)
    model.imitation_history = history  # saved with the model; validation starts from it
    return history
