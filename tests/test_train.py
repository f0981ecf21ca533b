"""The rl_zoo3 launcher: every yaml trains, checkpoints resume, failures are one line."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from sb3_swarm.cli import main as cli_main
from sb3_swarm.envs import make_config
from sb3_swarm.storage.checkpoint import (
    CHECKPOINTS,
    LATEST,
    MANIFEST,
    MODEL,
    REPLAY_BUFFER,
    read_checkpoint,
    write_checkpoint,
)
from sb3_swarm.storage.files import atomic_save_model
from sb3_swarm.storage.metadata import read_metadata
from sb3_swarm.train import train
from sb3_swarm.zoo import SwarmEvalCallback

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = ROOT / "zoo_configs"
ALGOS = ["lia_maddpg", "maddpg", "dqn", "ddpg", "ppo"]
TINY = "N8-M2"
# tiny budgets: a few hundred timesteps (robot transitions) of an 8-robot swarm
OVERRIDES = {
    "lia_maddpg": ["learning_starts:80", "batch_size:8", "buffer_size:4000"],
    "maddpg": ["learning_starts:80", "batch_size:8", "buffer_size:4000"],
    "dqn": ["learning_starts:80", "batch_size:32", "buffer_size:4000"],
    "ddpg": ["learning_starts:80", "batch_size:32", "buffer_size:4000"],
    "ppo": ["n_steps:16", "batch_size:64", "n_epochs:2"],
}
INTERRUPT_HELPER = '''
from stable_baselines3.common.callbacks import BaseCallback


class InterruptAt(BaseCallback):
    """Raise KeyboardInterrupt (as Ctrl-C does) once training reaches ``timesteps``."""

    def __init__(self, timesteps):
        super().__init__()
        self.at = timesteps

    def _on_step(self):
        if self.model.num_timesteps >= self.at:
            raise KeyboardInterrupt
        return True
'''


def tiny_conf(tmp_path, algo, env=TINY, **extra):
    """The algorithm's N30-M5 entry, under the tiny env's name."""
    entry = yaml.safe_load((CONFIGS / f"{algo}.yml").read_text())["N30-M5"]
    entry.update(extra)
    tmp_path.mkdir(parents=True, exist_ok=True)
    path = tmp_path / f"{algo}-{env}.yml"
    path.write_text(yaml.safe_dump({env: entry}))
    return path


def tiny_argv(tmp_path, algo, n=320, conf=None, *more, env=TINY):
    conf = conf or tiny_conf(tmp_path, algo, env)
    return ["--algo", algo, "--env", env, "--conf", str(conf),
            "-n", str(n), "-f", str(tmp_path / "logs"), "--seed", "0", "--eval-freq", "160",
            "--eval-episodes", "1", "--verbose", "0", "--env-kwargs", "max_cycles:20",
            "-params", *OVERRIDES[algo], *more]


def one_line_error(capsys, argv, *needles):
    """Run ``sb3-swarm train argv``: exit status 2, one line on stderr, no traceback."""
    rc = cli_main(["train", *argv])
    err = capsys.readouterr().err.strip()
    assert rc == 2, err
    assert "\n" not in err and "Traceback" not in err, err
    assert err.startswith("sb3-swarm train: error:"), err
    for needle in needles:
        assert needle in err, err
    return err


@pytest.mark.parametrize("algo", ALGOS)
def test_each_yaml_trains_through_the_launcher(tmp_path, algo):
    raw = yaml.safe_load((CONFIGS / f"{algo}.yml").read_text())
    for env in ("N30-M5", "N60-M10"):
        assert {"policy", "n_timesteps"} <= set(raw[env]), (algo, env)
    result = train(tiny_argv(tmp_path, algo))
    assert not result.interrupted
    assert result.model.num_timesteps >= 320
    expected_algo = "lia_maddpg" if algo == "maddpg" else algo
    for zip_path in (result.model_path, result.save_path / "best_model.zip"):
        meta = read_metadata(zip_path)
        assert meta["algo"] == expected_algo and meta["trained_n_robots"] == 8, zip_path
        assert meta["reward_mode"] == "utility"  # env_kwargs of the yaml, merged with --env-kwargs
    if algo == "maddpg":
        assert result.model.critic_input == "joint"
    assert (result.save_path / TINY / "config.yml").is_file()
    with np.load(result.save_path / "evaluations.npz") as data:
        # eval_freq counts timesteps: every 160 of them = 20 steps of the 8-robot VecEnv, and
        # once more at the end if training went past the last of them (PPO's whole rollouts)
        done = result.model.num_timesteps
        np.testing.assert_array_equal(data["timesteps"], [160, 320] + ([done] if done > 320 else []))
        assert np.all(np.isfinite(data["natu_greedy"]))
    # the zip evaluates through the command line
    rc = cli_main(["evaluate", "--env", TINY, "--env-kwargs", "max_cycles:20", "--methods",
                   str(result.model_path), "--scenarios", "1", "--first-seed", "90000"])
    assert rc == 0


def test_tensorboard_progress_bar_and_periodic_checkpoints(tmp_path):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    # two swarm copies: the VecEnv has 16 sub-envs and advances 16 timesteps a call
    argv = tiny_argv(tmp_path, "lia_maddpg", 320, None, "n_envs:2", "-tb", str(tmp_path / "tb"),
                     "-P", "--save-freq", "200")
    result = train(argv)
    assert result.model.env.num_envs == 16
    with np.load(result.save_path / "evaluations.npz") as data:
        np.testing.assert_array_equal(data["timesteps"], [160, 320])
    runs = list((tmp_path / "tb" / TINY).iterdir())
    assert len(runs) == 1
    events = EventAccumulator(str(runs[0]))
    events.Reload()
    tags = set(events.Tags()["scalars"])
    assert {"eval/natu", "eval/utility", "eval/natu_greedy"} <= tags
    checkpoint = read_checkpoint(result.save_path)
    assert checkpoint.manifest["num_timesteps"] == 208  # the first call at or past 200
    assert checkpoint.file(REPLAY_BUFFER) is not None
    assert read_metadata(checkpoint.model_path)["algo"] == "lia_maddpg"


@pytest.fixture
def interrupted_run(tmp_path, monkeypatch, capsys):
    """A lia_maddpg run stopped by KeyboardInterrupt at 160 timesteps, on its way to 400."""
    (tmp_path / "swarm_interrupt_helper.py").write_text(INTERRUPT_HELPER)
    monkeypatch.syspath_prepend(str(tmp_path))
    conf = tiny_conf(tmp_path, "lia_maddpg",
                     callback=[{"swarm_interrupt_helper.InterruptAt": {"timesteps": 160}}])
    argv = tiny_argv(tmp_path, "lia_maddpg", 400, conf)
    argv[argv.index("--eval-freq") + 1] = "80"
    result = train(argv)
    return result


def test_interrupt_writes_a_checkpoint_and_resume_continues(interrupted_run, capsys):
    result = interrupted_run
    assert result.interrupted and result.model.num_timesteps == 160
    err = capsys.readouterr().err
    assert "checkpoint (model and replay buffer) saved" in err and "--resume" in err
    checkpoint = read_checkpoint(result.save_path)
    assert checkpoint.manifest["num_timesteps"] == 160
    entries_before = result.model.replay_buffer.pos
    assert entries_before > 0

    resumed = train(["--resume", str(result.save_path), "-params", "callback:None",
                     "--verbose", "0"])
    assert not resumed.interrupted and resumed.save_path == result.save_path
    assert resumed.model.num_timesteps == 400  # the step counter continued to the target
    # the buffer was restored: its entries before the checkpoint plus 30 steps of 8 robots
    assert resumed.model.replay_buffer.pos == entries_before + (400 - 160) // 8
    newest = entries_before - 1
    assert resumed.model.replay_buffer.ended[newest].all()  # the interrupted episode is cut there
    with np.load(result.save_path / "evaluations.npz") as data:
        np.testing.assert_array_equal(data["timesteps"], [80, 240, 320, 400])


@pytest.mark.slow  # a subprocess: about 10-20 s on a loaded 2-core machine
def test_sigint_leaves_a_checkpoint(tmp_path):
    conf = tiny_conf(tmp_path, "lia_maddpg")
    argv = tiny_argv(tmp_path, "lia_maddpg", 10_000_000, conf)
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    process = subprocess.Popen([sys.executable, "-m", "sb3_swarm.train", *argv], cwd=tmp_path,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env, text=True)
    monitor = tmp_path / "logs" / "lia_maddpg" / f"{TINY}_1" / "0.monitor.csv"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and process.poll() is None:
        if monitor.is_file() and len(monitor.read_text().splitlines()) > 2:
            break
        time.sleep(0.2)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    assert "Traceback" not in err and "Continue with: sb3-swarm train --resume" in err
    checkpoint = read_checkpoint(monitor.parent)
    assert checkpoint.manifest["num_timesteps"] > 0


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupt_inside_a_model_save_waits_for_the_whole_file(tmp_path, signum):
    """Ctrl-C / SIGTERM while a zip is being written (what a wall-clock cap hit during the best
    model's save in CI): the file is finished and in place, then the interrupt acts through the
    handlers that training installs (KeyboardInterrupt for both; an xdist worker ignores SIGINT)."""

    class SlowSave:
        num_timesteps = 7

        def save(self, path):
            with open(path, "wb") as handle:
                handle.write(b"first half ")
                signal.raise_signal(signum)
                handle.write(b"second half")

    def interrupt(number, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, interrupt)
    previous_int = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            atomic_save_model(SlowSave(), tmp_path / "best_model.zip")
        with pytest.raises(KeyboardInterrupt):
            manifest = {"algo": "lia_maddpg", "env": "N6-M2", "hyperparams": {}}
            write_checkpoint(tmp_path / "run", SlowSave(), manifest)
    finally:
        signal.signal(signal.SIGTERM, previous)
        signal.signal(signal.SIGINT, previous_int)
    assert (tmp_path / "best_model.zip").read_bytes() == b"first half second half"
    checkpoint = read_checkpoint(tmp_path / "run")
    assert (checkpoint.path / MODEL).read_bytes() == b"first half second half"


def test_corrupt_or_mismatched_checkpoints_give_one_line(interrupted_run, tmp_path, capsys):
    run = interrupted_run.save_path
    capsys.readouterr()

    def variant(name):
        copy = tmp_path / name
        shutil.copytree(run, copy)
        return copy, read_checkpoint(copy).path

    copy, ckpt = variant("truncated")
    data = (ckpt / MODEL).read_bytes()
    (ckpt / MODEL).write_bytes(data[: len(data) // 2])
    one_line_error(capsys, ["--resume", str(copy)], "corrupt checkpoint", "model.zip")

    copy, ckpt = variant("buffer")
    (ckpt / REPLAY_BUFFER).write_bytes(b"not a pickle")
    one_line_error(capsys, ["--resume", str(copy)], "corrupt checkpoint", REPLAY_BUFFER)

    copy, ckpt = variant("manifest")
    (ckpt / MANIFEST).write_text("{ not json")
    one_line_error(capsys, ["--resume", str(copy)], "not valid JSON")

    copy, ckpt = variant("latest")
    (copy / CHECKPOINTS / LATEST).write_text("step-999-gone\n")
    one_line_error(capsys, ["--resume", str(copy)], "missing")

    one_line_error(capsys, ["--resume", str(run), "--algo", "dqn"], "does not match")
    one_line_error(capsys, ["--resume", str(run), "--env", "N10-M2"], "does not match")
    one_line_error(capsys, ["--resume", str(tmp_path / "nowhere")], "does not exist")
    one_line_error(capsys, ["--resume", str(tmp_path)], "no checkpoint")

    # a manifest that claims another algorithm: the model itself refuses to load
    copy, ckpt = variant("other_algo")
    manifest = json.loads((ckpt / MANIFEST).read_text())
    manifest["algo"] = "dqn"
    (ckpt / MANIFEST).write_text(json.dumps(manifest))
    one_line_error(capsys, ["--resume", str(copy)], "dqn")

    # a buffer collected at another scale is refused
    copy, ckpt = variant("other_n")
    other = train(tiny_argv(tmp_path / "other", "lia_maddpg", 120, None, "--save-freq", "60",
                            env="N6-M2"))
    other_buffer = read_checkpoint(other.save_path).file(REPLAY_BUFFER)
    shutil.copy(other_buffer, ckpt / REPLAY_BUFFER)
    manifest = json.loads((ckpt / MANIFEST).read_text())
    manifest["files"][REPLAY_BUFFER] = json.loads(
        (other_buffer.parent / MANIFEST).read_text())["files"][REPLAY_BUFFER]
    (ckpt / MANIFEST).write_text(json.dumps(manifest))
    one_line_error(capsys, ["--resume", str(copy)], "replay buffer", "does not fit")


def test_a_crash_mid_write_keeps_the_latest_checkpoint(interrupted_run):
    model = interrupted_run.model
    run = interrupted_run.save_path
    before = read_checkpoint(run)

    def broken(path):
        Path(path).write_bytes(b"half a buffer")
        raise OSError("disk full")

    model.save_replay_buffer = broken
    with pytest.raises(OSError, match="disk full"):
        write_checkpoint(run, model, dict(before.manifest))
    after = read_checkpoint(run)
    assert after.path == before.path
    leftovers = [p for p in (run / CHECKPOINTS).iterdir() if p.name.startswith(".tmp")]
    assert leftovers == []


def test_bad_arguments_give_one_clear_line(tmp_path, capsys):
    conf = tiny_conf(tmp_path, "lia_maddpg")
    base = ["--env", TINY, "-f", str(tmp_path / "logs"), "-n", "100", "--verbose", "0"]
    one_line_error(capsys, ["--algo", "nope", "--conf", str(conf), *base], "unknown algorithm 'nope'",
                   "lia_maddpg")
    one_line_error(capsys, ["--algo", "lia_maddpg", *base], "--conf is required")
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(tmp_path / "missing.yml"), *base],
                   "not found", "missing.yml")
    bad_key = tiny_conf(tmp_path, "lia_maddpg", learning_rat=0.1)
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(bad_key), *base],
                   "unknown hyperparameter", "learning_rat")
    bad_env_key = tiny_conf(tmp_path, "lia_maddpg", env_kwargs={"reward_mod": "utility"})
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(bad_env_key), *base],
                   "reward_mod")
    bad_value = tiny_conf(tmp_path, "lia_maddpg", env_kwargs={"reward_mode": "money"})
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(bad_value), *base], "reward_mode")
    wrong_actions = tiny_conf(tmp_path, "lia_maddpg", env_kwargs={"action_type": "discrete"})
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(wrong_actions), *base],
                   "action_type")
    broken = tmp_path / "broken.yml"
    broken.write_text("N8-M2: {policy: [unclosed\n")
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(broken), *base], "not valid yaml")
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(conf), "--env", "N9-M2", "-n", "100"],
                   "no hyperparameters for --env N9-M2")
    one_line_error(capsys, ["--algo", "lia_maddpg", "--conf", str(conf), "--env", "big-swarm"],
                   "unknown preset")
    one_line_error(capsys, ["--algo", "lia_maddpg", "-n", "many"], "invalid int value")
    assert not (tmp_path / "logs").exists()  # nothing was started


def test_optuna_tunes_lia_maddpg_by_validation_natu(tmp_path):
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_SAMPLER

    argv = tiny_argv(tmp_path, "lia_maddpg", 160, None, "-optimize", "--n-trials", "2",
                     "--n-evaluations", "1", "--sampler", "random", "--pruner", "none",
                     "--no-optim-plots", "--n-jobs", "1")
    result = train(argv)
    assert "lia_maddpg" in HYPERPARAMS_SAMPLER
    reports = list((tmp_path / "logs" / "lia_maddpg").glob("report_*.csv"))
    assert len(reports) == 1
    import pandas as pd

    trials = pd.read_csv(reports[0])
    assert len(trials) == 2 and np.isfinite(trials["value"]).all()
    assert "params_actor_learning_rate" in trials.columns
    assert result.model is None


def test_validation_seeds_never_reach_the_held_out_ones():
    config = make_config(n_robots=8, n_tasks=2)
    with pytest.raises(ValueError, match="held-out"):
        SwarmEvalCallback(config, n_scenarios=2, first_seed=99_999)
    with pytest.raises(ValueError, match="90000"):
        SwarmEvalCallback(config, n_scenarios=2, first_seed=0)


def test_a_run_shorter_than_eval_freq_has_a_best_model_and_says_where(tmp_path, capsys):
    argv = tiny_argv(tmp_path, "lia_maddpg", 200)
    argv[argv.index("--eval-freq") + 1] = "100000"  # never reached: validated once, at the end
    assert cli_main(["train", *argv, "-P"]) == 0
    out = capsys.readouterr().out
    run = tmp_path / "logs" / "lia_maddpg" / f"{TINY}_1"
    assert (run / "best_model.zip").is_file()
    with np.load(run / "evaluations.npz") as data:
        np.testing.assert_array_equal(data["timesteps"], [200])
    assert f"Final model: {run / f'{TINY}.zip'}" in out
    assert f"Best model:  {run / 'best_model.zip'} (validation NATU" in out
    assert f"sb3-swarm enjoy --algo lia_maddpg --env {TINY} -f {tmp_path / 'logs'} --load-best" in out
    # -P in a log (captured output is not a terminal): a plain line every tenth of the budget
    lines = [line for line in out.splitlines() if line.startswith("[train] timesteps ")]
    assert 5 <= len(lines) <= 10 and lines[-1].startswith("[train] timesteps 200/200 (100 %)")


def test_the_monitor_csv_has_one_row_per_swarm_episode(tmp_path):
    from stable_baselines3.common.monitor import load_results

    result = train(tiny_argv(tmp_path, "lia_maddpg", 480, None, "n_envs:2"))  # 2 copies x 8 robots
    frame = load_results(str(result.save_path))
    with open(next(result.save_path.glob("*.monitor.csv"))) as handle:
        header = json.loads(handle.readline().lstrip("#"))
    assert header["env_id"] == TINY
    # 480 timesteps = 30 steps of 2 copies; episodes of at most max_cycles=20 steps
    assert len(frame) >= 2 and (frame["l"] <= 20).all()
    assert (frame["timesteps"] == 8 * frame["l"]).all()
    assert frame["timesteps"].sum() <= result.model.num_timesteps
    assert np.isfinite(frame["utility"]).all() and frame["bound_rate"].between(0, 1).all()
    # the swarm's return is its robots' returns summed: about phi1 x utility (phi3 = 0)
    np.testing.assert_allclose(frame["r"], 10 * frame["utility"], rtol=0.05, atol=0.5)
