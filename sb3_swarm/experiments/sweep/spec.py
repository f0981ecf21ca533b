"""The sweep spec (``sweeps/*.yml``): a grid of (algorithm, scale, training seed), validated.

A spec looks like::

    name: paper                      # default runs dir: runs/<name>
    seeds: 10                        # 0..9, or a list of seeds (< 90000: training seeds)
    scales: [N30-M5, N60-M10]        # where each algorithm is trained
    env_kwargs: {}                   # SwarmConfig overrides for training and evaluation
    heuristics: [greedy, local_auction, cbaa:rounds=3]   # default: the whole ladder
    train: {eval_freq: 25000, eval_episodes: 5, save_freq: 50000}
    eval: {scenarios: 100, first_seed: 100000}
    algorithms:
      lia_maddpg:                    # the run's label (its row in the report)
        algo: lia_maddpg             # optional: the algorithm trained (default: the label)
        conf: zoo_configs/lia_maddpg.yml
        budget: {N30-M5: 90000, N60-M10: 420000}   # timesteps (or one int for every scale)
        wall_clock_cap_s: 3600       # per attempt: a safety net; a capped run is left unfinished
        conf_entry: N30-M5           # optional: the yaml entry for scales it has no entry for
        hyperparams: {}              # optional: -params overrides
        env_kwargs: {}               # optional: SwarmConfig overrides for its training only (a
                                     # model is evaluated with its own observation fields)
    scalability:                     # trained at train_scale, also evaluated at run_scales
      - {train_scale: N60-M10, run_scales: [N30-M5, N100-M8, N300-M10]}
        # optional in an entry: algorithms: [lia_maddpg, ...] (default: every algorithm)

Relative paths are relative to the working directory, as on the ``sb3-swarm train``
command line. Any invalid value raises :class:`SpecError` naming the field.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from sb3_swarm.envs.config import ConfigError, make_config, parse_preset
from sb3_swarm.errors import SwarmError
from sb3_swarm.evaluation import HELD_OUT_FIRST_SEED, VALIDATION_FIRST_SEED
from sb3_swarm.heuristics import HEURISTICS, LADDER, make_heuristic

TOP_KEYS = {"name", "seeds", "scales", "env_kwargs", "heuristics", "train", "eval", "algorithms",
            "scalability"}
ALGO_KEYS = {"algo", "conf", "budget", "wall_clock_cap_s", "conf_entry", "hyperparams", "env_kwargs"}
TRAIN_DEFAULTS = {"eval_freq": 25_000, "eval_episodes": 5, "save_freq": -1}
EVAL_DEFAULTS = {"scenarios": 100, "first_seed": HELD_OUT_FIRST_SEED}


class SpecError(SwarmError, ValueError):
    """An invalid sweep spec; the message names the field."""


@dataclass(frozen=True)
class AlgorithmSpec:
    """How one algorithm of the sweep is trained: ``name`` labels its runs, ``algo`` is the
    registered algorithm trained (``sb3-swarm train --algo``)."""

    name: str
    conf: Path
    budget: dict[str, int]  # scale -> timesteps
    wall_clock_cap_s: float
    conf_entry: str | None = None
    hyperparams: dict[str, Any] = field(default_factory=dict)
    env_kwargs: dict[str, Any] = field(default_factory=dict)  # for training, over the spec's
    algo: str = ""

    def __post_init__(self) -> None:
        if not self.algo:
            object.__setattr__(self, "algo", self.name)


@dataclass(frozen=True)
class RunSpec:
    """One run of the grid: train ``algo`` at ``scale`` with ``seed``, evaluate at ``eval_scales``."""

    algo: AlgorithmSpec
    scale: str
    seed: int
    eval_scales: tuple[str, ...]

    @property
    def key(self) -> str:
        """``<algo>/<scale>/seed<k>``, also the run's folder under the runs dir."""
        return f"{self.algo.name}/{self.scale}/seed{self.seed}"


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep spec (see the module docstring)."""

    path: Path
    name: str
    seeds: tuple[int, ...]
    scales: tuple[str, ...]
    algorithms: tuple[AlgorithmSpec, ...]
    heuristics: tuple[str, ...]
    env_kwargs: dict[str, Any]
    train: dict[str, int]
    eval: dict[str, int]
    scalability: tuple[tuple[str, tuple[str, ...], tuple[str, ...] | None], ...]

    def runs(self) -> list[RunSpec]:
        """Every run of the grid, algorithm-major."""
        def extra(algo: str, scale: str) -> list[str]:
            return [s for train_scale, run_scales, algos in self.scalability if train_scale == scale
                    and (algos is None or algo in algos) for s in run_scales if s != scale]

        return [RunSpec(algo, scale, seed, tuple(dict.fromkeys([scale, *extra(algo.name, scale)])))
                for algo in self.algorithms for scale in self.scales for seed in self.seeds]

    def eval_scales(self) -> list[str]:
        """Every scale something is evaluated at (the heuristics run once at each)."""
        return list(dict.fromkeys(s for run in self.runs() for s in run.eval_scales))


def _fail(path: Path, where: str, message: str) -> SpecError:
    return SpecError(f"{path}: {where}: {message}")


def _int(path: Path, where: str, value: Any, low: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(path, where, f"must be an integer, got {value!r}")
    if low is not None and value < low:
        raise _fail(path, where, f"must be >= {low}, got {value}")
    return value


def _mapping(path: Path, where: str, value: Any, allowed: set[str] | None = None) -> dict:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise _fail(path, where, f"must be a mapping, got {type(value).__name__}")
    unknown = sorted(set(map(str, value)) - allowed) if allowed is not None else []
    if unknown:
        raise _fail(path, where, f"unknown key(s) {unknown}; known: {sorted(allowed)}")
    return dict(value)


def _scale(path: Path, where: str, value: Any) -> str:
    try:
        parse_preset(value)
    except ConfigError as error:
        raise _fail(path, where, str(error)) from None
    return value


def _scales(path: Path, where: str, value: Any) -> tuple[str, ...]:
    if not isinstance(value, list) or not value:
        raise _fail(path, where, f"must be a non-empty list of scales (e.g. [N30-M5]), got {value!r}")
    return tuple(_scale(path, f"{where}[{k}]", s) for k, s in enumerate(value))


def _seeds(path: Path, value: Any) -> tuple[int, ...]:
    if isinstance(value, int) and not isinstance(value, bool):
        value = list(range(_int(path, "seeds", value, 1)))
    if not isinstance(value, list) or not value:
        raise _fail(path, "seeds", f"must be a count or a non-empty list of integers, got {value!r}")
    seeds = tuple(_int(path, f"seeds[{k}]", s, 0) for k, s in enumerate(value))
    if max(seeds) >= VALIDATION_FIRST_SEED:
        raise _fail(path, "seeds", f"training seeds must be < {VALIDATION_FIRST_SEED} (validation "
                                   f"and held-out scenarios start there), got {max(seeds)}")
    if len(set(seeds)) != len(seeds):
        raise _fail(path, "seeds", f"seeds given twice: {list(seeds)}")
    return seeds


def _algorithm(path: Path, name: Any, entry: Any, scales: tuple[str, ...]) -> AlgorithmSpec:
    from sb3_swarm.algorithms import ALGORITHMS, UnknownAlgorithmError

    where = f"algorithms.{name}"
    if not isinstance(name, str) or not name or "/" in name:
        raise _fail(path, where, "a label must be a non-empty string without '/'")
    entry = _mapping(path, where, entry, ALGO_KEYS)
    algo = entry.get("algo", name)
    if algo not in ALGORITHMS:
        raise _fail(path, f"{where}.algo" if "algo" in entry else where,
                    str(UnknownAlgorithmError.naming(algo)))
    for key in ("conf", "budget", "wall_clock_cap_s"):
        if key not in entry:
            raise _fail(path, f"{where}.{key}", "is required")
    conf = Path(str(entry["conf"]))
    if not conf.is_file():
        raise _fail(path, f"{where}.conf", f"no such file: {conf}")
    conf = conf.resolve()  # Ray workers may run elsewhere
    budget = entry["budget"]
    if isinstance(budget, dict):
        missing = sorted(set(scales) - set(budget))
        if missing:
            raise _fail(path, f"{where}.budget", f"no budget for scale(s) {missing}")
        budget = {s: _int(path, f"{where}.budget.{s}", budget[s], 1) for s in scales}
    else:
        budget = dict.fromkeys(scales, _int(path, f"{where}.budget", budget, 1))
    cap = entry["wall_clock_cap_s"]
    if isinstance(cap, bool) or not isinstance(cap, (int, float)) or cap <= 0:
        raise _fail(path, f"{where}.wall_clock_cap_s", f"must be a number of seconds > 0, got {cap!r}")
    conf_entry = entry.get("conf_entry")
    try:
        content = yaml.safe_load(conf.read_text())
    except yaml.YAMLError as error:
        raise _fail(path, f"{where}.conf", f"{conf} is not valid yaml: {error}") from None
    content = content if isinstance(content, dict) else {}
    if conf_entry is not None and conf_entry not in content:
        raise _fail(path, f"{where}.conf_entry", f"{conf} has no entry {conf_entry!r}")
    lacking = [s for s in scales if s not in content and "default" not in content]
    if lacking and conf_entry is None:
        raise _fail(path, f"{where}.conf", f"{conf} has no entry for {lacking}: add one or set "
                                           f"conf_entry")
    hyperparams = _mapping(path, f"{where}.hyperparams", entry.get("hyperparams"))
    env_kwargs = _mapping(path, f"{where}.env_kwargs", entry.get("env_kwargs"))
    try:
        make_config(preset=scales[0], **env_kwargs)
    except ConfigError as error:
        raise _fail(path, f"{where}.env_kwargs", str(error)) from None
    return AlgorithmSpec(name, conf, budget, float(cap), conf_entry, hyperparams, env_kwargs, algo)


def load_spec(path: str | Path) -> SweepSpec:
    """Read and validate a sweep spec file."""
    path = Path(path)
    if not path.is_file():
        raise SpecError(f"sweep spec not found: {path}")
    try:
        raw = yaml.safe_load(path.read_text())
    except yaml.YAMLError as error:
        raise SpecError(f"{path} is not valid yaml: {str(error).splitlines()[0]}") from None
    raw = _mapping(path, "top level", raw, TOP_KEYS)
    for key in ("seeds", "scales", "algorithms"):
        if key not in raw:
            raise _fail(path, key, "is required")
    seeds = _seeds(path, raw["seeds"])
    scales = _scales(path, "scales", raw["scales"])
    algos = _mapping(path, "algorithms", raw["algorithms"])
    if not algos:
        raise _fail(path, "algorithms", "must name at least one algorithm")
    algorithms = tuple(_algorithm(path, name, entry, scales) for name, entry in algos.items())
    heuristics = raw.get("heuristics", list(LADDER))
    if not isinstance(heuristics, list) or not all(isinstance(h, str) for h in heuristics):
        raise _fail(path, "heuristics", f"must be a list of {list(HEURISTICS)}, got {heuristics!r}")
    for k, heuristic in enumerate(heuristics):
        try:
            make_heuristic(heuristic)
        except ValueError as error:
            raise _fail(path, f"heuristics[{k}]", str(error)) from None
    if "greedy" not in heuristics:
        heuristics = ["greedy", *heuristics]  # every table compares against it
    env_kwargs = _mapping(path, "env_kwargs", raw.get("env_kwargs"))
    try:
        make_config(preset=scales[0], **env_kwargs)
    except ConfigError as error:
        raise _fail(path, "env_kwargs", str(error)) from None
    train = {**TRAIN_DEFAULTS, **_mapping(path, "train", raw.get("train"), set(TRAIN_DEFAULTS))}
    for key, value in train.items():
        _int(path, f"train.{key}", value, 1 if key == "eval_episodes" else None)
    evaluation = {**EVAL_DEFAULTS, **_mapping(path, "eval", raw.get("eval"), set(EVAL_DEFAULTS))}
    _int(path, "eval.scenarios", evaluation["scenarios"], 1)
    _int(path, "eval.first_seed", evaluation["first_seed"], HELD_OUT_FIRST_SEED)
    scalability = []
    entries = raw.get("scalability") or []
    if not isinstance(entries, list):
        raise _fail(path, "scalability", "must be a list of {train_scale, run_scales}")
    for k, item in enumerate(entries):
        where = f"scalability[{k}]"
        item = _mapping(path, where, item, {"train_scale", "run_scales", "algorithms"})
        if "train_scale" not in item or "run_scales" not in item:
            raise _fail(path, where, "needs train_scale and run_scales")
        train_scale = _scale(path, f"{where}.train_scale", item["train_scale"])
        if train_scale not in scales:
            raise _fail(path, f"{where}.train_scale", f"{train_scale} is not one of scales {list(scales)}")
        algos = item.get("algorithms")
        if algos is not None:
            known = {a.name for a in algorithms}
            if not isinstance(algos, list) or not algos or not set(algos) <= known:
                raise _fail(path, f"{where}.algorithms", f"must be a list of the spec's algorithms "
                            f"{sorted(known)}, got {algos!r}")
            algos = tuple(algos)
        scalability.append((train_scale, _scales(path, f"{where}.run_scales", item["run_scales"]), algos))
    name = raw.get("name", path.stem)
    if not isinstance(name, str) or not name or "/" in name:
        raise _fail(path, "name", f"must be a non-empty string without '/', got {name!r}")
    return SweepSpec(path, name, seeds, scales, algorithms, tuple(heuristics), env_kwargs, train, evaluation,
                     tuple(scalability))
