"""The paper's evaluation (docs/design.md §6): NATU, NATC, DR over held-out scenarios."""

from __future__ import annotations

import warnings

import numpy as np

from sb3_swarm.envs.backends import check_backend, make_world
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation.methods import resolve_method
from sb3_swarm.evaluation.progress import Progress
from sb3_swarm.heuristics import SwarmPolicy, utility_bound

HELD_OUT_FIRST_SEED = 100_000
VALIDATION_FIRST_SEED = 90_000
SCENARIO_COLUMNS = ("scenario", "seed", "method", "utility", "natu", "natc", "bound_rate",
                    "overfull_bindings")
SUMMARY_COLUMNS = ("method", "n_robots", "n_tasks", "scenarios", "utility_mean", "natu_mean",
                   "natu_std", "natc_mean", "natc_std", "bound_rate_mean", "overfull_mean", "dr",
                   "dr_vs_greedy")


class UndefinedNatuWarning(UserWarning):
    """Some scenarios have U* <= 0, so no NATU; they are counted and left out of its means."""


def run_episode(policy: SwarmPolicy, world: SwarmWorld, seed: int) -> dict[str, float]:
    """Run one scenario to its end; return utility, NATC, binding rate and overfull bindings."""
    world.reset(seed)
    policy.reset(seed)
    while not world.done:
        obs = world.observe() if policy.needs_obs else None
        world.step(policy.act(world, obs))
    cycles = world.config.max_cycles
    bind_step = np.where(world.robot_bind_step >= 0, world.robot_bind_step, cycles)
    return {
        "utility": float(world.utility().sum()),
        "natc": float(bind_step.mean() / cycles),
        "bound_rate": float(world.robot_bound.mean()),
        "overfull_bindings": int((world.robot_bound & ~world.paid).sum()),
    }


def scenario_bounds(config: SwarmConfig, seeds: list[int]) -> np.ndarray:
    """U* of each scenario seed."""
    world = SwarmWorld(config)
    bounds = []
    for seed in seeds:
        world.reset(seed)
        bounds.append(utility_bound(world))
    return np.asarray(bounds)


