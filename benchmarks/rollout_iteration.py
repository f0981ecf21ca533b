"""Policy iteration by rollouts on an imitation zip: validation NATU per round
(benchmarks/RESULTS.md "Policy iteration by rollouts").

python benchmarks/rollout_iteration.py ZIP OUT_DIR [--scales N30-M5 N60-M10 --rounds R
    --episodes E --label-every K --candidates C --horizon H --repeat W --epochs P --lr LR
    --workers 2 --seed S --validation-scenarios V]

Writes OUT_DIR/history.json (round -1: the zip as loaded) after each round and
OUT_DIR/round_R.zip (the model with its actor after round R).
"""
import argparse
import json
import os
import time
from pathlib import Path

import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.imitation.rollout import RolloutConfig, rollout_iteration
from sb3_swarm.storage.metadata import preset_configs


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("zip")
    p.add_argument("out")
    p.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    p.add_argument("--validation-scales", nargs="+", default=["N30-M5", "N60-M10"])
    p.add_argument("--validation-scenarios", type=int, default=30)
    p.add_argument("--rounds", type=int, default=3)
    p.add_argument("--episodes", type=int, default=40)
    p.add_argument("--label-every", type=int, default=3)
    p.add_argument("--candidates", type=int, default=10)
    p.add_argument("--horizon", type=int, default=150)
    p.add_argument("--repeat", type=int, default=4)
    p.add_argument("--epochs", type=int, default=2)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args()
    th.set_num_threads(1)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    model = LIA_MADDPG.load(a.zip)
    meta = model.swarm_metadata
    settings = RolloutConfig(rounds=a.rounds, episodes=a.episodes, label_every=a.label_every,
                             candidates=a.candidates, horizon=a.horizon, improved_repeat=a.repeat,
                             epochs=a.epochs, learning_rate=a.lr)

    start = time.perf_counter()
    before = validate(model.policy.actor, preset_configs(meta, a.validation_scales), a.validation_scenarios)
    history = [{"round": -1, **before, "wall_s": time.perf_counter() - start}]
    print(json.dumps(history[0]), flush=True)

    def save(row: dict) -> None:
        history.append({**row, "wall_s": time.perf_counter() - start})
        print(json.dumps(history[-1]), flush=True)
        model.policy.actor_target.load_state_dict(model.policy.actor.state_dict())
        model.save(out / f"round_{row['round']}.zip")
        tmp = out / "history.json.tmp"
        tmp.write_text(json.dumps({"args": vars(a), "history": history}, indent=1))
        os.replace(tmp, out / "history.json")

    rollout_iteration(model.policy.actor, preset_configs(meta, a.scales), settings, seed=a.seed,
                      validation=preset_configs(meta, a.validation_scales),
                      validation_scenarios=a.validation_scenarios, workers=a.workers, on_round=save)


if __name__ == "__main__":
    main()
