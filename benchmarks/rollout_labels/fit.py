"""Fit the shipped student to saved rollout labels (collect.py) against a KL anchor to itself;
validation NATU (benchmarks/RESULTS.md "Policy iteration by rollouts").

python benchmarks/rollout_labels/fit.py DATA.npz [--ce W --kl W --tau T --min-gain G --lr LR
    --steps S --save OUT.zip]

--tau 0: the best commitment as a hard label; --tau T: softmax(values / T) over the candidates.
"""
import argparse
import copy
import json

import numpy as np
import torch as th

from sb3_swarm import LIA_MADDPG
from sb3_swarm.imitation.dagger import validate
from sb3_swarm.storage.metadata import preset_configs

th.set_num_threads(1)

p = argparse.ArgumentParser()
p.add_argument("data")
p.add_argument("--zip", default="policies/seeds/lia_maddpg-imitation-N60-M10.zip")
p.add_argument("--tau", type=float, default=0.0)  # 0: hard argmax labels
p.add_argument("--min-gain", type=float, default=0.0)
p.add_argument("--ce", type=float, default=1.0)
p.add_argument("--kl", type=float, default=1.0)
p.add_argument("--lr", type=float, default=1e-4)
p.add_argument("--steps", type=int, default=300)
p.add_argument("--batch", type=int, default=256)
p.add_argument("--scales", nargs="+", default=["N30-M5", "N60-M10"])
p.add_argument("--save", default=None)
p.add_argument("--val", type=int, default=30)
a = p.parse_args()
d = np.load(a.data)
m = LIA_MADDPG.load(a.zip)
actor = m.policy.actor
teacher = copy.deepcopy(actor).requires_grad_(False)
obs = th.as_tensor(d["obs"])
tasks = d["tasks"]
values = d["values"]
stud = d["student"]
n = len(obs)
# per-row target over the max_tasks slots
V = np.full((n, 10), -np.inf)
tried = tasks >= 0  # values are padded in step with tasks
V[np.nonzero(tried)[0], tasks[tried]] = values[tried]
best = V.argmax(1)
v_stud = V[np.arange(n), stud]
gain = V.max(1) - np.where(np.isfinite(v_stud), v_stud, V.max(1))
fin = np.isfinite(V)
spread = np.nanmax(np.where(fin, V, np.nan), 1) - np.nanmin(np.where(fin, V, np.nan), 1)
use = (spread > 1e-9) & (gain >= a.min_gain)
print(
    "rows",
    n,
    "used",
    use.sum(),
    "changed",
    (best != stud)[use].mean(),
    "rollout==oracle",
    (best == d["oracle"])[use].mean(),
    "student==oracle",
    (stud == d["oracle"])[use].mean(),
)
if a.tau > 0:
    Z = np.where(fin, V / a.tau, -np.inf)
    Z = Z - Z.max(1, keepdims=True)
    P = np.exp(Z)
    P /= P.sum(1, keepdims=True)
else:
    P = np.zeros((n, 10))
    P[np.arange(n), best] = 1
P = th.as_tensor(P[use], dtype=th.float32)
rows = obs[use]
allobs = th.as_tensor(d["allobs"])
opt = th.optim.Adam(actor.parameters(), lr=a.lr)
rng = np.random.default_rng(0)
cfgs = preset_configs(m.swarm_metadata, a.scales)
actor.train(True)
for _ in range(a.steps):
    i = th.as_tensor(rng.integers(len(rows), size=a.batch))
    j = th.as_tensor(rng.integers(len(allobs), size=4 * a.batch))
    lp = th.log_softmax(actor.logits(rows[i]), -1)
    ce = -(P[i] * th.where(th.isfinite(lp), lp, 0.0)).sum(-1).mean()
    with th.no_grad():
        tl = th.log_softmax(teacher.logits(allobs[j]), -1)
    ml = th.log_softmax(actor.logits(allobs[j]), -1)
    kl = th.where(th.isfinite(tl), tl.exp() * (tl - ml), 0.0).sum(-1).mean()
    loss = a.ce * ce + a.kl * kl
    opt.zero_grad()
    loss.backward()
    opt.step()
actor.train(False)
r = validate(actor, cfgs, a.val)
print(json.dumps({**vars(a), **{k: round(v, 4) for k, v in r.items() if k.startswith("natu")}}))
if a.save:
    m.policy.actor_target.load_state_dict(actor.state_dict())
    m.save(a.save)
