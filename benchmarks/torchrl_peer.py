"""A peer's implementation on the swarm env: TorchRL's multi-agent PPO (MAPPO, parameter sharing)
trained on N30-M5 through TorchRL's own ``PettingZooWrapper``, scored by this project's
evaluation (benchmarks/RESULTS.md "TorchRL peer (issue 23)").

BenchMARL is not used: benchmarl 1.5.2 needs torchrl < 0.12, and benchmarl 1.5.1 installs
beside torchrl 0.15 but fails at import (``torchrl.collectors.SyncDataCollector`` is gone), so
this is TorchRL's MAPPO recipe (the multi-agent PPO tutorial): a shared ``MultiAgentMLP`` actor
on each robot's observation, a centralised shared ``MultiAgentMLP`` critic on all robots'
observations, GAE, ``ClipPPOLoss``, one ``Collector`` (``--critic ippo``: the critic on each
robot's own observation, TorchRL's IPPO). The reward settings and PPO
hyperparameters are those of zoo_configs/mappo.yml's N30-M5 entry; one timestep is one robot
transition (a swarm step of N robots is N timesteps, as SB3 counts them).

    python benchmarks/torchrl_peer.py train --timesteps 900000 --seed 0 --out runs/peer/torchrl_mappo.pt
    python benchmarks/torchrl_peer.py evaluate runs/peer/torchrl_mappo.pt --env N30-M5 \\
        --methods logs/mappo/N30-M5_1/N30-M5.zip random greedy greedy_utility local_auction cbaa oracle

``evaluate`` runs :func:`sb3_swarm.evaluation.evaluate_methods` (what ``sb3-swarm evaluate``
runs) with the peer as a :class:`~sb3_swarm.heuristics.SwarmPolicy` beside the other methods,
on the same held-out scenarios (seeds from 100000), and prints the same table.
"""

from __future__ import annotations

import argparse
import math
import time
import warnings
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from tensordict.nn import TensorDictModule
from torch import nn

from sb3_swarm.envs import make_config, parallel_env
from sb3_swarm.envs.world import SwarmWorld

#: zoo_configs/mappo.yml's N30-M5 env_kwargs: the utility reward without the congestion term
ENV_KWARGS = {"reward_mode": "utility", "phi3": 0.0}


@dataclass
class PeerConfig:
    """PPO settings; the first seven are zoo_configs/mappo.yml's N30-M5 values (in frames of
    one swarm step: 150 frames = one episode = 4,500 transitions; 37 frames ~ 1,125)."""

    frames_per_batch: int = 150
    minibatch_frames: int = 37
    epochs: int = 5
    learning_rate: float = 5e-4
    gamma: float = 1.0
    gae_lambda: float = 0.95
    clip_epsilon: float = 0.2
    entropy_coef: float = 0.01
    hidden: int = 128  # net_arch [128, 128] for actor and critic
    depth: int = 2
    max_grad_norm: float = 0.5  # SB3's and the project's MAPPO default
    normalize_advantage: bool = True  # over every robot's transitions, as the project's MAPPO
    critic: str = "mappo"  # "mappo": centralised on all observations; "ippo": on the robot's own


def make_env(preset: str = "N30-M5", seed: int = 0):
    """The swarm ParallelEnv in TorchRL (discrete task indices; lean infos: no per-step info)."""
    from torchrl.envs import RewardSum, TransformedEnv
    from torchrl.envs.libs.pettingzoo import PettingZooWrapper

    warnings.filterwarnings("ignore", "PettingZoo in TorchRL is tested", UserWarning)
    # advantages are normalised over all robots' transitions together, as SB3 does
    warnings.filterwarnings("ignore", "You requested advantage normalization", UserWarning)
    raw = parallel_env(preset=preset, action_type="discrete", info_level="lean", **ENV_KWARGS)
    if raw.config.max_tasks != raw.config.n_tasks:
        raise ValueError("padded task slots need the action mask of info_level='full'")
    env = PettingZooWrapper(raw, categorical_actions=True, seed=seed)
    return TransformedEnv(env, RewardSum(in_keys=[env.reward_key], out_keys=[("robot", "episode_reward")]))


def actor_net(obs_size: int, n_actions: int, n_agents: int, hidden: int, depth: int) -> nn.Module:
    from torchrl.modules import MultiAgentMLP

    return MultiAgentMLP(
        n_agent_inputs=obs_size,
        n_agent_outputs=n_actions,
        n_agents=n_agents,
        centralized=False,
        share_params=True,
        depth=depth,
        num_cells=hidden,
        activation_class=nn.Tanh,
    )


