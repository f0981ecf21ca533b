"""``ZIP+cbaa``: cbaa's rounds with a model's log-probabilities as the bids."""

from types import SimpleNamespace

import numpy as np
import pytest
import torch as th
from torch import nn

from sb3_swarm.common.torch_layers import SwarmActor
from sb3_swarm.envs import make_config
from sb3_swarm.envs.world import SwarmWorld
from sb3_swarm.evaluation import evaluate_methods, resolve_method
from sb3_swarm.evaluation.methods import LearnedBidAuction, ModelPolicy, split_method
from sb3_swarm.evaluation.report import markdown_table
from sb3_swarm.heuristics import CBAAPolicy

SHIPPED = "policies/seeds/lia_maddpg-imitation-N60-M10.zip"


class FixedLogits(SwarmActor):
    """A SwarmActor whose logits are a fixed (N, M) table, whatever it observes."""

    def __init__(self, table: np.ndarray) -> None:
        nn.Module.__init__(self)
        self.table = th.as_tensor(table, dtype=th.float32)

    def logits(self, obs, per_task=None, where=None):
        return self.table


def bidding(table: np.ndarray) -> LearnedBidAuction:
    model = SimpleNamespace(policy=SimpleNamespace(actor=FixedLogits(table)), device="cpu")
    return LearnedBidAuction(ModelPolicy(model, {"reward_mode": "utility"}))


def two_robots_one_contested_task() -> SwarmWorld:
    """Robot 1 is the closer to task 0 (cbaa gives it task 0); each task has room for one."""
    world = SwarmWorld(make_config(n_robots=2, n_tasks=2, alpha=1))
    world.reset(0)
    world.robot_pos = np.array([[500.0, 500], [420, 500]])
    world.task_path[:] = np.array([[400.0, 500], [900, 900]])
    world.reward = np.array([[1.0, 1.0]] * 2)
    world.capacity = np.array([1, 1])
    world.robot_target = np.array([-1, -1])
    world._neighbors_cache = None
    return world


def test_the_robot_with_the_higher_log_probability_wins_the_contested_slot():
    world = two_robots_one_contested_task()
    np.testing.assert_array_equal(CBAAPolicy().act(world, None), [1, 0])
    # both prefer task 0; robot 0 is the surer of it: it wins, robot 1 takes its next task
    choices = bidding(np.array([[5.0, 0.0], [1.0, 0.0]])).act(world, np.zeros((2, 1)))
    np.testing.assert_array_equal(choices, [0, 1])
    # the same logits shifted per robot bid the same (log-softmax), so the same outcome
    choices = bidding(np.array([[5.0, 0.0], [101.0, 100.0]])).act(world, np.zeros((2, 1)))
    np.testing.assert_array_equal(choices, [0, 1])


def test_without_contention_every_robot_takes_the_models_own_choice():
    world = SwarmWorld(make_config(n_robots=12, n_tasks=4, alpha=4))
    world.reset(3)
    world.capacity = np.full(4, 20)
    table = np.random.default_rng(0).normal(size=(12, 4))
    choices = bidding(table).act(world, np.zeros((12, 1)))
    np.testing.assert_array_equal(choices, table.argmax(1))


def test_suffixes_split_and_label():
    assert split_method("a/m.zip+cbaa+pi") == ("a/m.zip", "+cbaa+pi")
    assert split_method("cbaa+pi") == ("cbaa", "+pi")
    rows = [{"method": m, "natu_mean": 0.5, "natu_std": 0.1, "natc_mean": 0.3, "natc_std": 0.0,
             "dr": 0.5, "dr_vs_greedy": 1.0, "bound_rate_mean": 1.0, "overfull_mean": 0.0,
             "utility_mean": 1.0} for m in ("runs/m.zip", "runs/m.zip+cbaa")]
    table = markdown_table(rows)
    assert "| m+cbaa |" in table and "| m |" in table and "- `m`: `runs/m.zip`" in table


def test_cbaa_suffix_needs_a_model_with_per_task_logits():
    config = make_config(n_robots=8, n_tasks=2)
    with pytest.raises(ValueError, match=r"\+cbaa"):
        resolve_method("greedy+cbaa", config)
    model = SimpleNamespace(policy=SimpleNamespace(q_net=None), device="cpu")
    with pytest.raises(ValueError, match="per-task logits"):
        LearnedBidAuction(ModelPolicy(model, {}))


def test_learned_bids_beat_cbaa_and_the_model_alone():
    """The shipped student's bids in cbaa's rounds, at N30-M5 on 5 validation scenarios
    (measured there: 0.784 against cbaa 0.738 and the student alone 0.681)."""
    config = make_config(preset="N30-M5")
    _, summary = evaluate_methods([SHIPPED, f"{SHIPPED}+cbaa", "cbaa"], config, n_scenarios=5,
                                  first_seed=90_000)
    natu = {row["method"]: row["natu_mean"] for row in summary}
    assert natu[f"{SHIPPED}+cbaa"] >= natu["cbaa"] + 0.03
    assert natu[f"{SHIPPED}+cbaa"] >= natu[SHIPPED] + 0.03
