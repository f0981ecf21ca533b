"""Learned messages against their rounds (issue 22): NATU, floats sent, inference time.

    python benchmarks/messages.py --train 0 1 2 --out runs/messages --dagger-rounds 3 \\
        --episodes 8 --epochs 2                      # one short DAgger run per K
    python benchmarks/messages.py --models K=0:runs/messages/comm-K0-w32-robot.zip ... \\
        --scales N30-M5 N60-M10 N100-M8 N300-M10 --scenarios 30 [--speed-only]
    python benchmarks/messages.py --models ... --scales N30-M5 N60-M10 --agreement 10

``--train`` builds each model as ``zoo_configs/lia_maddpg_comm.yml`` does (its N60-M10 entry:
policy, env and imitation scales) with ``comm_rounds`` set to K (and ``--width``,
``--scope``) and a DAgger budget of its own, the same for every K, and saves
``OUT/comm-K<K>-w<width>-<scope>.zip`` (``--teacher H``: DAgger from the heuristic H instead of
the oracle, saved as ``...-<scope>-H.zip``; ``--seed S``: another training seed,
``...-seedS.zip``; ``--tied``: one round's weights for every round, ``...-<scope>-tied...``;
``--warm-start ZIP``: the comm actor starts as the set actor of ZIP, ``...-warm.zip``; ``--lr``:
DAgger's learning rate; ``--contest-weight W``: DAgger's slot-contest term, ``...-contestW.zip``;
``--label-temperature T``: soft targets from the oracle's regrets, ``...-softT.zip``;
``--price-weight W``: messages fitted to the oracle's task prices, ``...-priceW.zip``).
For each model (a LIA_MADDPG zip with ``actor_arch="comm"``, labelled
``LABEL:PATH``):

- NATU on held-out scenarios (seeds 100000+) at each scale (and ``+pi`` with ``--pi``), beside
  cbaa on the same scenarios, and the share of scenarios it beats cbaa in (ties half, the
  better of raw and ``+pi``);
- the floats each robot sends per decision step (``comm_rounds x message_width``, times the
  tasks with per-task messages) beside cbaa's (``rounds x 2 x sum(room)`` at the first step,
  where the room is largest);
- the time of one swarm step of inference (``model.predict`` on every robot's observations,
  neighbour matching included) at N = 60, 300, 1000 (M = 10), median of repeats over states
  of greedy_utility episodes, beside cbaa's ``act`` on the same states (neither counts the
  neighbour search, which ``observe`` does); with the load average.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import torch
import yaml
from ladder import states  # benchmarks/ladder.py: worlds part-way through greedy_utility episodes

from sb3_swarm import make_swarm_vec_env
from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods
from sb3_swarm.heuristics import make_heuristic
from sb3_swarm.imitation import imitate
from sb3_swarm.imitation.dagger import agreement
from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.storage.metadata import preset_configs

CBAA_ROUNDS = 10
RECIPE = "zoo_configs/lia_maddpg_comm.yml"
#: DAgger's optional terms as flags (``--contest-weight W``) and file-name suffixes (``-contestW``).
DAGGER_TERMS = {"contest_weight": "contest", "label_temperature": "soft", "price_weight": "price"}


def train(rounds: list[int], width: int, scope: str, budget: dict, out: str,
          teacher: str | None = None, seed: int = 0, warm_start: str | None = None,
          tied: bool = False) -> None:
    """One DAgger run of the recipe per K in ``rounds``, ``budget`` its rounds / episodes / epochs
    (and learning rate); ``teacher``: a heuristic of :func:`make_heuristic` in place of the
    recipe's oracle; ``warm_start``: a ``set`` actor's zip whose weights the comm actor starts
    from (:func:`warm_start_comm`); ``tied``: one round's weights for every round."""
    entry = yaml.safe_load(open(RECIPE))["N60-M10"]
    os.makedirs(out, exist_ok=True)
    for k in rounds:
        policy_kwargs = {**eval(entry["policy_kwargs"]), "comm_rounds": k, "message_width": width,
                         "message_scope": scope, "message_tied": tied}
        env = make_swarm_vec_env(preset="N60-M10", seed=seed, **entry["env_kwargs"])
        model = LIA_MADDPG(entry["policy"], env, seed=seed, policy_kwargs=policy_kwargs)
        settings = {**{key: value for key, value in entry["imitation"].items() if key != "warm_start"},
                    **budget, **({"teacher": teacher} if teacher else {}),
                    **({"warm_start": warm_start} if warm_start else {})}
        start = time.perf_counter()
        history = imitate(model, seed=seed, **settings)
        taught = f"-{teacher.split(':')[0]}" if teacher else ""
        seeded = f"-seed{seed}" if seed else ""
        warm = "-warm" if warm_start else ""
        shared = "-tied" if tied else ""
        terms = "".join(f"-{suffix}{budget[name]:g}" for name, suffix in DAGGER_TERMS.items()
                        if budget.get(name))
        path = os.path.join(out, f"comm-K{k}-w{width}-{scope}{shared}{taught}{seeded}{warm}{terms}.zip")
        model.save(path)
        print(f"{path}: {history[-1]['samples']} samples, loss {history[-1]['loss']:.3f}, "
              f"{time.perf_counter() - start:.0f} s, load {os.getloadavg()[0]:.1f}", flush=True)


