"""Evolution strategies on the swarm's return: reinforcement that moves every robot at once.

A shared actor changes every robot's decision together, so what one change is worth can only
be read from the whole swarm's return. :func:`evolve` perturbs a few of the actor's parameters
(its output layer, also its layer norms and biases, or all of them: ``subspace``; a weight
matrix outside the affine set at ``1 / sqrt(fan_in)`` the scale) along random directions,
drives whole episodes with each perturbed actor (argmax choices, no exploration) and moves the
parameters along the directions whose swarm earned more (OpenAI-ES: antithetic pairs, centred
ranks, Adam; Salimans et al. 2017). Every perturbation of an iteration is scored on the same
training scenarios, new ones each iteration; the unperturbed actor too (``base``). Only the
team's utility over the scenario's upper bound (NATU) is optimised, never a teacher's choices.

Measured on the shipped imitation student (benchmarks/RESULTS.md "Session 17"): per-robot
credit, from a critic or from exact rollouts, lowered it in every form tried; this does not
split the credit at all.
"""

from __future__ import annotations

import copy
import dataclasses
import multiprocessing
import signal
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from contextlib import nullcontext
from dataclasses import dataclass
from functools import partial

import numpy as np
import torch as th
from torch import nn

from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.imitation.model_actor import swarm_actor, sync_actor_target, trained_scales

EVOLUTION_SEED_BASE = 60_000  # training scenarios: seeds 60_000 + ..., below validation's 90_000
SUBSPACES = {
    "output": ("net.out.",),
    "affine": ("net.out.", "net.norms.", "net.inp.bias", "net.layers.0.bias"),
    "full": ("",),  # every parameter of the actor
}


@dataclass
class EvolutionConfig:
    """Budgets of :func:`evolve`.

    ``iterations`` updates, each scoring ``2 * pairs + 1`` actors on ``scenarios`` training
    scenarios per config (one count for every config, or a list of one per config, in the
    configs' order: a scale whose episodes carry less signal can have more of them);
    ``sigma`` is the perturbations' standard deviation, ``learning_rate`` Adam's;
    ``subspace`` names the parameters that move (``SUBSPACES``); validation every
    ``validate_every`` iterations and after the last keeps the best parameters.
    """

    iterations: int = 40
    pairs: int = 16
    scenarios: int | list[int] = 8
    sigma: float = 0.03
    learning_rate: float = 0.005
    subspace: str = "affine"
    validate_every: int = 5

    def __post_init__(self) -> None:
        for name in ("iterations", "pairs", "validate_every"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"EvolutionConfig.{name}={value!r}: must be an integer >= 1")
        counts = self.scenarios if isinstance(self.scenarios, (list, tuple)) else [self.scenarios]
        if not counts or any(isinstance(n, bool) or not isinstance(n, int) or n < 1 for n in counts):
            raise ValueError(f"EvolutionConfig.scenarios={self.scenarios!r}: must be an integer "
                             ">= 1 or a list of them, one per config")
        for name in ("sigma", "learning_rate"):
            if not getattr(self, name) > 0:
                raise ValueError(f"EvolutionConfig.{name}={getattr(self, name)!r}: must be > 0")
        if self.subspace not in SUBSPACES:
            raise ValueError(f"EvolutionConfig.subspace={self.subspace!r}: must be one of "
                             f"{sorted(SUBSPACES)}")
        if self.iterations * max(counts) > 1000:
            raise ValueError(f"EvolutionConfig: iterations x scenarios = "
                             f"{self.iterations * max(counts)} training seeds per config "
                             "and seed, at most 1000")

    def scenario_counts(self, n_configs: int) -> list[int]:
        """Training scenarios per iteration of each of ``n_configs`` configs."""
        if not isinstance(self.scenarios, (list, tuple)):
            return [self.scenarios] * n_configs
        if len(self.scenarios) != n_configs:
            raise ValueError(f"EvolutionConfig.scenarios={self.scenarios!r}: one count per "
                             f"config, and there are {n_configs}")
        return list(self.scenarios)


