import numpy as np
import torch as th

from sb3_swarm.lia import aggregate, lia_weights, mean_weights, pairwise_distances, related_set


def reference_aggregate(pos, actions, values, alpha, beta, floor, row_actions=None):
    """Slow, obviously-correct eq. 14-16 for one swarm step."""
    n = len(pos)
    row_actions = actions if row_actions is None else row_actions
    out = np.zeros_like(values)
    for i in range(n):
        dist = [np.linalg.norm(pos[i] - pos[k]) for k in range(n)]
        others = sorted((dist[k], k) for k in range(n) if k != i)
        related = {k for _, k in others[:alpha]}
        related |= {k for k in range(n) if k != i and actions[k] == row_actions[i]}
        if not related:
            continue
        raw = {k: max(dist[k], floor) ** beta for k in related}
        total = sum(raw.values())
        for k, w in raw.items():
            out[i] += w / total * values[k]
    return out


def test_lia_matches_reference():
    rng = np.random.default_rng(0)
    batch, n, f, alpha = 3, 9, 4, 3
    pos = rng.uniform(0, 1, (batch, n, 2))
    actions = rng.integers(0, 3, (batch, n))
    rows = rng.integers(0, 3, (batch, n))
    values = rng.normal(size=(batch, n, f))
    dist = pairwise_distances(th.as_tensor(pos))
    for row_actions in (None, rows):
        mask = related_set(dist, th.as_tensor(actions), alpha,
                           None if row_actions is None else th.as_tensor(row_actions))
        w = lia_weights(dist, mask, beta=-1.0, min_distance=1e-3)
        got = aggregate(w, th.as_tensor(values)).numpy()
        for b in range(batch):
            want = reference_aggregate(pos[b], actions[b], values[b], alpha, -1.0, 1e-3,
                                       None if row_actions is None else row_actions[b])
            np.testing.assert_allclose(got[b], want, rtol=1e-9, atol=1e-12)


def test_weights_sum_to_one_and_favour_closer_robots():
    pos = th.tensor([[[0.0, 0.0], [0.1, 0.0], [0.5, 0.0]]], dtype=th.float64)
    dist = pairwise_distances(pos)
    w = lia_weights(dist, related_set(dist, th.tensor([[0, 1, 2]]), alpha=2), beta=-1.0)
    assert th.allclose(w.sum(-1), th.ones(1, 3, dtype=th.float64))
    assert w[0, 0, 1] > w[0, 0, 2] and w[0, 0, 0] == 0


def test_single_robot_and_global_mean():
    dist = pairwise_distances(th.zeros(2, 1, 2))
    w = lia_weights(dist, related_set(dist, th.zeros(2, 1, dtype=th.long), alpha=10))
    assert th.all(w == 0)
    m = mean_weights(2, 4)
    assert th.allclose(m.sum(-1), th.ones(2, 4)) and th.all(th.diagonal(m, dim1=1, dim2=2) == 0)


def test_related_set_with_precomputed_nearest_is_the_same_set():
    """The critic computes the nearest robots once per batch and reuses them for every action
    it scores: the set must not change."""
    import torch as th

    from sb3_swarm.lia import nearest_robots, pairwise_distances, related_set

    generator = th.Generator().manual_seed(0)
    positions = th.rand(4, 9, 2, generator=generator)
    actions = th.randint(0, 3, (4, 9), generator=generator)
    rows = th.randint(0, 3, (4, 9), generator=generator)
    distances = pairwise_distances(positions)
    assert th.allclose(distances, (positions[:, :, None] - positions[:, None]).norm(dim=-1), atol=1e-6)
    nearest = nearest_robots(distances, 3)
    reused = related_set(distances, actions, 3, rows, nearest)
    assert th.equal(reused, related_set(distances, actions, 3, rows))
