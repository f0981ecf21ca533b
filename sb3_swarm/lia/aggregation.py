"""Local Information Aggregation (paper section 3.1, eq. 14-16), batched in torch.

Arrays in, arrays out: this module knows no env. Shapes: ``B`` sampled swarm steps,
``N`` robots, ``F`` features.
"""

from __future__ import annotations

import torch as th


def pairwise_distances(positions: th.Tensor) -> th.Tensor:
    """(B, N, N) Euclidean distances between the robots of each swarm step (``hypot`` of the
    coordinate differences: no (B, N, N, 2) intermediate, 6x faster at N = 300)."""
    x, y = positions[..., 0], positions[..., 1]
    return th.hypot(x[:, :, None] - x[:, None, :], y[:, :, None] - y[:, None, :])


def related_set(distances: th.Tensor, actions: th.Tensor, alpha: int,
                row_actions: th.Tensor | None = None, nearest: th.Tensor | None = None) -> th.Tensor:
    """(B, N, N) bool mask of G_i: the alpha nearest robots of i plus every robot whose
    effective action equals i's, self excluded; (B, N, K, N) for K candidate actions per robot.

    Parameters
    ----------
    distances
        (B, N, N) from :func:`pairwise_distances`.
    actions
        (B, N) effective task index of each robot (column side).
    alpha
        Number of nearest neighbours.
    row_actions
        (B, N) or (B, N, K) the action(s) robot i is evaluated with (row side); defaults to
        ``actions``. The actor update replaces only robot i's action, so rows use the new
        actions and columns the stored ones.
    nearest
        :func:`nearest_robots` of ``distances`` when already computed (they depend on the
        positions only, so one batch needs them once however many actions it scores).
    """
    n = distances.shape[-1]
    row_actions = actions if row_actions is None else row_actions
    candidates = row_actions.dim() == 3
    rows = row_actions if candidates else row_actions[..., None]
    eye = th.eye(n, dtype=th.bool, device=distances.device)[None, :, None, :]
    same = (rows[..., None] == actions[:, None, None, :]) & ~eye  # (B, N, K, N)
    nearest = nearest_robots(distances, alpha) if nearest is None else nearest
    if nearest.shape[-1] > 0:
        near = th.zeros_like(distances, dtype=th.bool).scatter_(-1, nearest, True)
        same = same | near[:, :, None, :]
    return same if candidates else same[:, :, 0]


def nearest_robots(distances: th.Tensor, alpha: int) -> th.Tensor:
    """(B, N, min(alpha, N - 1)) indices of each robot's nearest other robots, nearest first."""
    n = distances.shape[-1]
    eye = th.eye(n, dtype=th.bool, device=distances.device)
    masked = distances.masked_fill(eye, float("inf"))
    return masked.topk(max(min(alpha, n - 1), 0), dim=-1, largest=False).indices


def lia_weights(distances: th.Tensor, mask: th.Tensor, beta: float = -1.0,
                min_distance: float = 1e-3) -> th.Tensor:
    """Eq. 16: ``w_ik = d_ik^beta / sum_{k in G_i} d_ik^beta`` over the related set.

    ``beta < 0`` weighs closer robots more; distances are floored at ``min_distance``.
    Rows with an empty related set get all-zero weights.
    """
    raw = distances.clamp_min(min_distance).pow(beta) * mask
    total = raw.sum(-1, keepdim=True)
    return raw / total.clamp_min(1e-12)


def mean_weights(batch: int, n: int, device: th.device | str = "cpu") -> th.Tensor:
    """(B, N, N) uniform weights over every other robot (the ``global_mean`` ablation)."""
    weights = th.full((n, n), 1.0 / max(n - 1, 1), device=device)
    weights.fill_diagonal_(0.0)
    return weights.expand(batch, n, n)


def aggregate(weights: th.Tensor, values: th.Tensor) -> th.Tensor:
    """Eq. 14-15: ``phi_i = sum_k w_ik v_k`` for (B, N, F) values."""
    return th.bmm(weights, values)