def _named_subspace(actor: nn.Module, subspace: str) -> list[tuple[str, nn.Parameter]]:
    """``(name, parameter)`` of each parameter ``subspace`` moves, in ``named_parameters`` order."""
    named = [(name, p) for name, p in actor.named_parameters() if name.startswith(SUBSPACES[subspace])]
    if not named:
        raise ValueError(f"subspace={subspace!r}: the actor has no parameter named "
                         f"{SUBSPACES[subspace]} (a set actor has them)")
    return named


def subspace_parameters(actor: nn.Module, subspace: str) -> list[nn.Parameter]:
    """The actor's parameters that ``subspace`` moves (in ``named_parameters`` order)."""
    return [p for _, p in _named_subspace(actor, subspace)]


def perturbation_scales(actor: nn.Module, subspace: str) -> np.ndarray:
    """Per-parameter scale of the subspace's perturbations and steps (in
    :func:`subspace_parameters` order): 1 for the affine subspace's parameters and for every
    vector, ``1 / sqrt(fan_in)`` for a weight matrix outside it, so that moving each of its
    entries by ``sigma`` changes a unit's input about as much as moving a bias by ``sigma``."""
    return np.concatenate([
        np.full(p.numel(), 1.0 if p.dim() == 1 or name.startswith(SUBSPACES["affine"])
                else 1.0 / np.sqrt(p.shape[1]))
        for name, p in _named_subspace(actor, subspace)])


def rank_gradient(paired: np.ndarray, directions: np.ndarray, sigma: float) -> np.ndarray:
    """The ES gradient estimate from the fitness of antithetic pairs (``paired[k]``: the actor
    moved by ``+sigma`` and ``-sigma`` along ``directions[k]``), by centred ranks."""
    ranks = np.empty(paired.size)
    ranks[np.argsort(paired.ravel())] = np.arange(paired.size)
    ranks = (ranks / (paired.size - 1) - 0.5).reshape(paired.shape)
    return ((ranks[:, 0] - ranks[:, 1])[:, None] * directions).sum(0) / (len(paired) * sigma)


def swarm_utilities(actor: nn.Module, config: SwarmConfig, seeds: Sequence[int]) -> np.ndarray:
    """(len(seeds),) the swarm's utility in one episode per seed, every free robot taking the
    actor's argmax (only the free robots are scored). The episodes run in lockstep, one actor
    call a step on the (episodes, robots, obs) batch of all of them: a message-free actor scores
    each robot on its own, a ``comm`` actor exchanges messages within each episode's swarm."""
    worlds = [SwarmWorld(config) for _ in seeds]
    for world, seed in zip(worlds, seeds):
        world.reset(seed)
    while running := [world for world in worlds if not world.done]:
        choices = np.stack([world.robot_target for world in running])  # bound robots keep theirs
        free = ~np.stack([world.robot_bound for world in running])
        obs = np.stack([world.observe() for world in running])
        with th.no_grad():
            choices[free] = actor.logits(th.as_tensor(obs), where=th.as_tensor(free)).argmax(-1).numpy()
        for world, world_choices in zip(running, choices):
            world.step(world_choices)
    return np.array([world.utility().sum() for world in worlds], dtype=float)


class _Scorer:
    """Scores parameter vectors of the subspace on episodes of one config (the swarm's utility
    in each), on its own actor copy."""

    def __init__(self, actor: nn.Module, subspace: str) -> None:
        self.actor = copy.deepcopy(actor)
        self.params = subspace_parameters(self.actor, subspace)

    def __call__(self, job: tuple[np.ndarray, SwarmConfig, list[int]]) -> np.ndarray:
        vector, config, seeds = job
        th.nn.utils.vector_to_parameters(th.as_tensor(vector), self.params)
        return swarm_utilities(self.actor, config, seeds)


_WORKER: dict[str, _Scorer] = {}


def _init_worker(actor: nn.Module, subspace: str) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    th.set_num_threads(1)
    _WORKER["scorer"] = _Scorer(actor, subspace)


