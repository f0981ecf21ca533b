"""Policy iteration by rollouts: a student improved on its own simulated returns.

The swarm world is a deterministic simulator, so what one robot's decision is worth to the
swarm can be measured exactly: copy the world, let the robot head for task j until it binds
(or j is full) while every other robot follows the student, and read the swarm's utility
at the end. The best of a few such commitments is a one-robot *rollout* improvement of the
student (Bertsekas' multiagent rollout; Bhattacharya et al. 2020 use it for robot teams):
it can only raise the swarm's return over the student's own choice, which is among the
candidates. :func:`rollout_iteration` distils it back into the actor (approximate policy
iteration): the student drives, a sampled free robot per step gets its rollout label, every
other free robot keeps the student's own choice as label, and the actor is fitted to the
union. Only the team utility (eq. 4 summed over the robots) is optimised, never the oracle's
choices, so this is reinforcement on the student's own experience.

Measured on the shipped imitation student (benchmarks/RESULTS.md "Policy iteration by
rollouts"): its choices are improvable one robot at a time (the best commitment adds 0.21 of
swarm utility per labelled state), but the distilled actor scores lower than the student, since
every robot of the swarm shares the change: a diagnostic, not a recipe.
"""

from __future__ import annotations

import copy
import multiprocessing
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass

import numpy as np
import torch as th
from torch import nn

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.imitation.dagger import DAggerConfig, fit, format_row, validate

ROLLOUT_SEED_BASE = 50_000  # rollout episodes: seeds 50_000 + ..., below validation's 90_000


