"""Validation NATU of the README snippet's LIA_MADDPG against timesteps, for before/after
comparisons of learning per gradient step (run it with PYTHONPATH on either tree).

python benchmarks/throughput/validation_curve.py SEED PRESET TOTAL EVERY OUT.json [REWARD_MODE]

REWARD_MODE: the env's ``reward_mode`` for training (``utility``, the default, or ``difference``);
validation always scores NATU, whatever the training reward.
"""
import json
import sys
import time

import torch as th

from sb3_swarm import LIA_MADDPG, make_swarm_vec_env
from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods


def main() -> None:
    seed, preset, out = int(sys.argv[1]), sys.argv[2], sys.argv[5]
    total, every = int(sys.argv[3]), int(sys.argv[4])
    reward_mode = sys.argv[6] if len(sys.argv) > 6 else "utility"
    th.set_num_threads(1)
    venv = make_swarm_vec_env(preset=preset, seed=seed, reward_mode=reward_mode, phi3=0.0)
    n = venv.n_robots
    model = LIA_MADDPG("MlpPolicy", venv, learning_rate=1e-3, actor_learning_rate=2e-3, tau=0.01,
                       batch_size=32, gamma=1.0, n_steps=25, learning_starts=100 * n,
                       buffer_size=100_000, exploration_sigma=0.1, exploration_epsilon=0.02,
                       actor_update="expected", gumbel_temperature=0.3,
                       policy_kwargs=dict(hidden=128, n_hidden=2), seed=seed)
    config = make_config(preset=preset, reward_mode="utility", phi3=0.0)
    rows, start = [], time.process_time()
    while model.num_timesteps < total:
        model.learn(every, reset_num_timesteps=False)
        _, summary = evaluate_methods([("lia", ModelPolicy(model, model.swarm_metadata))], config,
                                      n_scenarios=20, first_seed=90000)
        natu = next(r["natu_mean"] for r in summary if r["method"] == "lia")
        rows.append({"timesteps": model.num_timesteps, "natu": natu, "cpu_s": time.process_time() - start})
        print(rows[-1], flush=True)
    json.dump(rows, open(out, "w"))


if __name__ == "__main__":
    main()