def wins(rows: list[dict], method: str, reference: str) -> float:
    """Share of scenarios in which ``method``'s utility beats ``reference``'s, ties half."""
    utility: dict[str, dict[int, float]] = {}
    for row in rows:
        utility.setdefault(row["method"], {})[row["scenario"]] = row["utility"]
    mine, theirs = utility[method], utility[reference]
    return float(np.mean([1.0 if mine[k] > theirs[k] else 0.5 if mine[k] == theirs[k] else 0.0
                          for k in theirs]))


def cbaa_floats(n_robots: int, n_tasks: int, rounds: int = CBAA_ROUNDS) -> int:
    """Floats a robot sends per step in cbaa at the first step: a bid and a winner per slot."""
    return rounds * 2 * n_tasks * math.ceil(n_robots / n_tasks)


def quality(models: dict[str, str], scales: list[str], scenarios: int, pi: bool) -> None:
    """NATU (raw, and ``+pi`` with ``pi``) and the share of scenarios won against cbaa."""
    header = " | ".join(scales)
    kind = "raw / +pi" if pi else "raw"
    print(f"| model | floats sent per step at {', '.join(scales)} | NATU {kind} (vs cbaa) at "
          f"{header} |\n|---|---|" + "---|" * len(scales))
    cbaa_row: list[str] = []
    cells: dict[str, list[str]] = {label: [] for label in models}
    for scale in scales:
        config = make_config(preset=scale)
        variants = {path: [path, f"{path}+pi"] if pi else [path] for path in models.values()}
        methods = [name for names in variants.values() for name in names] + ["cbaa"]
        start = time.perf_counter()
        rows, summary = evaluate_methods(methods, config, n_scenarios=scenarios)
        natu = {row["method"]: row["natu_mean"] for row in summary}
        for label, path in models.items():
            best = max(variants[path], key=natu.get)
            figures = " / ".join(f"{natu[name]:.3f}" for name in variants[path])
            cells[label].append(f"{figures} ({wins(rows, best, 'cbaa'):.2f})")
        cbaa_row.append(f"{natu['cbaa']:.3f}")
        print(f"<!-- {scale}: {scenarios} scenarios in {time.perf_counter() - start:.0f} s, "
              f"load {os.getloadavg()[0]:.1f} -->", flush=True)
    sizes = [(make_config(preset=s).n_robots, make_config(preset=s).n_tasks) for s in scales]
    for label, path in models.items():
        messages = LIA_MADDPG.load(path, device="cpu").policy.actor.messages
        floats = ", ".join(str(messages.floats_sent(m)) for _, m in sizes)
        print(f"| {label} | {floats} | " + " | ".join(cells[label]) + " |")
    floats = ", ".join(str(cbaa_floats(n, m)) for n, m in sizes)
    print(f"| cbaa (rounds={CBAA_ROUNDS}) | {floats} | " + " | ".join(cbaa_row) + " |")


def oracle_agreement(models: dict[str, str], scales: list[str], scenarios: int) -> None:
    """Share of free robots choosing the oracle's task on episodes each model drives from the
    validation seeds (90000+): how well each imitation generalizes to its own states."""
    print("| model | " + " | ".join(f"agreement with the oracle at {s}" for s in scales)
          + " |\n|---|" + "---|" * len(scales))
    for label, path in models.items():
        model = LIA_MADDPG.load(path, device="cpu")
        configs = preset_configs(model.swarm_metadata, scales)
        shares = [agreement(model.policy.actor, config, range(VALIDATION_FIRST_SEED,
                                                              VALIDATION_FIRST_SEED + scenarios))
                  for config in configs]
        print(f"| {label} | " + " | ".join(f"{share:.3f}" for share in shares) + " |", flush=True)


