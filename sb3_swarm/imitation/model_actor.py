"""What a pre-training step (imitation, evolution strategies) needs from an SB3 swarm model:
its actor, the presets it was built for, and its target actor kept in step."""

from __future__ import annotations

from torch import nn


def swarm_actor(model, purpose: str) -> nn.Module:
    """The model's actor with ``logits``; refused (``ValueError``, saying ``purpose``) without."""
    actor = getattr(model.policy, "actor", None)
    if actor is None or not hasattr(actor, "logits"):
        raise ValueError(f"{type(model).__name__} has no swarm actor with logits to {purpose}")
    return actor


def trained_scales(model) -> list[str]:
    """The preset the model was built for, as a one-element list (``["N60-M10"]``)."""
    meta = model.swarm_metadata
    return [f"N{meta['trained_n_robots']}-M{meta['trained_n_tasks']}"]


def sync_actor_target(model) -> None:
    """Copy the actor's weights into its target network, if the model has one."""
    target = getattr(model.policy, "actor_target", None)
    if target is not None:
        target.load_state_dict(model.policy.actor.state_dict())
