"""Validation NATU of the README snippet's LIA_MADDPG against timesteps, for before/after
comparisons of learning per gradient step (run it with PYTHONPATH on either tree) and for
comparing training rewards and actors from scratch.

python benchmarks/throughput/validation_curve.py SEED PRESET TOTAL EVERY OUT.json \\
    [--reward-mode utility|difference] [--actor-arch per_task|set] [--save MODEL.zip]

The training reward (``--reward-mode``, default ``utility``) changes only what the learner is
paid; validation always scores NATU on 20 validation scenarios (seeds 90000-90019).
"""
import argparse
import json
import time

import torch as th

from sb3_swarm import LIA_MADDPG, make_swarm_vec_env
from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    parser.add_argument("seed", type=int)
    parser.add_argument("preset")
    parser.add_argument("total", type=int)
    parser.add_argument("every", type=int)
    parser.add_argument("out")
    parser.add_argument("--reward-mode", default="utility")
    parser.add_argument("--actor-arch", default="per_task")
    parser.add_argument("--save", default=None, help="save the model at the end here")
    args = parser.parse_args()
    th.set_num_threads(1)
    venv = make_swarm_vec_env(preset=args.preset, seed=args.seed, reward_mode=args.reward_mode, phi3=0.0)
    n = venv.n_robots
    model = LIA_MADDPG("MlpPolicy", venv, learning_rate=1e-3, actor_learning_rate=2e-3, tau=0.01,
                       batch_size=32, gamma=1.0, n_steps=25, learning_starts=100 * n,
                       buffer_size=100_000, exploration_sigma=0.1, exploration_epsilon=0.02,
                       actor_update="expected", gumbel_temperature=0.3,
                       policy_kwargs=dict(hidden=128, n_hidden=2, actor_arch=args.actor_arch),
                       seed=args.seed)
    config = make_config(preset=args.preset, reward_mode="utility", phi3=0.0)
    rows, start = [], time.process_time()
    while model.num_timesteps < args.total:
        model.learn(args.every, reset_num_timesteps=False)
        _, summary = evaluate_methods([("lia", ModelPolicy(model, model.swarm_metadata))], config,
                                      n_scenarios=20, first_seed=90000)
        natu = next(r["natu_mean"] for r in summary if r["method"] == "lia")
        rows.append({"timesteps": model.num_timesteps, "natu": natu, "cpu_s": time.process_time() - start})
        print(rows[-1], flush=True)
    json.dump(rows, open(args.out, "w"))
    if args.save:
        model.save(args.save)


if __name__ == "__main__":
    main()
