"""Env speed (docs/design.md §8): robot-steps per second at N = 30 / 300 / 1000, at three levels.

Run ``python benchmarks/bench_env.py`` (or ``python -m sb3_swarm.bench.env_speed``). Each level
is measured against its own reference in the same run and printed as a ratio:

``world``
    :meth:`SwarmWorld.step` + :meth:`SwarmWorld.observe` (which includes
    :meth:`SwarmWorld.neighbors`), replaying greedy choices recorded beforehand (the heuristic is
    not timed); resets are not timed. Reference: the floor of 500k robot-steps/s at N=300
    (goal: 1M).
``pettingzoo``
    The ParallelEnv's ``step`` (``info_level="lean"`` and ``"full"``, discrete actions),
    replaying recorded greedy action dicts; resets are not timed. Reference: PettingZoo MPE
    ``simple_spread_v3`` (package ``mpe2``) with N agents and N landmarks, random discrete
    actions drawn beforehand; its steps are capped by a time budget and it is skipped above
    ``mpe_max_robots`` (it is O(N^2) in Python: about 2 s a step at N=300). Floor: 100x MPE
    at N=30.
``vec_env``
    ``make_swarm_vec_env(n_robots=N, n_tasks=10, infos=..., monitor=True)``, replaying recorded
    continuous actions; its automatic resets at episode ends are timed, as a learner sees them.
    Reference: the ceiling of the stack itself, a ParallelEnv that does no work (it returns
    precomputed dicts of the same sizes) vectorized through the same SuperSuit path, the same
    :class:`~sb3_swarm.envs.vec_env.SwarmVecEnv` adapter and a VecMonitor. Floor: 50% of the
    ceiling at N=300 with lean infos (goal: 70%).

Rates are medians over repeats (for MPE: the median over its timed steps), timed with
:func:`time.perf_counter`.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import platform
import time
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium
import numpy as np
import supersuit as ss
from pettingzoo import ParallelEnv
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecMonitor

from sb3_swarm.envs import SwarmVecEnv, SwarmWorld, make_config, make_swarm_vec_env, parallel_env
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.heuristics import GreedyPolicy

#: Robot-steps per second that the world must reach at N=300 (floor) and aims at (goal).
WORLD_FLOOR, WORLD_GOAL, WORLD_AT = 500_000.0, 1_000_000.0, 300
#: The ParallelEnv must be this many times faster than MPE at N=30.
PETTINGZOO_FLOOR, PETTINGZOO_AT = 100.0, 30
#: The VecEnv (lean infos) must reach this share of the stack's ceiling at N=300 (floor, goal).
VEC_ENV_FLOOR, VEC_ENV_GOAL, VEC_ENV_AT = 0.5, 0.7, 300
N_TASKS = 10


# ---------------------------------------------------------------------------- timing helpers
def _median_rate(n_robots: int, runs: Sequence[tuple[int, float]]) -> tuple[float, float]:
    """Median robot-steps/s and ms per swarm step over runs of ``(steps, seconds)``."""
    rates = [steps / seconds for steps, seconds in runs]
    per_step = float(np.median(rates))
    return n_robots * per_step, 1e3 / per_step


def _greedy_choices(world: SwarmWorld) -> np.ndarray:
    return GreedyPolicy().act(world, None)


# ---------------------------------------------------------------------------- (a) the world
def _record_world_episodes(config: SwarmConfig, steps: int, seed: int) -> list[tuple[int, list]]:
    """Greedy choice sequences of consecutive episodes (seeds ``seed, seed + 1, ...``),
    at least ``steps`` steps in all."""
    world = SwarmWorld(config)
    episodes, total = [], 0
    while total < steps:
        world.reset(seed)
        choices = []
        while not world.done and total < steps:
            choice = _greedy_choices(world)
            world.step(choice)
            choices.append(choice)
            total += 1
        episodes.append((seed, choices))
        seed += 1
    return episodes


def bench_world(n_robots: int, steps: int, repeats: int, seed: int = 0) -> dict[str, Any]:
    """Robot-steps/s of ``step`` + ``observe`` replaying recorded greedy choices."""
    config = make_config(n_robots=n_robots, n_tasks=N_TASKS)
    episodes = _record_world_episodes(config, steps, seed)
    world = SwarmWorld(config)
    runs, step_ms, observe_ms = [], [], []
    clock = time.perf_counter
    for _ in range(repeats):
        t_step = t_observe = 0.0
        count = 0
        for episode_seed, choices in episodes:
            world.reset(episode_seed)
            world.observe()
            for choice in choices:
                start = clock()
                world.step(choice)
                middle = clock()
                world.observe()
                end = clock()
                t_step += middle - start
                t_observe += end - middle
                count += 1
        runs.append((count, t_step + t_observe))
        step_ms.append(1e3 * t_step / count)
        observe_ms.append(1e3 * t_observe / count)
    rate, ms = _median_rate(n_robots, runs)
    at = n_robots == WORLD_AT
    return _row("world", "step+observe", n_robots, rate, ms, steps=runs[0][0] * repeats,
                reference=f"floor {WORLD_FLOOR / 1e3:.0f}k robot-steps/s (at N={WORLD_AT})",
                reference_rate=WORLD_FLOOR, ratio=rate / WORLD_FLOOR,
                floor=1.0 if at else None, goal=WORLD_GOAL / WORLD_FLOOR if at else None,
                note=f"step {np.median(step_ms):.3f} ms, observe (with neighbors) "
                     f"{np.median(observe_ms):.3f} ms")


# ---------------------------------------------------------------------------- (b) PettingZoo
def _replay_parallel(env: Any, episodes: list[tuple[int, list[dict]]], repeats: int) -> list:
    runs = []
    clock = time.perf_counter
    for _ in range(repeats):
        elapsed, count = 0.0, 0
        for episode_seed, actions in episodes:
            env.reset(seed=episode_seed)
            for action in actions:
                start = clock()
                env.step(action)
                elapsed += clock() - start
                count += 1
        runs.append((count, elapsed))
    return runs


def _record_parallel_episodes(n_robots: int, steps: int, seed: int) -> list[tuple[int, list[dict]]]:
    env = parallel_env(n_robots=n_robots, n_tasks=N_TASKS, action_type="discrete", info_level="lean")
    episodes, total = [], 0
    while total < steps:
        env.reset(seed=seed)
        actions = []
        while env.agents and total < steps:
            action = dict(zip(env.agents, _greedy_choices(env.world).tolist()))
            env.step(action)
            actions.append(action)
            total += 1
        episodes.append((seed, actions))
        seed += 1
    return episodes


def bench_mpe(n_robots: int, steps: int, budget_s: float, seed: int = 0) -> tuple[float, float, int]:
    """MPE ``simple_spread_v3`` with N agents: (robot-steps/s, ms per step, timed steps).

    Random discrete actions drawn beforehand; at most ``steps`` steps and about ``budget_s``
    seconds (at least 2 steps); the rate is the median over the timed steps.
    """
    from mpe2 import simple_spread_v3

    env = simple_spread_v3.parallel_env(N=n_robots, local_ratio=0.5, max_cycles=steps + 1,
                                        continuous_actions=False)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    agents = list(env.agents)
    times: list[float] = []
    started = time.perf_counter()
    while len(times) < steps and (len(times) < 2 or time.perf_counter() - started < budget_s):
        action = dict(zip(agents, rng.integers(0, 5, len(agents)).tolist()))
        start = time.perf_counter()
        env.step(action)
        times.append(time.perf_counter() - start)
    env.close()
    per_step = float(np.median(times))
    return n_robots / per_step, 1e3 * per_step, len(times)


def bench_pettingzoo(n_robots: int, steps: int, repeats: int, mpe: tuple[float, float, int] | str,
                     seed: int = 0) -> list[dict[str, Any]]:
    """Robot-steps/s of the ParallelEnv (lean and full infos) against MPE at the same N.

    ``mpe`` is the result of :func:`bench_mpe`, or the reason it was skipped.
    """
    episodes = _record_parallel_episodes(n_robots, steps, seed)
    rows = []
    for info_level in ("lean", "full"):
        env = parallel_env(n_robots=n_robots, n_tasks=N_TASKS, action_type="discrete",
                           info_level=info_level)
        rate, ms = _median_rate(n_robots, _replay_parallel(env, episodes, repeats))
        at = n_robots == PETTINGZOO_AT
        if isinstance(mpe, str):
            rows.append(_row("pettingzoo", info_level, n_robots, rate, ms, steps=steps * repeats,
                             reference=f"mpe2 simple_spread_v3: skipped ({mpe})"))
            continue
        mpe_rate, mpe_ms, mpe_steps = mpe
        rows.append(_row("pettingzoo", info_level, n_robots, rate, ms, steps=steps * repeats,
                         reference=f"mpe2 simple_spread_v3 ({mpe_ms:.1f} ms/step, {mpe_steps} steps)",
                         reference_rate=mpe_rate, ratio=rate / mpe_rate,
                         floor=PETTINGZOO_FLOOR if at else None))
    return rows


# ---------------------------------------------------------------------------- (c) the VecEnv
class NullParallelEnv(ParallelEnv):
    """A ParallelEnv that does no work: the ceiling of the vectorization stack.

    It has the swarm env's agents, spaces and episode length, and returns precomputed dicts
    of the same sizes (observations as float32 rows, float rewards, bool terminations and
    truncations, empty infos). Fresh info dicts come only at an episode end, where SuperSuit
    writes ``terminal_observation`` into them.
    """

    metadata = {"render_modes": [], "name": "null_swarm_v0", "is_parallelizable": True}

    def __init__(self, config: SwarmConfig, obs_size: int, action_space: gymnasium.Space) -> None:
        self.config = config
        self.render_mode = None
        self.possible_agents = [f"robot_{i}" for i in range(config.n_robots)]
        self.agents: list[str] = []
        self._obs_space = gymnasium.spaces.Box(-2.0, 2.0, (obs_size,), np.float32)
        self._act_space = action_space
        agents = self.possible_agents
        self._obs = dict(zip(agents, np.zeros((len(agents), obs_size), dtype=np.float32)))
        self._rewards = dict.fromkeys(agents, 0.0)
        self._running = dict.fromkeys(agents, False)
        self._ended = dict.fromkeys(agents, True)
        self._infos: dict[str, dict] = {agent: {} for agent in agents}
        self._count = 0

    def observation_space(self, agent: str) -> gymnasium.Space:
        return self._obs_space

    def action_space(self, agent: str) -> gymnasium.Space:
        return self._act_space

    def reset(self, seed: int | None = None, options: dict | None = None):
        self.agents = self.possible_agents[:]
        self._count = 0
        return self._obs, {agent: {} for agent in self.agents}

    def step(self, actions: dict[str, Any]):
        self._count += 1
        if self._count < self.config.max_cycles:
            return self._obs, self._rewards, self._running, self._running, self._infos
        self.agents = []
        return (self._obs, self._rewards, self._ended, self._running,
                {agent: {} for agent in self.possible_agents})


class CeilingVecEnv(SwarmVecEnv):
    """:class:`SwarmVecEnv` over :class:`NullParallelEnv`: the same SuperSuit path and adapter."""

    def __init__(self, config: SwarmConfig, obs_size: int, action_space: gymnasium.Space) -> None:
        self.config = config
        self.n_robots = config.n_robots
        self.n_swarms = 1
        markov = ss.pettingzoo_env_to_vec_env_v1(NullParallelEnv(config, obs_size, action_space))
        self.venv = ss.concat_vec_envs_v1(markov, 1, num_cpus=0, base_class="gymnasium")
        self.swarm_envs = [v.par_env for v in self.venv.vec_envs]
        VecEnv.__init__(self, self.n_robots, self.venv.observation_space, self.venv.action_space)
        self._actions = None


def _replay_vec(venv: VecEnv, actions: list[np.ndarray], repeats: int, seed: int) -> list:
    runs = []
    clock = time.perf_counter
    for _ in range(repeats):
        venv.seed(seed)
        venv.reset()
        start = clock()
        for action in actions:
            venv.step(action)
        runs.append((len(actions), clock() - start))
    return runs


def _record_vec_actions(venv: VecEnv, steps: int, seed: int) -> list[np.ndarray]:
    """Greedy actions as per-task scores (+1 on the choice, -1 elsewhere), ``steps`` steps."""
    inner = venv.unwrapped if isinstance(venv, VecEnvWrapper) else venv
    world = inner.worlds()[0]
    venv.seed(seed)
    venv.reset()
    actions = []
    for _ in range(steps):
        scores = np.full((world.n_robots, world.config.max_tasks), -1.0, dtype=np.float32)
        scores[np.arange(world.n_robots), _greedy_choices(world)] = 1.0
        venv.step(scores)
        actions.append(scores)
    return actions


def bench_vec_env(n_robots: int, steps: int, repeats: int, seed: int = 0) -> list[dict[str, Any]]:
    """Robot-steps/s of the SB3 VecEnv (lean and full infos) against the stack's ceiling."""
    envs = {infos: make_swarm_vec_env(n_robots=n_robots, n_tasks=N_TASKS, infos=infos, monitor=True)
            for infos in ("lean", "full")}
    actions = _record_vec_actions(envs["lean"], steps, seed)
    probe = envs["lean"]
    ceiling = VecMonitor(CeilingVecEnv(probe.unwrapped.config, probe.observation_space.shape[0],
                                       probe.action_space))
    ceiling_rate, ceiling_ms = _median_rate(n_robots, _replay_vec(ceiling, actions, repeats, seed))
    rows = []
    for infos, venv in envs.items():
        rate, ms = _median_rate(n_robots, _replay_vec(venv, actions, repeats, seed))
        at = infos == "lean" and n_robots == VEC_ENV_AT
        rows.append(_row("vec_env", infos, n_robots, rate, ms, steps=steps * repeats,
                         reference=f"ceiling: no-work env, same SuperSuit + SwarmVecEnv + VecMonitor "
                                   f"({ceiling_ms:.3f} ms/step)",
                         reference_rate=ceiling_rate, ratio=rate / ceiling_rate,
                         floor=VEC_ENV_FLOOR if at else None, goal=VEC_ENV_GOAL if at else None))
        venv.close()
    ceiling.close()
    return rows


