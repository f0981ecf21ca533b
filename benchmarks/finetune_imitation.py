"""RL fine-tuning of an imitation zip (LIA_MADDPG or LIA_MAPPO), validation NATU against
timesteps (benchmarks/RESULTS.md "RL fine-tuning after imitation").

python benchmarks/finetune_imitation.py ZIP OUT.json [--teacher-kl K --decay D --mode utility|difference
    --critic-only C --actor-lr LR --total T --every E --seed S --preset P --n-steps K --epsilon E]
python benchmarks/finetune_imitation.py ZIP OUT.json --algo lia_mappo [--mode difference
    --critic-only C --actor-lr LR --clip-range R --epochs E --total T --every E --seed S]

LIA_MAPPO: ``--critic-only`` timesteps of value-only training (``actor_learning_starts``), then
PPO at ``--actor-lr`` (one optimizer: the value function learns at that rate too), no entropy
bonus. ``--logit-scale C`` multiplies the actor's output layer by C before RL: the same
argmax (deterministic NATU unchanged), a sharper sampling policy (LIA_MAPPO's rollouts sample
it: at C = 1 they score 0.05 NATU under the argmax policy at N60-M10). The model is saved
after every validation, beside OUT.json (OUT_TIMESTEPS.zip).
"""
import argparse
import json
import time

import torch as th

from sb3_swarm import LIA_MADDPG, LIA_MAPPO, make_swarm_vec_env
from sb3_swarm.envs import make_config
from sb3_swarm.evaluation import ModelPolicy, evaluate_methods


def load_lia_maddpg(a: argparse.Namespace) -> LIA_MADDPG:
    env = make_swarm_vec_env(preset=a.preset, seed=a.seed, reward_mode=a.mode, phi3=0.0, max_tasks=10)
    model = LIA_MADDPG.load(a.zip, env=env, seed=a.seed, learning_starts=600,
                            actor_learning_starts=a.critic_only,
                            buffer_size=200_000, teacher_kl=a.teacher_kl, teacher_kl_decay=a.decay,
                            batch_size=32, gamma=1.0, n_steps=a.n_steps, tau=0.01, exploration_sigma=0.1,
                            exploration_epsilon=a.epsilon, actor_update="expected", gumbel_temperature=0.3,
                            verbose=0)
    for group in model.actor.optimizer.param_groups:  # the zip's optimizer state carries its own
        group["lr"] = a.actor_lr
    return model


def load_lia_mappo(a: argparse.Namespace) -> LIA_MAPPO:
    env = make_swarm_vec_env(preset=a.preset, seed=a.seed, reward_mode=a.mode, phi3=0.0,
                             max_tasks=10, action_type="discrete")
    return LIA_MAPPO.load(a.zip, env=env, seed=a.seed, learning_rate=a.actor_lr,
                          actor_learning_starts=a.critic_only, clip_range=a.clip_range,
                          n_epochs=a.epochs, ent_coef=0.0, gamma=1.0, gae_lambda=0.95, verbose=0)


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("zip")
    p.add_argument("out")
    p.add_argument("--algo", choices=("lia_maddpg", "lia_mappo"), default="lia_maddpg")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--total", type=int, default=180_000)
    p.add_argument("--every", type=int, default=30_000)
    p.add_argument("--teacher-kl", type=float, default=0.0)
    p.add_argument("--decay", type=int, default=0)
    p.add_argument("--mode", default="utility")
    p.add_argument("--critic-only", type=int, default=60_000)
    p.add_argument("--actor-lr", type=float, default=2e-4)
    p.add_argument("--clip-range", type=float, default=0.2)
    p.add_argument("--epochs", type=int, default=5)
    p.add_argument("--logit-scale", type=float, default=1.0)
    p.add_argument("--preset", default="N60-M10")
    p.add_argument("--scenarios", type=int, default=30)
    p.add_argument("--n-steps", type=int, default=25, help="LIA_MADDPG's n-step return")
    p.add_argument("--epsilon", type=float, default=0.02, help="LIA_MADDPG's exploration_epsilon")
    a = p.parse_args()
    th.set_num_threads(1)
    model = load_lia_mappo(a) if a.algo == "lia_mappo" else load_lia_maddpg(a)
    with th.no_grad():
        model.policy.actor.net.out.weight.mul_(a.logit_scale)
        model.policy.actor.net.out.bias.mul_(a.logit_scale)
    model.num_timesteps = 0
    config = make_config(preset=a.preset, reward_mode="utility", phi3=0.0, max_tasks=10,
                         action_type=type(model).action_type)

    def validate() -> float:
        _, summary = evaluate_methods([("m", ModelPolicy(model, model.swarm_metadata))], config,
                                      n_scenarios=a.scenarios, first_seed=90000)
        return next(r["natu_mean"] for r in summary if r["method"] == "m")

    rows = [{"timesteps": 0, a.preset: validate(), "cpu_s": 0.0}]
    start = time.process_time()
    while model.num_timesteps < a.total:
        model.learn(a.every, reset_num_timesteps=False)
        rows.append({"timesteps": model.num_timesteps, a.preset: validate(),
                     "cpu_s": time.process_time() - start})
        print(rows[-1], flush=True)
        json.dump({"args": vars(a), "rows": rows}, open(a.out, "w"))
        model.save(a.out.replace(".json", f"_{model.num_timesteps}.zip"))


if __name__ == "__main__":
    main()
