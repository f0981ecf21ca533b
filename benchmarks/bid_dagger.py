"""DAgger continuation of a student for the auction it bids into (``bid_rounds``): rounds 1+ of
DAgger driven by the student's learned-bid auction (``ZIP+cbaa``, or ``ZIP+price`` with
``--bid-protocol price``), oracle labels; validation NATU of ZIP alone, ZIP+cbaa (10 rounds)
and ZIP+price (30 rounds) before and after (benchmarks/RESULTS.md "Learned bids, trained for
their auction").

python benchmarks/bid_dagger.py ZIP OUT.zip [--scales N60-M10 N45-M6 N150-M10 N240-M8
    --rounds 3 --episodes 24 --epochs 2 --lr 3e-4 --bid-protocol cbaa --bid-rounds 10
    --contest-weight 0 --seed 1 --scenarios 30]
"""
import argparse
import json
import time

import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.evaluation import VALIDATION_FIRST_SEED, evaluate_methods
from sb3_swarm.evaluation.methods import BID_ROUNDS, PRICE_ROUNDS
from sb3_swarm.imitation.dagger import BID_PROTOCOLS, ActorPolicy, DAggerConfig, dagger
from sb3_swarm.storage.metadata import preset_configs


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("zip")
    p.add_argument("out")
    p.add_argument("--scales", nargs="+", default=["N60-M10", "N45-M6", "N150-M10", "N240-M8"])
    p.add_argument("--validation-scales", nargs="+", default=["N30-M5", "N60-M10"])
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--episodes", type=int, default=24)
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--bid-protocol", choices=BID_PROTOCOLS, default="cbaa")
    p.add_argument("--bid-rounds", type=int, default=None, help="default: 10 (cbaa), 30 (price)")
    p.add_argument("--contest-weight", type=float, default=0.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--scenarios", type=int, default=30)
    a = p.parse_args()
    a.bid_rounds = a.bid_rounds or (BID_ROUNDS if a.bid_protocol == "cbaa" else PRICE_ROUNDS)
    th.set_num_threads(1)
    model = LIA_MADDPG.load(a.zip)
    actor, meta = model.policy.actor, model.swarm_metadata
    def validation() -> dict[str, float]:
        result = {}
        for config in preset_configs(meta, a.validation_scales):
            methods = [("alone", ActorPolicy(actor)), ("+cbaa", ActorPolicy(actor, BID_ROUNDS)),
                       ("+price", ActorPolicy(actor, PRICE_ROUNDS, "price"))]
            _, summary = evaluate_methods(methods, config, n_scenarios=a.scenarios,
                                          first_seed=VALIDATION_FIRST_SEED)
            for row in summary:
                result[f"N{config.n_robots}-M{config.n_tasks} {row['method']}"] = row["natu_mean"]
        return result

    before = validation()
    print(json.dumps({"before": before}), flush=True)
    start = time.perf_counter()
    settings = DAggerConfig(rounds=a.rounds, episodes=a.episodes, epochs=a.epochs,
                            learning_rate=a.lr, bid_rounds=a.bid_rounds, bid_protocol=a.bid_protocol,
                            contest_weight=a.contest_weight)
    history = dagger(actor, preset_configs(meta, a.scales), "oracle", settings, seed=a.seed, verbose=1)
    seconds = time.perf_counter() - start
    model.policy.actor_target.load_state_dict(actor.state_dict())
    model.imitation_history = [*getattr(model, "imitation_history", []), *history]
    model.save(a.out)
    print(json.dumps({"after": validation(), "dagger_s": seconds, "args": vars(a)}), flush=True)


if __name__ == "__main__":
    main()
