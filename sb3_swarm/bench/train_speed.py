"""Training throughput of every learner against the world, then update cost versus N: LIA_MADDPG per
critic input (and replay bytes), QMIX, LINDA_QMIX, MAAC, LIA_MAAC."""

from __future__ import annotations

import time

import numpy as np
import torch as th

from sb3_swarm.bench.learner_speed import format_learner_table, run_learner_benchmark
from sb3_swarm.envs import make_swarm_vec_env
from sb3_swarm.lia_maddpg import LIA_MADDPG
from sb3_swarm.maac import LIA_MAAC, MAAC


def warmed_up_model(cls: type, n_robots: int, n_tasks: int, batch_size: int, action_type: str,
                    **kwargs) -> object:
    """A ``cls`` model on a fresh swarm VecEnv whose buffer holds 40 swarm steps of warm-up."""
    env = make_swarm_vec_env(n_robots=n_robots, n_tasks=n_tasks, seed=0, action_type=action_type)
    model = cls("MlpPolicy", env, batch_size=batch_size, learning_starts=n_robots * 40,
                buffer_size=n_robots * 2000, seed=0, **kwargs)
    model.learn(n_robots * 40)
    model.train(1, batch_size)
    return model


def median_grad_step(model, batch_size: int, repeats: int) -> float:
    """Median seconds of one gradient step of a warmed-up model."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        model.train(1, batch_size)
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def measure_update(n_robots: int, critic_input: str, n_tasks: int = 10, batch_size: int = 32,
                   repeats: int = 5) -> dict:
    """Median seconds per gradient step and per env step (with one gradient step)."""
    model = warmed_up_model(LIA_MADDPG, n_robots, n_tasks, batch_size, "continuous",
                            critic_input=critic_input)
    env = model.get_env()
    grad_step = median_grad_step(model, batch_size, repeats)
    start = time.perf_counter()
    model.learn(n_robots * repeats, reset_num_timesteps=False)
    env_step = (time.perf_counter() - start) / repeats
    buffer = model.replay_buffer
    stored = buffer.pos * buffer.n_envs
    raw = env.observation_space.shape[0] * 4
    return {"n_robots": n_robots, "critic_input": critic_input,
            "grad_step_s": grad_step, "env_step_s": env_step,
            "buffer_bytes_per_transition": buffer.nbytes() / (buffer.buffer_size * buffer.n_envs),
            "raw_obs_bytes": raw, "stored_transitions": stored}


def run_train_benchmark(sizes=(30, 90, 300), critic_inputs=("lia", "global_mean", "joint"),
                        batch_size: int = 32, repeats: int = 5) -> list[dict]:
    """Every (critic_input, N) pair, with the growth of each critic's cost from the smallest N."""
    th.set_num_threads(1)
    rows = [measure_update(n, ci, batch_size=batch_size, repeats=repeats)
            for ci in critic_inputs for n in sizes]
    for row in rows:
        base = next(r for r in rows if r["critic_input"] == row["critic_input"]
                    and r["n_robots"] == sizes[0])
        row["growth_vs_smallest"] = row["grad_step_s"] / base["grad_step_s"]
        row["n_ratio"] = row["n_robots"] / sizes[0]
        row["ratio_vs_lia"] = row["grad_step_s"] / next(
            r["grad_step_s"] for r in rows if r["critic_input"] == "lia"
            and r["n_robots"] == row["n_robots"]) if "lia" in critic_inputs else float("nan")
    return rows


def measure_qmix_update(n_robots: int, algo: str, n_tasks: int = 10, batch_size: int = 32,
                        repeats: int = 5) -> dict:
    """Median seconds per gradient step of QMIX or LINDA_QMIX (``algo``) at ``n_robots``."""
    from sb3_swarm.algorithms import ALGORITHMS

    model = warmed_up_model(ALGORITHMS[algo].cls, n_robots, n_tasks, batch_size, "discrete")
    return {"algo": algo, "n_robots": n_robots, "grad_step_s": median_grad_step(model, batch_size, repeats)}


def run_qmix_benchmark(sizes=(30, 90, 300), algos=("qmix", "linda_qmix"), batch_size: int = 32,
                       repeats: int = 5) -> list[dict]:
    """QMIX and LINDA_QMIX gradient steps at each N, with each one's growth from the smallest N
    (LINDA's awareness covers the alpha nearest neighbours: it must stay near-linear in N)."""
    th.set_num_threads(1)
    rows = [measure_qmix_update(n, algo, batch_size=batch_size, repeats=repeats)
            for algo in algos for n in sizes]
    for row in rows:
        base = next(r for r in rows if r["algo"] == row["algo"] and r["n_robots"] == sizes[0])
        row["growth_vs_smallest"] = row["grad_step_s"] / base["grad_step_s"]
        row["n_ratio"] = row["n_robots"] / sizes[0]
        row["ratio_vs_qmix"] = row["grad_step_s"] / next(
            r["grad_step_s"] for r in rows if r["algo"] == "qmix"
            and r["n_robots"] == row["n_robots"]) if "qmix" in algos else float("nan")
    return rows


