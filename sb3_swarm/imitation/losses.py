"""The losses DAgger fits (:mod:`sb3_swarm.imitation.dagger`): the imitation cross-entropy on
the teacher's choices or on soft targets, the slot-contest term and the price term, and the
loss of a minibatch of swarm steps that combines them."""

from __future__ import annotations

import torch as th
from torch import nn

from sb3_swarm.common.torch_layers import MASKED_LOGIT


def imitation_loss(logits: th.Tensor, learned: th.Tensor) -> th.Tensor:
    """Mean cross-entropy of ``logits`` (F, T) on labels (F,) or on soft targets (F, T; tasks
    of target 0 take no part)."""
    if not learned.is_floating_point():
        return nn.functional.cross_entropy(logits, learned)
    log_probs = th.log_softmax(logits, -1)
    return -th.where(learned > 0, learned * log_probs, 0.0).sum(-1).mean()


def contest_loss(logits: th.Tensor, free: th.Tensor, labels: th.Tensor) -> th.Tensor:
    """The slot-contest term of :class:`~sb3_swarm.imitation.dagger.DAggerConfig`: each free
    robot's bids (log-softmax of its ``logits`` (F, T), the free robots' of ``free`` (B, N)),
    and for every robot the cross-entropy, over the free robots of its swarm step, of the bids
    on its label's task (``labels`` (B, N)): the teacher's assignee of a task should outbid its
    rivals for it."""
    bids = th.log_softmax(logits, -1)
    bids = bids.masked_fill(~th.isfinite(bids), MASKED_LOGIT)
    table = bids.new_full((*free.shape, bids.shape[-1]), MASKED_LOGIT)
    table = table.index_put(free.nonzero(as_tuple=True), bids)
    contest = th.log_softmax(table, dim=1)  # over the robots of each swarm step
    return -contest[free].gather(-1, labels[free][:, None]).mean()


def price_loss(predicted: th.Tensor, prices: th.Tensor) -> th.Tensor:
    """The price term of :class:`~sb3_swarm.imitation.dagger.DAggerConfig`: mean squared
    error of ``predicted`` (F, T) against ``prices`` (F, T; NaN for a task without room) after
    removing each row's mean error over its tasks with room (prices are set up to a constant)."""
    known = th.isfinite(prices)
    error = th.where(known, predicted - prices.nan_to_num(), 0.0)
    count = known.sum(-1, keepdim=True).clamp_min(1)
    centred = th.where(known, error - error.sum(-1, keepdim=True) / count, 0.0)
    return (centred.square().sum(-1) / count[:, 0]).mean()


def price_estimates(actor: nn.Module, obs: th.Tensor, per_task: th.Tensor, free: th.Tensor,
                    price_head: nn.Module | None) -> tuple[th.Tensor, list[th.Tensor]]:
    """A comm actor's message state of ``obs`` (B, N, obs_dim) and the free robots' price
    estimates (F, T) that the price term fits: ``price_head`` of the state (per-task messages)
    or, with ``message_scope="price"``, each round's own estimates (before the first round and
    after each)."""
    state, vectors = actor.messages.rounds_of(obs, per_task)
    if not vectors:
        return state, [price_head(state[free])[..., 0]]
    return state, [vector[free][..., 0] for vector in vectors]


def fitted_scorings(actor: nn.Module, obs: th.Tensor, per_task: th.Tensor, free: th.Tensor,
                    state: th.Tensor | None) -> list[th.Tensor]:
    """The free robots' logits (F, T) that the imitation loss fits: every scoring of a
    :class:`~sb3_swarm.common.torch_layers.SwarmActor` (with ``message_scope="bids"`` the first
    one's too: its log-probabilities are the bids the robots send, so they are taught the
    teacher's choices as well), the logits of any other actor."""
    if hasattr(actor, "scorings"):
        return actor.scorings(obs, per_task, where=free, state=state)
    return [actor.logits(obs, per_task, where=free, state=state)]


def swarm_loss(actor: nn.Module, obs: th.Tensor, free: th.Tensor, labels: th.Tensor,
               targets: th.Tensor | None, prices: th.Tensor | None, contest_weight: float,
               price_weight: float, price_head: nn.Module | None) -> th.Tensor:
    """DAgger's loss on swarm steps ``obs`` (B, N, obs_dim): :func:`imitation_loss` of each of
    :func:`fitted_scorings` (mean) over the ``free`` (B, N) robots, on the teacher's ``labels``
    (B, N) or its soft ``targets`` (B, N, T); plus ``contest_weight`` times :func:`contest_loss`
    on the labels and ``price_weight`` times :func:`price_loss` (mean over the estimates of
    :func:`price_estimates`) on the teacher's ``prices`` (B, T)."""
    per_task = actor.view.per_task(obs)
    state, estimates = price_estimates(actor, obs, per_task, free, price_head) \
        if price_weight else (None, [])
    scorings = fitted_scorings(actor, obs, per_task, free, state)
    learned = labels[free] if targets is None else targets[free]
    loss = th.stack([imitation_loss(scoring, learned) for scoring in scorings]).mean()
    if contest_weight:
        loss = loss + contest_weight * contest_loss(scorings[-1], free, labels)
    if price_weight:
        prices = prices[:, None].expand(*free.shape, -1)[free]
        loss = loss + price_weight * th.stack([price_loss(e, prices) for e in estimates]).mean()
    return loss