# ---------------------------------------------------------------------------- the benchmark
def _row(level: str, variant: str, n_robots: int, rate: float, ms: float, steps: int,
         reference: str, reference_rate: float | None = None, ratio: float | None = None,
         floor: float | None = None, goal: float | None = None, note: str = "") -> dict[str, Any]:
    return {"level": level, "variant": variant, "n_robots": n_robots,
            "robot_steps_per_s": rate, "ms_per_step": ms, "timed_steps": steps,
            "reference": reference, "reference_robot_steps_per_s": reference_rate, "ratio": ratio,
            "floor": floor, "goal": goal,
            "meets_floor": None if floor is None or ratio is None else bool(ratio >= floor),
            "meets_goal": None if goal is None or ratio is None else bool(ratio >= goal),
            "note": note}


def run_env_benchmark(sizes: Sequence[int] = (30, 300, 1000), steps: int | None = None,
                      quick: bool = False, repeats: int | None = None, mpe_max_robots: int = 300,
                      mpe_budget_s: float | None = None, seed: int = 0,
                      progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Measure the env at every level and size; one row per (level, variant, N).

    Parameters
    ----------
    sizes
        Swarm sizes N (with 10 tasks).
    steps
        Swarm steps timed per repeat; default 300 (about two greedy episodes), 20 if ``quick``.
    quick
        A smoke run: few steps, two repeats, a short MPE budget.
    repeats
        Repeats per measurement (the median is reported); default 5, 2 if ``quick``.
    mpe_max_robots
        MPE is measured up to this N and skipped above it (about 25 s a step at N=1000).
    mpe_budget_s
        Seconds of MPE steps per N (at least 2 steps); default 6, 0.5 if ``quick``.
    seed
        First scenario seed.
    progress
        Called with a line per finished measurement, e.g. ``print``.

    Returns
    -------
    list of dict
        Keys: ``level``, ``variant``, ``n_robots``, ``robot_steps_per_s``, ``ms_per_step``,
        ``timed_steps``, ``reference``, ``reference_robot_steps_per_s``, ``ratio``, ``floor``,
        ``goal``, ``meets_floor``, ``meets_goal``, ``note``.
    """
    steps = steps if steps is not None else (20 if quick else 300)
    repeats = repeats if repeats is not None else (2 if quick else 5)
    budget = mpe_budget_s if mpe_budget_s is not None else (0.5 if quick else 6.0)
    rows: list[dict[str, Any]] = []
    for n in sizes:
        if importlib.util.find_spec("mpe2") is None:
            mpe: tuple[float, float, int] | str = "mpe2 is not installed: pip install mpe2"
        elif n > mpe_max_robots:
            mpe = f"too slow above N={mpe_max_robots}"
        else:
            mpe = bench_mpe(n, steps, budget, seed)
        size_rows = [bench_world(n, steps, repeats, seed),
                     *bench_pettingzoo(n, steps, repeats, mpe, seed),
                     *bench_vec_env(n, steps, repeats, seed)]
        rows.extend(size_rows)
        if progress is not None:
            for row in size_rows:
                progress(_format_row(row))
    return rows


# ---------------------------------------------------------------------------- output
_HEADER = ("| level | variant | N | robot-steps/s | ms/step | reference | reference robot-steps/s "
           "| ratio | floor | goal | met |")


def _format_row(row: dict[str, Any]) -> str:
    def num(value: float | None, fmt: str) -> str:
        return "-" if value is None else format(value, fmt)

    met = {None: "-", True: "yes", False: "no"}
    status = met[row["meets_floor"]]
    if row["meets_goal"] is not None:
        status += f" / goal {met[row['meets_goal']]}"
    note = f" ({row['note']})" if row["note"] else ""
    return (f"| {row['level']} | {row['variant']}{note} | {row['n_robots']} "
            f"| {row['robot_steps_per_s']:,.0f} | {row['ms_per_step']:.3f} | {row['reference']} "
            f"| {num(row['reference_robot_steps_per_s'], ',.0f')} | {num(row['ratio'], '.3g')} "
            f"| {num(row['floor'], '.3g')} | {num(row['goal'], '.3g')} | {status} |")


def format_table(rows: Sequence[dict[str, Any]]) -> str:
    """The rows as a markdown table."""
    rule = "|" + "---|" * (_HEADER.count("|") - 1)
    return "\n".join([_HEADER, rule] + [_format_row(row) for row in rows])


def machine() -> str:
    """CPU model and core count, for the record."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as cpuinfo:
            model = next(line.split(":", 1)[1].strip() for line in cpuinfo
                         if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return f"{model}, {os.cpu_count()} cores, numpy {np.__version__}, python {platform.python_version()}"


def main(argv: Sequence[str] | None = None) -> list[dict[str, Any]]:
    """Command line: ``python benchmarks/bench_env.py [--sizes 30 300 1000] [--quick]``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[30, 300, 1000])
    parser.add_argument("--steps", type=int, default=None, help="swarm steps timed per repeat")
    parser.add_argument("--repeats", type=int, default=None)
    parser.add_argument("--quick", action="store_true", help="a smoke run")
    parser.add_argument("--mpe-max-robots", type=int, default=300)
    args = parser.parse_args(argv)
    print(f"# env speed on {machine()}")
    print(_HEADER, flush=True)
    rows = run_env_benchmark(sizes=args.sizes, steps=args.steps, quick=args.quick,
                             repeats=args.repeats, mpe_max_robots=args.mpe_max_robots,
                             progress=lambda line: print(line, flush=True))
    print()
    print(format_table(rows))
    return rows


if __name__ == "__main__":
    main()
