"""Evolution strategies (antithetic, centred ranks, Adam) on the shipped student's output
layer, layer norms and biases (449 parameters); fitness = mean NATU of the argmax policy on
training scenarios (seeds 60000+, new each iteration); validation every --val-every iterations
(benchmarks/RESULTS.md "Policy iteration by rollouts").

python benchmarks/es_subspace.py ZIP OUT_PREFIX [--pairs 24 --iters 30 --sigma 0.02 --lr 0.01
    --per-scale 2]
"""

import argparse
import json
import multiprocessing
import time
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics import utility_bound
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.imitation.rollout import student_choices
from sb3_swarm.storage.metadata import preset_configs

SUB = ("net.out", "net.norms", "net.inp.bias", "net.layers.0.bias")
G = {}


def init(zip_):
    th.set_num_threads(1)
    m = LIA_MADDPG.load(zip_)
    G["actor"] = m.policy.actor
    G["meta"] = m.swarm_metadata
    G["params"] = [p for n, p in G["actor"].named_parameters() if n.startswith(SUB)]
    G["cfg"] = {}


def set_vec(params, vec):
    th.nn.utils.vector_to_parameters(th.as_tensor(vec), params)


def natu(args):
    vec, scale, seed = args
    actor = G["actor"]
    set_vec(G["params"], vec)
    if scale not in G["cfg"]:
        (G["cfg"][scale],) = preset_configs(G["meta"], [scale])
    w = SwarmWorld(G["cfg"][scale])
    w.reset(seed)
    bound = utility_bound(w)
    while not w.done:
        w.step(student_choices(actor, w, w.observe()))
    return w.utility().sum() / bound


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("zip")
    p.add_argument("out")
    p.add_argument("--pairs", type=int, default=24)
    p.add_argument("--iters", type=int, default=30)
    p.add_argument("--sigma", type=float, default=0.02)
    p.add_argument("--lr", type=float, default=0.01)
    p.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
    p.add_argument("--per-scale", type=int, default=2)
    p.add_argument("--val-every", type=int, default=10)
    a = p.parse_args()
    init(a.zip)
    theta = th.nn.utils.parameters_to_vector(G["params"]).detach().numpy().astype(np.float64)
    theta0 = theta.copy()
    print("dims", theta.size, flush=True)
    pool = ProcessPoolExecutor(
        2, multiprocessing.get_context("spawn"), initializer=init, initargs=(a.zip,)
    )
    rng = np.random.default_rng(0)
    m_, v_ = np.zeros_like(theta), np.zeros_like(theta)
    vcfg = preset_configs(G["meta"], a.scales)
    log = []
    start = time.perf_counter()
    for it in range(a.iters):
        eps = rng.standard_normal((a.pairs, theta.size))
        seeds = [(s, 60000 + it * 100 + k) for s in a.scales for k in range(a.per_scale)]
        jobs = [
            ((theta + sgn * a.sigma * e).astype(np.float32), s, sd)
            for e in eps
            for sgn in (1, -1)
            for s, sd in seeds
        ]
        f = (
            np.array(list(pool.map(natu, jobs, chunksize=4)))
            .reshape(a.pairs, 2, len(seeds))
            .mean(-1)
        )
        diff = f[:, 0] - f[:, 1]
        # centred ranks of all 2P fitnesses
        ranks = np.empty(2 * a.pairs)
        ranks[np.argsort(f.ravel())] = np.arange(2 * a.pairs)
        ranks = (ranks / (2 * a.pairs - 1) - 0.5).reshape(a.pairs, 2)
        grad = ((ranks[:, 0] - ranks[:, 1])[:, None] * eps).sum(0) / (a.pairs * a.sigma)
        # Adam ascent
        m_ = 0.9 * m_ + 0.1 * grad
        v_ = 0.999 * v_ + 0.001 * grad**2
        theta = theta + a.lr * (m_ / (1 - 0.9 ** (it + 1))) / (
            np.sqrt(v_ / (1 - 0.999 ** (it + 1))) + 1e-8
        )
        row = {
            "iter": it,
            "fit_mean": float(f.mean()),
            "diff_abs": float(np.abs(diff).mean()),
            "step": float(np.linalg.norm(theta - theta0)),
            "s": time.perf_counter() - start,
        }
        if (it + 1) % a.val_every == 0:
            set_vec(G["params"], theta.astype(np.float32))
            row.update(
                {k: v for k, v in validate(G["actor"], vcfg, 30).items() if k.startswith("natu")}
            )
            np.save(f"{a.out}_it{it + 1}.npy", theta)
        log.append(row)
        print(json.dumps(row), flush=True)