def run_maac_benchmark(sizes=(30, 90, 300), n_tasks: int = 10, batch_size: int = 32,
                       repeats: int = 5) -> list[dict]:
    """Median seconds per MAAC (dense attention) and LIA_MAAC (related set) gradient step,
    critic and actor, after a warm-up of uniform random tasks; growth from the smallest N."""
    th.set_num_threads(1)
    rows = []
    for cls in (LIA_MAAC, MAAC):
        for n in sizes:
            model = warmed_up_model(cls, n, n_tasks, batch_size, "discrete")
            rows.append({"algo": model.algo_name, "n_robots": n,
                         "grad_step_s": median_grad_step(model, batch_size, repeats)})
    for row in rows:
        base = next(r for r in rows if r["algo"] == row["algo"])
        row["growth_vs_smallest"] = row["grad_step_s"] / base["grad_step_s"]
        row["n_ratio"] = row["n_robots"] / sizes[0]
    return rows


def run_attention_benchmark(sizes=(100, 300, 1000), n_tasks: int = 10, batch_size: int = 8,
                            repeats: int = 3) -> list[dict]:
    """Median seconds of one forward and backward pass of the critic's attention alone, on
    swarm observations with uniform random tasks: MAAC's dense attention, LIA_MAAC's related
    set as masked dense attention, and as gathered nearest robots plus per-task blocks."""
    th.set_num_threads(1)
    rows = []
    for n in sizes:
        env = make_swarm_vec_env(n_robots=n, n_tasks=n_tasks, seed=0, action_type="discrete")
        critic = MAAC("MlpPolicy", env, attention="lia", seed=0).critic
        obs = th.as_tensor(env.reset()).reshape(1, n, -1).expand(batch_size, -1, -1)
        actions = th.randint(0, n_tasks, (batch_size, n))
        tasks = critic.view.per_task(obs)[..., 6:]
        _, query, key, value = (x.detach().requires_grad_() for x in critic.encode(obs, actions, tasks))
        paths = {"maac dense": critic._dense, "lia masked dense": critic._related_masked,
                 "lia gathered": critic._related_gathered}
        for name, attend in paths.items():
            times = []
            for _ in range(repeats):
                start = time.perf_counter()
                inputs = (query, key, value) if name == "maac dense" else (obs, actions, query, key, value)
                attend(*inputs).sum().backward()
                times.append(time.perf_counter() - start)
            rows.append({"attention": name, "n_robots": n, "seconds": float(np.median(times))})
    for row in rows:
        base = next(r for r in rows if r["attention"] == row["attention"])
        row["growth_vs_smallest"] = row["seconds"] / base["seconds"]
        row["n_ratio"] = row["n_robots"] / sizes[0]
    return rows


def main() -> None:
    print("Training throughput, one torch thread (swarm steps per second of learn: env step "
          "plus its gradient work; the world alone measured in the same run):\n")
    print(format_learner_table(run_learner_benchmark()))
    print()
    rows = run_train_benchmark()
    print("| critic | N | grad step (ms) | env step incl. 1 update (ms) | growth vs N=30 | N ratio "
          "| vs lia | buffer B/transition | raw obs B |")
    print("|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['critic_input']} | {r['n_robots']} | {r['grad_step_s'] * 1e3:.1f} | "
              f"{r['env_step_s'] * 1e3:.1f} | {r['growth_vs_smallest']:.2f}x | {r['n_ratio']:.0f}x | "
              f"{r['ratio_vs_lia']:.2f} | {r['buffer_bytes_per_transition']:.0f} | {r['raw_obs_bytes']} |")
    print("\n| algo | N | grad step (ms) | grad steps/s | growth vs smallest N | N ratio |")
    print("|---|---|---|---|---|---|")
    for r in run_maac_benchmark():
        print(f"| {r['algo']} | {r['n_robots']} | {r['grad_step_s'] * 1e3:.1f} | "
              f"{1 / r['grad_step_s']:.1f} | {r['growth_vs_smallest']:.2f}x | {r['n_ratio']:.0f}x |")
    print("\n| attention alone, forward + backward | N | ms | growth vs smallest N | N ratio |")
    print("|---|---|---|---|---|")
    for r in run_attention_benchmark():
        print(f"| {r['attention']} | {r['n_robots']} | {r['seconds'] * 1e3:.1f} | "
              f"{r['growth_vs_smallest']:.2f}x | {r['n_ratio']:.0f}x |")

    print()
    print("| algo | N | grad step (ms) | grad steps/s | growth vs N=30 | N ratio | vs qmix |")
    print("|---|---|---|---|---|---|---|")
    for r in run_qmix_benchmark():
        print(f"| {r['algo']} | {r['n_robots']} | {r['grad_step_s'] * 1e3:.1f} | "
              f"{1 / r['grad_step_s']:.1f} | {r['growth_vs_smallest']:.2f}x | {r['n_ratio']:.0f}x | "
              f"{r['ratio_vs_qmix']:.2f} |")


if __name__ == "__main__":
    main()
