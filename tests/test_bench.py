"""Smoke test of the env speed benchmark: it runs and reports positive rates (no timing asserts)."""

import math

from sb3_swarm.bench.env_speed import format_table, run_env_benchmark


def test_env_benchmark_quick():
    rows = run_env_benchmark(sizes=(10,), quick=True)
    assert {(row["level"], row["variant"]) for row in rows} == {
        ("world", "step+observe"), ("pettingzoo", "lean"), ("pettingzoo", "full"),
        ("vec_env", "lean"), ("vec_env", "full")}
    for row in rows:
        assert row["n_robots"] == 10
        assert math.isfinite(row["robot_steps_per_s"]) and row["robot_steps_per_s"] > 0
        assert row["ms_per_step"] > 0
        assert row["reference_robot_steps_per_s"] > 0 and row["ratio"] > 0
        assert row["floor"] is None and row["meets_floor"] is None  # floors apply at N=30 / 300
    table = format_table(rows)
    assert table.count("\n") == len(rows) + 1


def test_env_benchmark_skips_mpe_above_cap():
    rows = run_env_benchmark(sizes=(10,), quick=True, steps=3, repeats=1, mpe_max_robots=5)
    pettingzoo = [row for row in rows if row["level"] == "pettingzoo"]
    assert pettingzoo and all(row["ratio"] is None and "skipped" in row["reference"]
                              for row in pettingzoo)
    assert all(row["robot_steps_per_s"] > 0 for row in rows)
