import csv

import numpy as np
import pytest

from sb3_swarm.cli import main
from sb3_swarm.envs import SwarmWorld, make_config
from sb3_swarm.evaluation import evaluate_methods, run_episode
from sb3_swarm.heuristics import (
    GreedyPolicy,
    OraclePolicy,
    PolicyImprovement,
    RandomPolicy,
    deviation_probability,
    least_travel,
    utility_bound,
)


@pytest.fixture(scope="module")
def n20():
    rows, summary = evaluate_methods(["random", "greedy", "greedy_utility", "oracle", "greedy+pi"],
                                     make_config(preset="N20-M4"), n_scenarios=12, first_seed=90000)
    return rows, {row["method"]: row for row in summary}


def test_ordering_and_bound(n20):
    rows, s = n20
    assert s["oracle"]["natu_mean"] > s["greedy_utility"]["natu_mean"] > s["greedy"]["natu_mean"] \
        > s["random"]["natu_mean"]
    assert max(row["natu"] for row in rows) <= 1.0 + 1e-9
    assert s["oracle"]["overfull_mean"] == 0.0


def test_oracle_never_loses_to_greedy_by_more_than_noise(n20):
    rows, _ = n20
    by = {(r["scenario"], r["method"]): r["utility"] for r in rows}
    gaps = [by[(k, "oracle")] - by[(k, "greedy")] for k in range(12)]
    assert min(gaps) > -0.05 * np.mean([abs(by[(k, "greedy")]) for k in range(12)])


def test_dr_definitions(n20):
    _, s = n20
    contenders = [m for m in s if m != "oracle"]
    assert np.isclose(sum(s[m]["dr"] for m in contenders), 1.0)
    assert np.isnan(s["oracle"]["dr"])
    assert s["greedy"]["dr_vs_greedy"] == 0.5


def test_greedy_always_added():
    _, summary = evaluate_methods(["random"], make_config(n_robots=5, n_tasks=2), n_scenarios=2)
    assert [row["method"] for row in summary] == ["random", "greedy"]


def test_bound_dominates_any_executed_utility():
    cfg = make_config(n_robots=15, n_tasks=3)
    world = SwarmWorld(cfg)
    for seed in range(5):
        world.reset(seed)
        bound = utility_bound(world)
        travel = least_travel(world)
        assert np.all(travel >= 0)
        for policy in (GreedyPolicy(), GreedyPolicy("utility"), OraclePolicy(), RandomPolicy()):
            assert run_episode(policy, world, seed)["utility"] <= bound + 1e-9


def test_policy_improvement_deterministic_and_eq_26():
    cfg = make_config(n_robots=15, n_tasks=3)
    world = SwarmWorld(cfg)
    a = run_episode(PolicyImprovement(RandomPolicy()), world, 4)
    b = run_episode(PolicyImprovement(RandomPolicy()), world, 4)
    assert a == b
    world.reset(0)
    for _ in range(30):  # robots with targets, some bound (tasks lose room)
        world.step(GreedyPolicy("utility").act(world, None))
    choices = np.random.default_rng(0).integers(0, 3, 15)
    delta = deviation_probability(world, choices)
    snap = world.snapshot()
    room = np.maximum(snap["capacity"] - snap["task_bound"], 0)
    apart = np.linalg.norm(snap["robot_pos"][:, None] - snap["robot_pos"][None], axis=-1)
    for i in range(15):  # eq. 26 by hand: alpha = 10 nearest others, beta = those heading for j
        nearest = [k for k in np.lexsort((np.arange(15), apart[i])) if k != i][:cfg.alpha]
        same = sum(snap["robot_target"][k] == choices[i] for k in nearest)
        assert np.isclose(delta[i], np.exp(-room[choices[i]] * (len(nearest) - same))), i
    assert np.any((delta > 1e-3) & (delta < 1)), delta  # not all 0 or 1


def test_scenarios_without_a_positive_bound_are_counted_and_said():
    from sb3_swarm.evaluation.evaluate import UndefinedNatuWarning

    config = make_config(n_robots=3, n_tasks=1, max_cycles=1)  # one step: rarely any binding
    with pytest.warns(UndefinedNatuWarning, match=r"(\d+) of 6 scenarios have U\* <= 0") as caught:
        rows, summary = evaluate_methods(["greedy"], config, n_scenarios=6)
    excluded = int(str(caught[0].message).split()[0])
    assert excluded > 0 and summary[0]["natu_excluded"] == excluded
    assert sum(np.isnan(row["natu"]) for row in rows) == excluded