def _score(job: tuple[np.ndarray, SwarmConfig, list[int]]) -> np.ndarray:
    return _WORKER["scorer"](job)


@dataclass
class EvolutionProgress:
    """Where :func:`evolve` stands after ``len(history) - 1`` iterations: what it needs to go on
    from there bit for bit (the parameters, Adam's moments, the best validated parameters)."""

    history: list[dict]
    start_theta: np.ndarray
    theta: np.ndarray
    first: np.ndarray
    second: np.ndarray
    best_mean: float
    best_theta: np.ndarray

    @classmethod
    def start(cls, theta: np.ndarray, validation: dict[str, float]) -> EvolutionProgress:
        """Before the first iteration, at ``theta`` validated as ``validation`` (``{}``: not)."""
        best_mean = float(np.mean(list(validation.values()))) if validation else -np.inf
        return cls([{"iteration": 0, **validation}], theta.copy(), theta, np.zeros_like(theta),
                   np.zeros_like(theta), best_mean, theta)


class EvolutionInterrupted(KeyboardInterrupt):
    """Ctrl-C (or SIGTERM turned into it) inside :func:`evolve`: the actor holds the best
    validated parameters so far, ``progress`` the state to go on from."""

    def __init__(self, progress: EvolutionProgress) -> None:
        super().__init__(f"evolution interrupted after {len(progress.history) - 1} iterations")
        self.progress = progress


def scoring(actor: nn.Module, subspace: str, workers: int = 1):
    """``(pool, score)`` for :func:`perturbed_fitness`: a context for the pool of ``workers``
    processes (or none) and a map of jobs to utilities, each on its own copy of ``actor``."""
    if workers == 1:
        return nullcontext(), partial(map, _Scorer(actor, subspace))
    pool = ProcessPoolExecutor(workers, multiprocessing.get_context("spawn"),
                               initializer=_init_worker, initargs=(actor, subspace))
    return pool, partial(pool.map, _score)


def perturbed_fitness(score: Callable, theta: np.ndarray, directions: np.ndarray, sigma: float,
             configs: Sequence[SwarmConfig], seeds: Sequence[Sequence[int]]) -> np.ndarray:
    """Mean NATU of ``theta`` (first), then of ``theta`` moved by ``+sigma`` and ``-sigma`` along
    each direction: on ``seeds[c]`` at ``configs[c]``, the configs weighed alike."""
    from sb3_swarm.evaluation.evaluate import scenario_bounds  # evaluation imports imitation

    vectors = [v.astype(np.float32) for v in [theta] + [
        theta + sign * sigma * d for d in directions for sign in (1, -1)]]
    jobs = [(vector, config, list(config_seeds)) for vector in vectors
            for config, config_seeds in zip(configs, seeds)]
    bounds = [scenario_bounds(config, list(config_seeds)) for config, config_seeds in zip(configs, seeds)]
    utilities = iter(score(jobs))
    return np.array([np.mean([(next(utilities) / bound).mean() for bound in bounds])
                     for _ in vectors])


