"""``sb3-swarm enjoy``: the rl_zoo3 enjoy flags find a run of ``sb3-swarm train`` and record it."""

import shutil
from pathlib import Path

import imageio.v3 as iio
import pytest
import yaml

from sb3_swarm.cli import main as cli_main
from sb3_swarm.enjoy import find_run, run_env_kwargs

CONFIGS = Path(__file__).resolve().parents[1] / "zoo_configs"
TINY = "N8-M2"


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Two runs of lia_mappo on the tiny swarm (the second a copy of the first) in one log folder."""
    root = tmp_path_factory.mktemp("enjoy")
    entry = yaml.safe_load((CONFIGS / "lia_mappo.yml").read_text())["N30-M5"]
    conf = root / "lia_mappo.yml"
    conf.write_text(yaml.safe_dump({TINY: entry}))
    argv = ["train", "--algo", "lia_mappo", "--env", TINY, "--conf", str(conf), "-n", "256",
            "-f", str(root / "logs"), "--seed", "0", "--eval-freq", "128", "--eval-episodes", "1",
            "--verbose", "0", "--env-kwargs", "max_cycles:30",
            "-params", "n_steps:16", "batch_size:64", "n_epochs:1"]
    assert cli_main(argv) == 0
    algo_dir = root / "logs" / "lia_mappo"
    shutil.copytree(algo_dir / f"{TINY}_1", algo_dir / f"{TINY}_2")
    return root / "logs"


def test_enjoy_records_the_latest_run(logs, capsys):
    assert cli_main(["enjoy", "--algo", "lia_mappo", "--env", TINY, "-f", str(logs)]) == 0
    out = capsys.readouterr().out
    run = logs / "lia_mappo" / f"{TINY}_2"  # --exp-id 0: the latest
    assert f"Loading {run / f'{TINY}.zip'}" in out
    gif = run / "enjoy.gif"
    frames = iio.imread(gif, index=None)
    assert f"wrote {gif} ({len(frames)} frames)" in out
    assert len(frames) <= 31  # one episode of at most max_cycles=30 steps: the run's env_kwargs
    assert "scenario 100000:" in out and "[render] enjoy.gif: steps" in out
    from sb3_swarm.envs import make_config
    from sb3_swarm.visuals.recording import method_title

    assert method_title(str(run / f"{TINY}.zip"), make_config(preset=TINY)).startswith(
        f"lia_mappo/{TINY}_2/{TINY} on {TINY}")  # a train run's file named with its run


def test_enjoy_flags(logs, tmp_path, capsys):
    first = logs / "lia_mappo" / f"{TINY}_1"
    out = tmp_path / "best.gif"
    assert cli_main(["enjoy", "--algo", "lia_mappo", "--env", TINY, "-f", str(logs), "--exp-id", "1",
                     "--load-best", "-n", "320", "--out", str(out), "--no-progress"]) == 0
    printed = capsys.readouterr().out
    assert f"Loading {first / 'best_model.zip'}" in printed and "[render]" not in printed
    # -n counts timesteps = robot transitions: 320 / 8 robots = 40 steps, over two episodes
    assert "scenario 100000: 30 steps" in printed and "scenario 100001: 10 steps" in printed
    assert len(iio.imread(out, index=None)) == 42  # a first frame per episode, then one per step
    assert cli_main(["enjoy", "--algo", "lia_mappo", "--env", TINY, "-f", str(logs), "--evaluate", "2",
                     "--no-progress"]) == 0
    table = capsys.readouterr().out
    assert "| local_auction |" in table and f"| lia_mappo/{TINY}_2/{TINY}+pi |" in table and "NATU:" in table
    assert run_env_kwargs(first, TINY)["max_cycles"] == 30


@pytest.mark.parametrize("argv,message", [
    (["--algo", "ppo"], "no run of ppo on N8-M2"),
    (["--exp-id", "7"], "run folder not found"),
    (["--load-last-checkpoint"], "no checkpoint"),
    (["--evaluate", "0"], "--evaluate 0"),
    (["-n", "0"], "-n 0"),
])
def test_enjoy_errors_are_one_line(logs, capsys, argv, message):
    base = {"--algo": "lia_mappo", "--env": TINY, "-f": str(logs)}
    full = [part for flag, value in base.items() if flag not in argv for part in (flag, value)]
    assert cli_main(["enjoy", *full, *argv, "--no-progress"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and err.startswith("sb3-swarm enjoy: error:") and message in err, err


def test_find_run_follows_rl_zoo(tmp_path):
    for name in (f"{TINY}_1", f"{TINY}_10", f"{TINY}_9", "N80-M2_30"):
        (tmp_path / "dqn" / name).mkdir(parents=True)
    assert find_run(tmp_path, "dqn", TINY) == tmp_path / "dqn" / f"{TINY}_10"
    assert find_run(tmp_path, "dqn", TINY, exp_id=9) == tmp_path / "dqn" / f"{TINY}_9"
    assert find_run(tmp_path, "dqn", TINY, exp_id=-1) == tmp_path / "dqn"