def test_a_wrong_algo_prefix_is_one_line_naming_both(tmp_path, capsys):
    from stable_baselines3 import DQN

    from sb3_swarm import make_swarm_vec_env

    argv = ["evaluate", "--env", "N30-M5", "--scenarios", "1", "--methods"]
    assert main([*argv, "dqn:policies/seeds/lia_maddpg-imitation-N60-M10.zip"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "asks for dqn" in err and "written by lia_maddpg" in err, err
    plain = tmp_path / "plain_dqn.zip"  # SB3's own save: no swarm metadata
    DQN("MlpPolicy", make_swarm_vec_env(n_robots=4, n_tasks=2, action_type="discrete"),
        learning_starts=0).save(plain)
    assert main([*argv, f"ppo:{plain}"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "as ppo" in err and "stable_baselines3.dqn" in err, err


def test_negative_scenarios_rejected():
    with pytest.raises(ValueError, match="n_scenarios"):
        evaluate_methods(["greedy"], make_config(n_robots=5, n_tasks=2), n_scenarios=-1)


def test_cli_evaluate_writes_files(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["evaluate", "--env", "N8-M2", "--methods", "greedy", "oracle", "greedy+pi",
                 "--scenarios", "3", "--out", str(out)]) == 0
    assert "| greedy+pi |" in capsys.readouterr().out
    with open(out / "summary.csv") as handle:
        summary = list(csv.DictReader(handle))
    assert [row["method"] for row in summary] == ["greedy", "oracle", "greedy+pi"]
    with open(out / "scenarios.csv") as handle:
        assert len(list(csv.DictReader(handle))) == 9
    assert (out / "summary.md").exists()


@pytest.mark.parametrize("args,message", [
    (["--env", "N8"], "unknown preset"),
    (["--methods", "bogus"], "unknown method"),
    (["--scenarios", "-2"], "scenarios"),
    (["--methods", "missing.zip"], "not found"),
    (["--env-kwargs", "tau:-1"], "tau"),
])
def test_cli_errors_are_one_line(args, message, capsys):
    defaults = {"--env": "N8-M2", "--scenarios": "2"}
    argv = ["evaluate"] + [part for flag, value in defaults.items() if flag not in args
                           for part in (flag, value)] + args
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert message in err and "\n" not in err and "Traceback" not in err


def test_cli_corrupt_model(tmp_path, capsys):
    bad = tmp_path / "model.zip"
    bad.write_bytes(b"not a zip")
    assert main(["evaluate", "--env", "N8-M2", "--scenarios", "1", "--methods", str(bad)]) == 2
    assert "not a Stable-Baselines3 model zip" in capsys.readouterr().err


@pytest.fixture(scope="module")
def tiny_model(tmp_path_factory):
    """An untrained LIA_MADDPG zip of an 8-robot, 2-task swarm (max_tasks 2)."""
    from sb3_swarm import LIA_MADDPG, make_swarm_vec_env

    path = tmp_path_factory.mktemp("models") / "lia-N8-M2.zip"
    LIA_MADDPG("MlpPolicy", make_swarm_vec_env(n_robots=8, n_tasks=2, seed=0), seed=0).save(path)
    return path


def test_summary_md_has_a_legend_short_names_the_ladder_and_no_nan(tmp_path, tiny_model, capsys):
    from sb3_swarm.heuristics import LADDER

    out = tmp_path / "res"
    methods = ["oracle", f"{tiny_model}+pi", "greedy_utility", "random", str(tiny_model),
               "cbaa:rounds=2", "local_auction"]
    assert main(["evaluate", "--env", "N8-M2", "--methods", *methods, "--scenarios", "2",
                 "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    text = (out / "summary.md").read_text()
    assert "nan" not in text.lower() and "nan" not in printed.lower()
    rows = [line.split(" | ")[0].lstrip("| ") for line in text.splitlines()
            if line.startswith("| ") and not line.startswith("| method")]
    assert rows == ["random", "greedy", "greedy_utility", "local_auction", "cbaa:rounds=2", "oracle",
                    "lia-N8-M2+pi", "lia-N8-M2"]
    assert [r.partition(":")[0] for r in rows[:6]] == list(LADDER)
    assert f"- `lia-N8-M2`: `{tiny_model}`" in text  # the path, below the table
    oracle = next(line for line in text.splitlines() if line.startswith("| oracle |"))
    assert oracle.split(" | ")[3] == "-"  # the oracle's DR: not a contestant
    for term in ("NATU:", "NATC:", "DR:", "DR vs greedy:", "bound:", "overfull:", "+pi:"):
        assert term in text
    with open(out / "summary.csv") as handle:  # the CSV keeps each method as it was written
        assert [row["method"] for row in csv.DictReader(handle)] == methods + ["greedy"]


def test_a_model_with_too_few_task_slots_says_how_to_fix_it(tiny_model, capsys):
    assert main(["evaluate", "--env", "N8-M3", "--methods", str(tiny_model), "--scenarios", "1"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "max_tasks=2" in err
    assert "M <= 2" in err and "--env N8-M2" in err and "--env-kwargs max_tasks:3" in err


def test_evaluate_shows_progress_in_a_log(capsys):
    assert main(["evaluate", "--env", "N6-M2", "--methods", "greedy", "--scenarios", "2"]) == 0
    out = capsys.readouterr().out  # captured: not a terminal, so plain lines
    assert "[evaluate] scenarios 1/2 (50 %)" in out and "[evaluate] scenarios 2/2 (100 %)" in out
