"""A hand-written decision on lists of the student's bids: what ``message_scope="bids"`` can learn.

    python benchmarks/bid_lists.py policies/seeds/lia_maddpg-imitation-N60-M10.zip --hops 1 3 5 \\
        --scales N30-M5 N60-M10 --scenarios 30 [--validation]
    python benchmarks/bid_lists.py policies/lia_maddpg-comm-N60-M10.zip --run-rounds 0 1 2 3 5

Every free robot bids on each task its student's log-probability of it; after H rounds of
:class:`~sb3_swarm.common.messages.BidConsensus` (each robot keeps, per task, the 11 highest
distinct bids heard, from its ``alpha`` nearest robots' lists) a robot takes its most probable
task among those where fewer robots outbid it than the task has room, and its student's choice
where there is none. No weight is trained: the rule shows what hearing the neighbours' bids is
worth to the message-free student, beside the student itself and cbaa (10 rounds), on the same
held-out scenarios (seeds 100000+; ``--validation``: 90000+).

``--run-rounds K ...`` instead runs a ``message_scope="bids"`` model (the shipped comm zip) with
its lists exchanged K times at run time (trained with its own ``comm_rounds``): what each round
of messages is worth to one trained model.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
import torch

from sb3_swarm.common.messages import BidConsensus
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import HELD_OUT_FIRST_SEED, VALIDATION_FIRST_SEED, evaluate_methods
from sb3_swarm.evaluation.methods import ModelPolicy
from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.storage.metadata import preset_configs

WIDTH = 11  # alpha + 1: every rank a room of up to alpha robots needs


class OutbidRule:
    """The student's choice, restricted to the tasks where it is not outbid (``hops`` rounds)."""

    needs_obs = True

    def __init__(self, actor: torch.nn.Module, hops: int) -> None:
        self.actor, self.consensus = actor, BidConsensus(actor.view, hops, WIDTH)

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        observed = torch.as_tensor(obs, dtype=torch.float32)
        with torch.no_grad():
            logits = self.actor.logits(observed)
            bids = torch.log_softmax(logits, -1)
            winnable = self.consensus(observed, bids)[..., 0] > 0  # margin over the room's last bid
        own = bids.masked_fill(~winnable, float("-inf"))
        choice = torch.where(torch.isfinite(own).any(-1), own.argmax(-1), logits.argmax(-1))
        return np.where(world.robot_bound, world.robot_target, choice.numpy())


def run_rounds(path: str, rounds: list[int], scales: list[str], scenarios: int, first: int) -> None:
    """NATU of the bids model ``path`` with its lists exchanged K times at run time, K in ``rounds``."""
    print("| NATU | " + " | ".join(f"K = {k} at run time" for k in rounds) + " |\n|---|"
          + "---|" * len(rounds))
    model = LIA_MADDPG.load(path, device="cpu")
    for config, scale in zip(preset_configs(model.swarm_metadata, scales), scales):
        cells = []
        for k in rounds:
            model.policy.actor.messages.n_rounds = k
            _, summary = evaluate_methods([("model", ModelPolicy(model, model.swarm_metadata))],
                                          config, n_scenarios=scenarios, first_seed=first)
            cells.append(next(f"{row['natu_mean']:.3f}" for row in summary if row["method"] == "model"))
        print(f"| {scale} | " + " | ".join(cells) + " |", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("model")
    parser.add_argument("--hops", nargs="+", type=int, default=[1, 3, 5])
    parser.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    parser.add_argument("--scenarios", type=int, default=30)
    parser.add_argument("--validation", action="store_true")
    parser.add_argument("--run-rounds", nargs="+", type=int, default=None, metavar="K")
    args = parser.parse_args()
    torch.set_num_threads(1)
    model = LIA_MADDPG.load(args.model, device="cpu")
    first = VALIDATION_FIRST_SEED if args.validation else HELD_OUT_FIRST_SEED
    if args.run_rounds is not None:
        run_rounds(args.model, args.run_rounds, args.scales, args.scenarios, first)
        return
    print(f"| NATU, {args.scenarios} scenarios from seed {first} | " + " | ".join(args.scales)
          + " |\n|---|" + "---|" * len(args.scales))
    table: dict[str, list[str]] = {}
    for config in preset_configs(model.swarm_metadata, args.scales):
        start = time.perf_counter()
        rules = [(f"student, {h} rounds of bid lists", OutbidRule(model.policy.actor, h))
                 for h in args.hops]
        _, summary = evaluate_methods([*rules, args.model, "cbaa"], config,
                                      n_scenarios=args.scenarios, first_seed=first)
        for row in summary:
            if row["method"] != "greedy":
                table.setdefault(row["method"], []).append(f"{row['natu_mean']:.3f}")
        print(f"<!-- N{config.n_robots}-M{config.n_tasks}: {time.perf_counter() - start:.0f} s, "
              f"load {os.getloadavg()[0]:.1f} -->", flush=True)
    for method, cells in table.items():
        print(f"| {method} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