def student_step(actor: nn.Module, world: SwarmWorld, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The free robots' logits (F, max_tasks; only they are scored) and every robot's choice
    (N,): the actor's argmax for the free robots, bound targets kept."""
    free = ~world.robot_bound
    with th.no_grad():
        logits = actor.logits(th.as_tensor(obs), where=th.as_tensor(free)).numpy()
    choices = world.robot_target.copy()
    choices[free] = logits.argmax(-1)
    return logits, choices


def student_choices(actor: nn.Module, world: SwarmWorld, obs: np.ndarray) -> np.ndarray:
    """(N,) the choices of :func:`student_step`."""
    return student_step(actor, world, obs)[1]


def commitment_values(actor: nn.Module, world: SwarmWorld, robot: int,
                      tasks: Sequence[int], horizon: int) -> np.ndarray:
    """(len(tasks),) the swarm's total utility ``horizon`` steps on (or at the episode's end)
    when ``robot`` heads for each task of ``tasks`` until it binds or the task is full, every
    other robot (and ``robot`` afterwards) following the actor; ``world`` is left as it is."""
    values = np.empty(len(tasks))
    for k, task in enumerate(tasks):
        future = copy.deepcopy(world)
        for _ in range(horizon):
            if future.done:
                break
            choices = student_choices(actor, future, future.observe())
            if not future.robot_bound[robot] and future.capacity[task] > future.task_bound[task]:
                choices[robot] = task
            future.step(choices)
        values[k] = future.utility().sum()
    return values


@dataclass
class RolloutConfig:
    """Budgets of :func:`rollout_iteration`.

    Parameters
    ----------
    rounds, episodes
        Policy-iteration rounds, and student episodes collected per round.
    label_every
        One free robot (drawn at random) gets a rollout label every that many steps.
    candidates
        The tasks a labelled robot tries: the actor's best ones that still have room.
    horizon
        Steps each rollout runs before the swarm's utility is read.
    improved_repeat
        How many times a rollout-labelled sample counts against one labelled by the student.
    epochs, batch_size, learning_rate
        The fit after each round (as in :class:`~sb3_swarm.imitation.DAggerConfig`).
    """

    rounds: int = 2
    episodes: int = 8
    label_every: int = 3
    candidates: int = 4
    horizon: int = 150
    improved_repeat: int = 4
    epochs: int = 2
    batch_size: int = 1024
    learning_rate: float = 3e-4

    def __post_init__(self) -> None:
        for name in ("rounds", "episodes", "label_every", "candidates", "horizon",
                     "improved_repeat", "epochs", "batch_size"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"RolloutConfig.{name}={value!r}: must be an integer >= 1")
        if not self.learning_rate > 0:
            raise ValueError(f"RolloutConfig.learning_rate={self.learning_rate!r}: must be > 0")


@dataclass
class RolloutSteps:
    """One student episode as :func:`collect_improvements` keeps it (free robots' rows)."""

    observations: np.ndarray  # (F, obs_dim) float32
    labels: np.ndarray  # (F,) the rollout's choice where improved, else the student's
    student: np.ndarray  # (F,) the student's choice
    improved: np.ndarray  # (F,) bool: labelled by a rollout
    gains: np.ndarray  # (labelled,) the swarm utility the rollout choice adds over the student's


def collect_improvements(actor: nn.Module, config: SwarmConfig, seed: int,
                         settings: RolloutConfig) -> RolloutSteps:
    """Episode ``seed`` driven by the actor; every ``label_every`` steps a random free robot's
    label is its best commitment among ``candidates`` tasks (the student's own choice first,
    so a tie keeps it); a robot whose candidates all score the same keeps the student's label."""
    rng = np.random.default_rng([seed, 11])
    world = SwarmWorld(config)
    world.reset(seed)
    observations, labels, students, improved, gains = [], [], [], [], []
    while not world.done:
        obs = world.observe().copy()
        free = ~world.robot_bound
        logits, choices = student_step(actor, world, obs)
        student = choices[free]
        step_labels, step_improved = student.copy(), np.zeros(free.sum(), dtype=bool)
        room = world.capacity > world.task_bound
        if world.step_count % settings.label_every == 0 and free.any() and room.sum() > 1:
            row = int(rng.integers(free.sum()))
            robot = int(np.flatnonzero(free)[row])
            order = np.argsort(-np.where(room, logits[row, :world.n_tasks], -np.inf), kind="stable")
            tasks = order[:min(settings.candidates, int(room.sum()))]
            if choices[robot] not in tasks:  # the student heads for a full task: try it too
                tasks = np.concatenate([[choices[robot]], tasks[:-1]])
            values = commitment_values(actor, world, robot, tasks, settings.horizon)
            if np.ptp(values) > 1e-9:
                best = int(np.argmax(values))
                step_labels[row], step_improved[row] = tasks[best], True
                gains.append(values[best] - values[0])
        observations.append(obs[free])
        labels.append(step_labels)
        students.append(student)
        improved.append(step_improved)
        world.step(choices)
    return RolloutSteps(np.concatenate(observations), np.concatenate(labels),
                        np.concatenate(students), np.concatenate(improved), np.asarray(gains))


def _fit_round(actor: nn.Module, episodes: Sequence[RolloutSteps], settings: RolloutConfig,
               optimizer: th.optim.Optimizer, rng: np.random.Generator) -> dict:
    """Fit the actor to every episode's labels so far (a rollout label counts
    ``improved_repeat`` times); ``labels``, ``changed``, ``gain`` and ``loss`` of the round."""
    observations = np.concatenate([steps.observations for steps in episodes])
    labels = np.concatenate([steps.labels for steps in episodes])
    student = np.concatenate([steps.student for steps in episodes])
    improved = np.concatenate([steps.improved for steps in episodes])
    gains = np.concatenate([steps.gains for steps in episodes])
    repeat = np.where(improved, settings.improved_repeat, 1)
    fit_settings = DAggerConfig(epochs=settings.epochs, batch_size=settings.batch_size,
                                learning_rate=settings.learning_rate)
    loss = fit(actor, observations.repeat(repeat, 0), labels.repeat(repeat), fit_settings,
               optimizer, rng)
    changed = labels[improved] != student[improved]
    return {"labels": int(improved.sum()), "changed": float(changed.mean()) if changed.size else 0.0,
            "gain": float(gains.mean()) if gains.size else 0.0, "loss": loss}


def rollout_iteration(actor: nn.Module, configs: Sequence[SwarmConfig],
                      settings: RolloutConfig | None = None, seed: int = 0, verbose: int = 0,
                      validation: Sequence[SwarmConfig] = (),
                      validation_scenarios: int = 10, workers: int = 1,
                      on_round: Callable[[dict], None] | None = None) -> list[dict]:
    """Improve ``actor`` in place by rounds of rollout labels on its own episodes.

    Parameters
    ----------
    actor
        A module with ``logits(obs, where=)`` (a message-free swarm actor).
    configs
        Worlds to collect in, cycled through.
    settings
        Budgets (:class:`RolloutConfig`).
    seed
        Fixes the episodes (seeds from ``ROLLOUT_SEED_BASE``), the labelled robots and the
        minibatch order.
    validation, validation_scenarios
        As in :func:`~sb3_swarm.imitation.dagger`.
    workers
        Processes collecting the episodes side by side (the result does not depend on it).
    on_round
        Called with each round's dict once the actor has been fitted (to save it, say).

    Returns
    -------
    One dict per round: ``round``, ``labels`` (rollout labels so far), ``changed`` (the share of
    them that differ from the student's choice), ``gain`` (their mean swarm-utility gain),
    ``loss``, ``seconds`` and the validation NATU.
    """
    settings = settings or RolloutConfig()
    if not configs:
        raise ValueError("rollout_iteration needs at least one config to collect in")
    if getattr(actor, "needs_whole_swarm", False):
        raise ValueError("rollout_iteration takes a message-free actor (needs_whole_swarm=False)")
    optimizer = th.optim.Adam(actor.parameters(), lr=settings.learning_rate)
    rng = np.random.default_rng([seed, 11])
    pool = (ProcessPoolExecutor(workers, multiprocessing.get_context("spawn"),
                                initializer=th.set_num_threads, initargs=(1,))
            if workers > 1 else nullcontext())
    run = map if workers == 1 else pool.map
    episodes: list[RolloutSteps] = []
    history, seconds = [], 0.0
    with pool:
        for round_index in range(settings.rounds):
            start = time.perf_counter()
            seeds = [ROLLOUT_SEED_BASE + 1000 * seed + settings.episodes * round_index + episode
                     for episode in range(settings.episodes)]
            worlds = [configs[episode % len(configs)] for episode in range(settings.episodes)]
            episodes += run(collect_improvements, [actor] * len(seeds), worlds, seeds,
                            [settings] * len(seeds))
            stats = _fit_round(actor, episodes, settings, optimizer, rng)
            seconds += time.perf_counter() - start
            row = {"round": round_index, **stats, "seconds": seconds,
                   **validate(actor, validation, validation_scenarios)}
            history.append(row)
            if on_round is not None:
                on_round(row)
            if verbose:
                print(format_row(row), flush=True)
    return history