def median_ms(act, items: list, repeats: int) -> float:
    """Median over ``repeats`` of the mean time of one ``act(item)`` over ``items``, in ms."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        for item in items:
            act(item)
        times.append((time.perf_counter() - start) / len(items))
    return 1e3 * float(np.median(times))


def speed(models: dict[str, str], sizes: list[int], repeats: int) -> None:
    """Inference per swarm step: ``predict`` on the observations (the env's ``observe``, with its
    neighbour search, not counted), and cbaa's ``act`` with the neighbours already found."""
    loaded = {label: LIA_MADDPG.load(path, device="cpu") for label, path in models.items()}
    cbaa = make_heuristic(f"cbaa:rounds={CBAA_ROUNDS}")
    print(f"\nload average at the start {os.getloadavg()[0]:.1f}")
    print("| N (M = 10) | " + " | ".join(f"{label} ms/step" for label in loaded)
          + f" | cbaa rounds={CBAA_ROUNDS} ms/step |\n|---|" + "---|" * (len(loaded) + 1))
    for n in sizes:
        worlds = states(n, 10, 5)
        observations = [world.observe().copy() for world in worlds]
        cells = [median_ms(lambda obs, m=model: m.predict(obs, deterministic=True), observations,
                           repeats) for model in loaded.values()]
        cells.append(median_ms(lambda world: cbaa.act(world, None), worlds, max(1, repeats // 3)))
        print(f"| {n} | " + " | ".join(f"{ms:.1f}" for ms in cells) + " |", flush=True)
    print(f"load average at the end {os.getloadavg()[0]:.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("--models", nargs="+", default=[], metavar="LABEL:PATH")
    parser.add_argument("--train", nargs="+", type=int, default=[], metavar="K")
    parser.add_argument("--width", type=int, default=32)
    parser.add_argument("--scope", default="robot")
    parser.add_argument("--dagger-rounds", type=int, default=3)
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--epochs", type=int, default=2)
    parser.add_argument("--teacher", default=None, help="DAgger teacher (default: the recipe's oracle)")
    parser.add_argument("--seed", type=int, default=0, help="training seed (0: the recipe's)")
    parser.add_argument("--warm-start", default=None, metavar="ZIP",
                        help="start the comm actor from this set actor (saved as ...-warm.zip)")
    parser.add_argument("--tied", action="store_true", help="one round's weights for every round")
    parser.add_argument("--lr", type=float, default=None, help="DAgger learning rate (default 1e-3)")
    for name, suffix in DAGGER_TERMS.items():
        parser.add_argument("--" + name.replace("_", "-"), type=float, default=0.0,
                            help=f"DAggerConfig.{name} (saved as ...-{suffix}X.zip)")
    parser.add_argument("--out", default="runs/messages")
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10", "N100-M8", "N300-M10"])
    parser.add_argument("--scenarios", type=int, default=30)
    parser.add_argument("--sizes", nargs="+", type=int, default=[60, 300, 1000])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--pi", action="store_true", help="also +pi (policy improvement)")
    parser.add_argument("--speed-only", action="store_true")
    parser.add_argument("--agreement", type=int, default=0, metavar="K",
                        help="only the agreement with the oracle on K validation episodes a scale")
    args = parser.parse_args()
    torch.set_num_threads(1)
    if args.train:
        budget = {"rounds": args.dagger_rounds, "episodes": args.episodes, "epochs": args.epochs,
                  **({"learning_rate": args.lr} if args.lr else {}),
                  **{name: getattr(args, name) for name in DAGGER_TERMS if getattr(args, name)}}
        train(args.train, args.width, args.scope, budget, args.out, args.teacher, args.seed,
              args.warm_start, args.tied)
    models = dict(spec.split(":", 1) for spec in args.models)
    if not models:
        return
    if args.agreement:
        oracle_agreement(models, args.scales, args.agreement)
        return
    if not args.speed_only:
        quality(models, args.scales, args.scenarios, args.pi)
    speed(models, args.sizes, args.repeats)


if __name__ == "__main__":
    main()