def _adam(theta: np.ndarray, first: np.ndarray, second: np.ndarray, gradient: np.ndarray,
          learning_rate: float, iteration: int,
          scales: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One Adam step up ``gradient`` (of the scaled coordinates ``theta / scales``): the new
    parameters and moments."""
    first = 0.9 * first + 0.1 * gradient
    second = 0.999 * second + 0.001 * gradient**2
    theta = theta + scales * (learning_rate * (first / (1 - 0.9**iteration)) / (
        np.sqrt(second / (1 - 0.999**iteration)) + 1e-8))
    return theta, first, second


def evolve(actor: nn.Module, configs: Sequence[SwarmConfig],
           settings: EvolutionConfig | None = None, seed: int = 0,
           validation: Sequence[SwarmConfig] = (), validation_scenarios: int = 30,
           workers: int = 1, verbose: int = 0,
           on_iteration: Callable[[dict], None] | None = None,
           progress: EvolutionProgress | None = None) -> list[dict]:
    """Fine-tune ``actor`` in place on the swarm's return; it ends with the parameters of the
    best validation mean NATU seen (the start included), or the last ones without validation.

    Parameters
    ----------
    actor
        A swarm actor with the ``subspace``'s parameters (a ``set`` or ``comm`` actor).
    configs
        Worlds whose episodes are the fitness (every config, ``scenarios`` seeds each).
    settings
        Budgets (:class:`EvolutionConfig`).
    seed
        Fixes the directions and the training scenarios (seeds from ``EVOLUTION_SEED_BASE``).
    validation, validation_scenarios
        As in :func:`~sb3_swarm.imitation.dagger`.
    workers
        Processes scoring side by side (the result does not depend on it).
    on_iteration
        Called with each row of the history as it is made, the start's first (to log it,
        say); a resumed run goes on with the rows after its ``progress``.
    progress
        The :class:`EvolutionProgress` of a run that raised :class:`EvolutionInterrupted` (on
        Ctrl-C) with the same arguments: it goes on from there to the same end, bit for bit.

    Returns
    -------
    One dict per iteration (the first is the start, ``iteration`` 0): ``base`` (the actor's own
    training fitness), ``perturbed`` (the mean of the perturbed ones), ``step`` (distance moved
    from the start), ``seconds`` and, where validated, the validation NATU.

    """
    settings = settings or EvolutionConfig()
    if not configs:
        raise ValueError("evolve needs at least one config to score in")
    if not 0 <= seed < 30:
        raise ValueError(f"seed={seed!r}: must be in [0, 30) (training seeds stay below 90000)")
    params = subspace_parameters(actor, settings.subspace)

    def put(vector: np.ndarray) -> None:
        th.nn.utils.vector_to_parameters(th.as_tensor(vector, dtype=th.float32), params)

    def validated(vector: np.ndarray) -> dict[str, float]:
        put(vector)
        return validate(actor, validation, validation_scenarios, baseline=None)

    if progress is None:
        theta = th.nn.utils.parameters_to_vector(params).detach().double().numpy()
        progress = EvolutionProgress.start(theta, validated(theta) if validation else {})
        if on_iteration is not None:
            on_iteration(progress.history[0])
    elif progress.theta.size != (size := sum(p.numel() for p in params)):
        raise ValueError(f"progress: {progress.theta.size} parameters, {settings.subspace}: {size}")
    history, start_theta = list(progress.history), progress.start_theta
    theta, first, second = progress.theta, progress.first, progress.second
    best_mean, best_theta = progress.best_mean, progress.best_theta
    done, seconds, rng = len(history) - 1, history[-1].get("seconds", 0.0), np.random.default_rng(seed)
    rng.standard_normal((done, settings.pairs, theta.size))  # the directions of the iterations done
    counts = settings.scenario_counts(len(configs))
    scales = perturbation_scales(actor, settings.subspace)
    pool, score = scoring(actor, settings.subspace, workers)
    with pool:
        try:
            for iteration in range(done + 1, settings.iterations + 1):
                clock = time.perf_counter()
                directions = rng.standard_normal((settings.pairs, theta.size))
                seeds = [[EVOLUTION_SEED_BASE + 1000 * seed + n * (iteration - 1) + k for k in range(n)]
                         for n in counts]
                fitness = perturbed_fitness(score, theta, directions * scales, settings.sigma, configs, seeds)
                base, paired = fitness[0], fitness[1:].reshape(settings.pairs, 2)
                theta, first, second = _adam(theta, first, second, rank_gradient(
                    paired, directions, settings.sigma), settings.learning_rate, iteration, scales)
                seconds += time.perf_counter() - clock
                row = {"iteration": iteration, "base": float(base), "perturbed": float(paired.mean()),
                       "step": float(np.linalg.norm(theta - start_theta)), "seconds": seconds}
                if validation and (iteration % settings.validate_every == 0
                                   or iteration == settings.iterations):
                    row.update(validated(theta))
                    mean = float(np.mean([row[k] for k in history[0] if k != "iteration"]))
                    if mean > best_mean:
                        best_mean, best_theta = mean, theta.copy()
                history.append(row)
                progress = EvolutionProgress(list(history), start_theta, theta, first, second,
                                             best_mean, best_theta)
                if on_iteration is not None:
                    on_iteration(row)
                if verbose:
                    print({k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()}, flush=True)
        except KeyboardInterrupt:
            if workers > 1:  # cancel the jobs not started; the running ones finish
                pool.shutdown(wait=True, cancel_futures=True)
            raise EvolutionInterrupted(progress) from None
        finally:  # the last whole iteration's best (or last) parameters
            put(progress.best_theta if validation else progress.theta)
    return history


_MODEL_KEYS = ("scales", "validation_scales", "validation_scenarios", "workers")


def check_evolution_settings(settings: dict) -> None:
    """Refuse (``ValueError``, naming the key) settings that :func:`evolve_model` cannot take."""
    if not isinstance(settings, dict):
        raise ValueError(f"evolution must be a mapping of settings, got {settings!r}")
    known = {f.name for f in dataclasses.fields(EvolutionConfig)} | set(_MODEL_KEYS)
    unknown = sorted(set(settings) - known)
    if unknown:
        raise ValueError(f"unknown evolution setting(s) {unknown}; known: {sorted(known)}")
    for key in ("scales", "validation_scales"):
        scales = settings.get(key)
        if scales is not None and (not isinstance(scales, (list, tuple)) or not scales
                                   or not all(isinstance(scale, str) for scale in scales)):
            raise ValueError(f"evolution.{key}={scales!r}: must be a list of presets such as N60-M10")
    for key in ("validation_scenarios", "workers"):
        value = settings.get(key, 1)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ValueError(f"evolution.{key}={value!r}: must be an integer >= 1")
    config = EvolutionConfig(**{k: v for k, v in settings.items() if k not in _MODEL_KEYS})
    if settings.get("scales") is not None:
        config.scenario_counts(len(settings["scales"]))


def evolve_model(model, scales: Sequence[str] | None = None, seed: int = 0, verbose: int = 0,
                 validation_scales: Sequence[str] = (), validation_scenarios: int = 30,
                 workers: int = 1, progress: EvolutionProgress | None = None,
                 on_iteration: Callable[[dict], None] | None = None, **settings) -> list[dict]:
    """:func:`evolve` a swarm model's actor (after imitation, say); the actor's target network,
    if any, is synchronised and the history kept as ``model.evolution_history``. Interrupted,
    the model keeps where it stopped as ``model.evolution_progress`` (saved with it), for
    ``progress`` to go on from.

    Parameters
    ----------
    model
        The model; its ``swarm_metadata`` fixes the observation fields of the worlds.
    scales
        Presets whose episodes are the fitness; ``None``: the scale the model was built for.
    seed, verbose, workers, progress, on_iteration
        As in :func:`evolve`.
    validation_scales, validation_scenarios
        Presets at which the actor is validated (and the best parameters kept).
    **settings
        :class:`EvolutionConfig` fields (``iterations``, ``pairs``, ``sigma``, ...).
    """
    from sb3_swarm.storage.metadata import preset_configs

    check_evolution_settings({"scales": scales, "validation_scales": list(validation_scales) or None,
                              "validation_scenarios": validation_scenarios, "workers": workers,
                              **settings})
    meta, actor = model.swarm_metadata, swarm_actor(model, "evolve")
    scales = trained_scales(model) if scales is None else scales
    try:
        history = evolve(actor, preset_configs(meta, scales), EvolutionConfig(**settings), seed,
                         preset_configs(meta, validation_scales), validation_scenarios, workers,
                         verbose, on_iteration, progress)
    except EvolutionInterrupted as stop:
        model.evolution_progress, model.evolution_history = stop.progress, stop.progress.history
        raise
    finally:
        sync_actor_target(model)
    model.evolution_progress, model.evolution_history = None, history
    return history
