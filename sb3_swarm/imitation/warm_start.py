"""A communicating actor that starts as a trained message-free one (issue 22).

``actor_arch="comm"`` scores every task on what ``actor_arch="set"`` reads *and* the robot's
message state. Copying a ``set`` actor's weights into it, with zero weight on the state, gives
a ``comm`` actor whose logits are exactly the ``set`` actor's: DAgger then spends its budget
on what the messages add instead of relearning what one robot sees.
"""

from __future__ import annotations

import torch as th
from torch import nn


def warm_start_comm(comm_actor: nn.Module, set_actor: nn.Module) -> None:
    """Copy ``set_actor``'s weights (a :class:`~sb3_swarm.common.torch_layers.SwarmActor` with
    ``arch="set"``) into ``comm_actor`` (``arch="comm"``, the same hidden sizes and observation
    layout) in place; the columns of the scoring network's input layer that read the message
    state are set to zero, so the two actors' logits agree until the messages are trained.
    The message layers keep their own initialization."""
    if getattr(set_actor, "arch", None) != "set" or getattr(comm_actor, "arch", None) != "comm":
        raise ValueError(f"warm_start_comm copies a 'set' actor into a 'comm' actor; got "
                         f"{getattr(set_actor, 'arch', None)!r} into {getattr(comm_actor, 'arch', None)!r}")
    source, target = set_actor.state_dict(), comm_actor.state_dict()
    for name, value in source.items():
        mine = target.get(name)
        if mine is None:
            raise ValueError(f"warm_start_comm: the comm actor has no parameter {name!r}")
        if name == "net.inp.weight" and mine.shape[1] > value.shape[1]:
            value = th.cat([value, value.new_zeros(value.shape[0], mine.shape[1] - value.shape[1])], 1)
        if mine.shape != value.shape:
            raise ValueError(f"warm_start_comm: {name} is {tuple(value.shape)} in the set actor and "
                             f"{tuple(mine.shape)} in the comm actor (other hidden sizes or layout)")
        target[name] = value
    comm_actor.load_state_dict(target)