def train(
    timesteps: int, seed: int = 0, preset: str = "N30-M5", config: PeerConfig | None = None, log=print
) -> tuple[PeerPolicy, dict]:
    """Train TorchRL's MAPPO for ``timesteps`` robot transitions; return the policy and a record."""
    from torchrl.collectors import Collector
    from torchrl.data import LazyTensorStorage, ReplayBuffer, SamplerWithoutReplacement
    from torchrl.modules import MultiAgentMLP, ProbabilisticActor
    from torchrl.objectives import ClipPPOLoss, ValueEstimators

    cfg = config or PeerConfig()
    torch.manual_seed(seed)
    env = make_env(preset, seed)
    n_agents, obs_size = env.observation_spec["robot", "observation"].shape
    n_actions = env.full_action_spec_unbatched[env.action_key].space.n
    batches = max(1, round(timesteps / (cfg.frames_per_batch * n_agents)))
    net = actor_net(obs_size, n_actions, n_agents, cfg.hidden, cfg.depth)
    policy = ProbabilisticActor(
        TensorDictModule(net, in_keys=[("robot", "observation")], out_keys=[("robot", "logits")]),
        spec=env.full_action_spec_unbatched,
        in_keys=[("robot", "logits")],
        out_keys=[env.action_key],
        distribution_class=torch.distributions.Categorical,
        return_log_prob=True,
        log_prob_key=("robot", "sample_log_prob"),
    )
    if cfg.critic not in ("mappo", "ippo"):
        raise ValueError(f"critic={cfg.critic!r}: 'mappo' or 'ippo'")
    critic = TensorDictModule(  # shared; centralised, its value is the same for every robot
        MultiAgentMLP(
            n_agent_inputs=obs_size,
            n_agent_outputs=1,
            n_agents=n_agents,
            centralized=cfg.critic == "mappo",
            share_params=True,
            depth=cfg.depth,
            num_cells=cfg.hidden,
            activation_class=nn.Tanh,
        ),
        in_keys=[("robot", "observation")],
        out_keys=[("robot", "state_value")],
    )
    loss = ClipPPOLoss(
        policy,
        critic,
        clip_epsilon=cfg.clip_epsilon,
        entropy_coeff=cfg.entropy_coef,
        normalize_advantage=cfg.normalize_advantage,
    )
    loss.set_keys(
        reward=env.reward_key,
        action=env.action_key,
        value=("robot", "state_value"),
        sample_log_prob=("robot", "sample_log_prob"),
        done=("robot", "done"),
        terminated=("robot", "terminated"),
    )
    loss.make_value_estimator(ValueEstimators.GAE, gamma=cfg.gamma, lmbda=cfg.gae_lambda)
    optim = torch.optim.Adam(loss.parameters(), cfg.learning_rate)
    collector = Collector(
        env,
        policy,
        frames_per_batch=cfg.frames_per_batch,
        total_frames=batches * cfg.frames_per_batch,
        auto_register_policy_transforms=False,
    )
    buffer = ReplayBuffer(
        storage=LazyTensorStorage(cfg.frames_per_batch),
        sampler=SamplerWithoutReplacement(),
        batch_size=cfg.minibatch_frames,
    )
    start, frames, curve = time.perf_counter(), 0, []
    for k, data in enumerate(collector):
        with torch.no_grad():
            loss.value_estimator(
                data, params=loss.critic_network_params, target_params=loss.target_critic_network_params
            )
        buffer.extend(data.reshape(-1))
        for _ in range(cfg.epochs):
            for _ in range(cfg.frames_per_batch // cfg.minibatch_frames):
                terms = loss(buffer.sample())
                total = terms["loss_objective"] + terms["loss_critic"] + terms["loss_entropy"]
                total.backward()
                nn.utils.clip_grad_norm_(loss.parameters(), cfg.max_grad_norm)
                optim.step()
                optim.zero_grad()
        collector.update_policy_weights_()
        frames += data.numel()
        done = data["next", "done"].squeeze(-1)
        if done.any():  # the robots' mean return over the episodes that ended in this batch
            ret = data["next", "robot", "episode_reward"][done].mean().item()
            curve.append((frames * n_agents, ret))
        if log and (k + 1) % max(1, batches // 10) == 0:
            last = f"{curve[-1][1]:.3f}" if curve else "-"
            log(
                f"[torchrl_peer] {frames * n_agents:,} timesteps, robot return {last}, "
                f"{time.perf_counter() - start:.0f} s"
            )
    collector.shutdown()
    record = {
        "preset": preset,
        "seed": seed,
        "timesteps": frames * n_agents,
        "wall_s": time.perf_counter() - start,
        "config": asdict(cfg),
        "env_kwargs": ENV_KWARGS,
        "net": {
            "obs_size": obs_size,
            "n_actions": n_actions,
            "n_agents": n_agents,
            "hidden": cfg.hidden,
            "depth": cfg.depth,
        },
        "curve": curve,
    }
    return PeerPolicy(net, obs_size), record


class PeerPolicy:
    """The trained actor as a :class:`~sb3_swarm.heuristics.SwarmPolicy`: the argmax of its
    logits over the real task slots for free robots; bound robots keep their target."""

    needs_obs = True
    reward_mode = ENV_KWARGS["reward_mode"]

    def __init__(self, net: nn.Module, obs_size: int) -> None:
        self.net = net
        self.obs_size = obs_size

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        if obs.shape[-1] != self.obs_size:
            raise ValueError(f"observations of {obs.shape[-1]} floats; the actor takes {self.obs_size}")
        with torch.no_grad():
            logits = self.net(torch.as_tensor(obs)).numpy()
        logits[:, ~world.valid_tasks()] = -np.inf
        return np.where(world.robot_bound, world.robot_target, logits.argmax(-1))


def save(path: str, policy: PeerPolicy, record: dict) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    torch.save({"state_dict": policy.net.state_dict(), "record": record}, path)


def load(path: str) -> tuple[PeerPolicy, dict]:
    """The policy and training record saved by :func:`save`."""
    saved = torch.load(path, weights_only=False)
    net_kwargs = saved["record"]["net"]
    net = actor_net(
        net_kwargs["obs_size"],
        net_kwargs["n_actions"],
        net_kwargs["n_agents"],
        net_kwargs["hidden"],
        net_kwargs["depth"],
    )
    net.load_state_dict(saved["state_dict"])
    return PeerPolicy(net.eval(), net_kwargs["obs_size"]), saved["record"]


def evaluate(
    path: str,
    methods: list[str],
    env: str = "N30-M5",
    scenarios: int = 100,
    first_seed: int = 100_000,
    out: str | None = None,
) -> list[dict]:
    """The peer beside ``methods`` on the held-out scenarios, as ``sb3-swarm evaluate`` prints them,
    with a 95 % interval of each method's mean NATU (mean +- 1.96 std / sqrt(scenarios))."""
    from sb3_swarm.evaluation import evaluate_methods, markdown_table, write_results
    from sb3_swarm.evaluation.report import LEGEND

    policy, record = load(path)
    name = f"torchrl_{record['config']['critic']}"  # torchrl_mappo or torchrl_ippo
    config = make_config(preset=env)
    title = f"{env}: {scenarios} scenarios from seed {first_seed}, backend numpy"
    rows, summary = evaluate_methods(
        [(name, policy), *methods], config, n_scenarios=scenarios, first_seed=first_seed
    )
    print(f"\n{title}\n\n{markdown_table(summary)}\n{LEGEND}\n")
    print("| method | NATU mean | 95 % interval of the mean |\n|---|---|---|")
    for row in summary:
        natu = np.array([r["natu"] for r in rows if r["method"] == row["method"]])
        natu = natu[np.isfinite(natu)]
        half = 1.96 * natu.std(ddof=1) / math.sqrt(len(natu)) if len(natu) > 1 else float("nan")
        row["natu_ci95"] = half
        print(
            f"| {row['method']} | {natu.mean():.3f} | {natu.mean() - half:.3f} - {natu.mean() + half:.3f} |"
        )
    if out:
        write_results(out, rows, summary, title)
        print(f"wrote {out}/scenarios.csv, summary.csv, summary.md")
    return summary


def main(argv: list[str] | None = None) -> None:
    from sb3_swarm.heuristics import LADDER

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    tr = sub.add_parser("train", help="train TorchRL's MAPPO and save its actor")
    tr.add_argument("--timesteps", type=int, default=900_000, help="robot transitions")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("--env", default="N30-M5")
    tr.add_argument(
        "--critic",
        default="mappo",
        choices=["mappo", "ippo"],
        help="mappo: centralised critic on all robots' observations (default); ippo: on the robot's own",
    )
    tr.add_argument("--out", default="runs/peer/torchrl_mappo.pt")
    ev = sub.add_parser("evaluate", help="score a saved actor beside other methods")
    ev.add_argument("path")
    ev.add_argument("--env", default="N30-M5")
    ev.add_argument("--methods", nargs="*", default=list(LADDER))
    ev.add_argument("--scenarios", type=int, default=100)
    ev.add_argument("--first-seed", type=int, default=100_000)
    ev.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    if args.command == "train":
        policy, record = train(args.timesteps, args.seed, args.env, PeerConfig(critic=args.critic))
        save(args.out, policy, record)
        print(f"wrote {args.out}: {record['timesteps']:,} timesteps in {record['wall_s']:.0f} s")
    else:
        evaluate(args.path, args.methods, args.env, args.scenarios, args.first_seed, args.out)


if __name__ == "__main__":
    main()