def evaluate_methods(methods: list, config: SwarmConfig, n_scenarios: int = 100,
                     first_seed: int = HELD_OUT_FIRST_SEED, progress: bool = False,
                     backend: str = "numpy", world_kwargs: dict | None = None,
                     ) -> tuple[list[dict], list[dict]]:
    """Evaluate methods on the same scenarios; return ``(scenario_rows, summary_rows)``.

    Parameters
    ----------
    methods
        Method names (a heuristic of :data:`~sb3_swarm.heuristics.LADDER`, with options as
        ``cbaa:rounds=3``, a model zip, ``algo:path.zip``, a model optionally ``+cbaa``, each
        optionally ``+pi``) or
        ``(name, SwarmPolicy)`` pairs.
        ``greedy`` is always run as the baseline of ``dr_vs_greedy``.
    config
        The scale to evaluate at; models run with their own observation fields.
    n_scenarios, first_seed
        Scenario seeds ``first_seed ... first_seed + n_scenarios - 1``.
    progress
        Show progress over the scenarios (a bar on a terminal, plain lines elsewhere).
    backend, world_kwargs
        ``"numpy"`` or ``"pybullet"`` (physics-integrated motion; ``world_kwargs`` such as
        ``accel_limit`` and ``collisions`` go to it). U* always comes from the scenario itself.

    A scenario with U* <= 0 (no robot can bind with a positive utility) has no NATU: it is
    left out of ``natu_mean`` / ``natu_std``, counted in each summary row's ``natu_excluded``,
    and a :class:`UndefinedNatuWarning` says so.
    """
    if not isinstance(n_scenarios, (int, np.integer)) or n_scenarios < 1:
        raise ValueError(f"n_scenarios={n_scenarios!r}: must be an integer >= 1")
    if not methods:
        raise ValueError("no methods to evaluate")
    check_backend(backend)
    world_kwargs = world_kwargs or {}
    make = lambda run_config: make_world(run_config, backend, **world_kwargs)
    resolved = []
    for method in methods:
        name, policy = method if isinstance(method, tuple) else (method, None)
        if policy is None:
            policy, run_config = resolve_method(name, config)
        else:
            run_config = config
        resolved.append((name, policy, make(run_config)))
    names = [name for name, _, _ in resolved]
    if len(set(names)) != len(names):
        raise ValueError(f"methods given twice: {names}")
    if "greedy" not in names:
        policy, run_config = resolve_method("greedy", config)
        resolved.append(("greedy", policy, make(run_config)))
    seeds = [int(first_seed) + k for k in range(int(n_scenarios))]
    bounds = scenario_bounds(config, seeds)
    unbounded = [seed for seed, bound in zip(seeds, bounds) if not bound > 0]
    if unbounded:
        warnings.warn(f"{len(unbounded)} of {len(seeds)} scenarios have U* <= 0 (no robot can bind "
                      f"with a positive utility): no NATU, left out of the NATU means (seeds "
                      f"{', '.join(map(str, unbounded[:10]))}{', ...' if len(unbounded) > 10 else ''})",
                      UndefinedNatuWarning, stacklevel=2)
    rows = []
    bar = Progress(len(seeds), "[evaluate] scenarios", unit="scenario") if progress else None
    for k, seed in enumerate(seeds):
        for name, policy, world in resolved:
            result = run_episode(policy, world, seed)
            natu = result["utility"] / bounds[k] if bounds[k] > 0 else float("nan")
            rows.append({"scenario": k, "seed": seed, "method": name, "utility": result["utility"],
                         "natu": natu, "natc": result["natc"], "bound_rate": result["bound_rate"],
                         "overfull_bindings": result["overfull_bindings"]})
        if bar is not None:
            bar.update()
    if bar is not None:
        bar.close()
    shown = names if "greedy" in names else names + ["greedy"]
    return rows, summarize(rows, shown, config)


def summarize(rows: list[dict], methods: list[str], config: SwarmConfig) -> list[dict]:
    """One summary row per method, with DR (best of all but the oracle) and DR vs greedy."""
    n_scen = 1 + max(row["scenario"] for row in rows)
    utility = {m: np.full(n_scen, np.nan) for m in methods}
    for row in rows:
        utility[row["method"]][row["scenario"]] = row["utility"]
    contestants = [m for m in methods if m != "oracle"]
    table = np.stack([utility[m] for m in contestants])  # (methods, scenarios)
    best = table == table.max(axis=0, keepdims=True)
    dr_share = (best / best.sum(axis=0, keepdims=True)).mean(axis=1)
    summary = []
    for m in methods:
        mine = [row for row in rows if row["method"] == m]
        natu = np.array([row["natu"] for row in mine])
        defined = bool(np.isfinite(natu).any())
        natc = np.array([row["natc"] for row in mine])
        wins = np.where(utility[m] > utility["greedy"], 1.0,
                        np.where(utility[m] == utility["greedy"], 0.5, 0.0))
        summary.append({
            "method": m, "n_robots": config.n_robots, "n_tasks": config.n_tasks,
            "scenarios": len(mine), "natu_excluded": int(np.isnan(natu).sum()),
            "utility_mean": float(np.mean([row["utility"] for row in mine])),
            "natu_mean": float(np.nanmean(natu)) if defined else float("nan"),
            "natu_std": float(np.nanstd(natu)) if defined else float("nan"),
            "natc_mean": float(natc.mean()), "natc_std": float(natc.std()),
            "bound_rate_mean": float(np.mean([row["bound_rate"] for row in mine])),
            "overfull_mean": float(np.mean([row["overfull_bindings"] for row in mine])),
            "dr": float(dr_share[contestants.index(m)]) if m in contestants else float("nan"),
            "dr_vs_greedy": float(wins.mean()),
        })
    return summary
