"""Method names of ``evaluate`` (docs/design.md §7) resolved to :class:`SwarmPolicy` objects."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from sb3_swarm.common.torch_layers import SwarmActor
from sb3_swarm.envs.config import SwarmConfig
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.heuristics import (
    HEURISTICS,
    PolicyImprovement,
    is_heuristic,
    make_heuristic,
)
from sb3_swarm.heuristics.price_auction import ROUNDS as PRICE_ROUNDS
from sb3_swarm.imitation.dagger import BID_PROTOCOLS, bid_choices
from sb3_swarm.storage.metadata import (
    ModelMismatchError,
    check_compatible,
    config_for_model,
    infer_metadata,
    read_metadata,
)

PI_SUFFIX = "+pi"
BIDS_SUFFIX = "+cbaa"
PRICE_SUFFIX = "+price"
#: cbaa's rounds per step when a model bids in them (``ZIP+cbaa``): the ``cbaa`` rung's default.
BID_ROUNDS = 10


def split_method(name: str) -> tuple[str, str]:
    """``(base, suffixes)`` of a method name: ``"m.zip+cbaa+pi"`` -> ``("m.zip", "+cbaa+pi")``."""
    base = name[: -len(PI_SUFFIX)] if name.endswith(PI_SUFFIX) else name
    for auction in (BIDS_SUFFIX, PRICE_SUFFIX):
        base = base[: -len(auction)] if base.endswith(auction) else base
    return base, name[len(base):]


class ModelPolicy:
    """A saved SB3 model acting deterministically on the swarm's observations.

    Parameters
    ----------
    model
        A loaded SB3 model.
    metadata
        Its swarm metadata (:mod:`sb3_swarm.storage.metadata`).
    """

    needs_obs = True

    def __init__(self, model: Any, metadata: dict[str, Any]) -> None:
        self.model = model
        self.metadata = metadata
        self.reward_mode = metadata.get("reward_mode", "paper")

    def reset(self, seed: int) -> None:
        pass

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        actions, _ = self.model.predict(obs, deterministic=True)
        choices = world.choices_from_actions(actions)
        return np.where(world.robot_bound, world.robot_target, choices)


class LearnedBidAuction:
    """``ZIP+cbaa`` / ``ZIP+price``: an auction's rounds with the model's bids.

    Each free robot bids on every slot of task j its actor's log-probability of j (the
    log-softmax of its logits; a model imitating the oracle bids how likely the oracle is to
    send it there), the rounds settle which robot holds each slot, and a robot that wins
    none takes the model's own choice. The messages are the protocol's, hand-written (each
    of the ``alpha`` nearest robots' lists over all slots, per round); only the bids are
    learned. ``"cbaa"``: cbaa's winning bids and winners (the best pair first); ``"price"``:
    the price auction's prices and holders
    (:func:`~sb3_swarm.heuristics.price_auction.price_auction_choices`, toward the assignment
    of the largest total log-probability).

    Parameters
    ----------
    base
        A model whose policy has a :class:`SwarmActor` ``actor`` (LIA_MADDPG, MADDPG,
        LIA_MAPPO, MAPPO).
    rounds
        Bidding-and-consensus rounds per step (``None``: the protocol's default, 10 for
        cbaa, 30 for the price auction).
    protocol
        ``"cbaa"`` or ``"price"``.
    """

    needs_obs = True

    def __init__(self, base: ModelPolicy, rounds: int | None = None, protocol: str = "cbaa") -> None:
        suffix = {"cbaa": BIDS_SUFFIX, "price": PRICE_SUFFIX}.get(protocol)
        if suffix is None:
            raise ValueError(f"protocol={protocol!r}: must be one of {BID_PROTOCOLS}")
        actor = getattr(getattr(base.model, "policy", None), "actor", None)
        if not isinstance(actor, SwarmActor):
            raise ValueError(f"{suffix} needs a model with per-task logits (a SwarmActor: "
                             f"lia_maddpg, maddpg, lia_mappo, mappo); {type(base.model).__name__} "
                             "has none")
        self.base, self.actor, self.protocol = base, actor, protocol
        self.rounds = rounds or (BID_ROUNDS if protocol == "cbaa" else PRICE_ROUNDS)
        self.reward_mode = base.reward_mode

    def reset(self, seed: int) -> None:
        self.base.reset(seed)

    def act(self, world: SwarmWorld, obs: np.ndarray | None) -> np.ndarray:
        return bid_choices(self.actor, world, obs, self.rounds, self.base.model.device, self.protocol)


def saved_policy_module(path: str) -> str | None:
    """The module of the policy class an SB3 zip was saved with (``stable_baselines3.dqn.policies``)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return json.loads(archive.read("data"))["policy_class"]["__module__"]
    except (OSError, KeyError, TypeError, ValueError, zipfile.BadZipFile):
        return None


def load_model_policy(spec: str, config: SwarmConfig) -> tuple[ModelPolicy, SwarmConfig]:
    """Load ``path.zip`` (written by this project) or ``algo:path.zip`` (plain SB3).

    Returns the policy and the config it runs under (the evaluated scale with the
    model's observation fields).
    """
    from sb3_swarm.algorithms import loadable_classes

    classes = loadable_classes()
    algo, _, path = spec.rpartition(":") if ":" in spec else ("", "", spec)
    if algo and algo.lower() not in classes:
        raise ValueError(f"unknown algorithm {algo!r} in {spec!r}; known: {sorted(classes)}")
    metadata = read_metadata(path)
    if metadata is None and not algo:
        raise ValueError(f"{path} is a plain SB3 zip without swarm metadata: "
                         f"give it as 'algo:{path}' (e.g. dqn:{path})")
    name = (algo or metadata["algo"]).lower()
    if name not in classes:
        raise ValueError(f"{path} was written by unknown algorithm {name!r}")
    written_by = (metadata or {}).get("algo", "").lower()
    if algo and written_by in classes and classes[written_by] is not classes[name]:
        raise ValueError(f"{spec!r} asks for {name}, but {path} was written by {written_by}: "
                         f"give it without the '{algo}:' prefix (its zip names its algorithm)")
    try:
        model = classes[name].load(path, device="cpu")
    except RuntimeError as error:  # torch: the saved networks do not fit this version's
        first = str(error).strip().splitlines()
        raise ValueError(f"cannot load {path} as {name}: its networks do not fit this version "
                         f"of sb3-swarm ({first[1].strip() if len(first) > 1 else first[0]})") from None
    except (AttributeError, KeyError, TypeError, ValueError, AssertionError) as error:
        saved = saved_policy_module(path)
        saved = f" (saved with a policy of {saved})" if saved else ""
        raise ValueError(f"cannot load {path} as {name}{saved}: {type(error).__name__}: "
                         f"{str(error).strip().splitlines()[0]}") from None
    if metadata is None:
        metadata = infer_metadata(model.observation_space.shape[0], model.action_space, config, name)
    try:
        run_config = config_for_model(metadata, config)
    except ModelMismatchError as error:  # more tasks than the model has slots for
        max_tasks = metadata.get("max_tasks")
        raise ModelMismatchError(
            f"{path}: {error}. Evaluate it at M <= {max_tasks} (e.g. --env "
            f"N{config.n_robots}-M{max_tasks}), or train a model with more task slots "
            f"(sb3-swarm train ... --env-kwargs max_tasks:{config.n_tasks})") from None
    check_compatible(metadata, run_config)
    return ModelPolicy(model, metadata), run_config


def resolve_method(name: str, config: SwarmConfig):
    """``(policy, config)`` for a method name: a heuristic or a model path, with an optional
    ``+pi``; a model path also with ``+cbaa`` or ``+price`` before it (:class:`LearnedBidAuction`)."""
    if not isinstance(name, str) or not name:
        raise ValueError(f"invalid method {name!r}")
    base_name, suffixes = split_method(name)
    auction = next((suffix for suffix in (BIDS_SUFFIX, PRICE_SUFFIX) if suffix in suffixes), None)
    if is_heuristic(base_name) and auction is None:
        policy, run_config = make_heuristic(base_name), config
    elif base_name.endswith(".zip") or Path(base_name.rpartition(":")[2]).suffix == ".zip":
        policy, run_config = load_model_policy(base_name, config)
    else:
        raise ValueError(f"unknown method {name!r}: use one of {list(HEURISTICS)} (options as "
                         f"cbaa:rounds=3), a model "
                         f"path (.zip, or algo:path.zip), optionally with '{BIDS_SUFFIX}' or "
                         f"'{PRICE_SUFFIX}' (a model only) and then '{PI_SUFFIX}'")
    if auction is not None:
        policy = LearnedBidAuction(policy, protocol="cbaa" if auction == BIDS_SUFFIX else "price")
    if suffixes.endswith(PI_SUFFIX):
        policy = PolicyImprovement(policy)
    return policy, run_config
