"""One run of a sweep: train through ``sb3-swarm train`` (a subprocess), then evaluate.

A run's folder ``RUNS/<algo>/<scale>/seed<k>/`` holds::

    run.json                 the attempt in progress (pid, start time), for monitoring
    conf.yml                 only with ``conf_entry``: the yaml entry used, under this scale
    train/                   the launcher's log folder (train/<algo>/<scale>_1/: evaluations.npz,
                             best_model.zip, checkpoints/, config ...)
    train.log                the launcher's output, appended per attempt
    model.zip                the evaluated model (best_model.zip, else the final one)
    trained.json             what training did (command, timesteps, wall-clock), once it ended
    unfinished.json          while a run stopped by its wall-clock cap waits to be resumed
    eval/<scale>/            scenarios.csv, summary.csv, summary.md (methods <algo>, <algo>+pi)
    done.json                written last: budget, timesteps, wall-clock, command

A run's budget is timesteps; its wall-clock cap is a safety net. A run stopped by the cap is
checkpointed and left *unfinished* (no ``done.json``: nothing of it is reported; ``unfinished.json``
says how far it got), and the next invocation resumes it. A folder without a valid ``done.json``
is redone: training resumes from the launcher's latest checkpoint if there is one
(``sb3-swarm train --resume``), is skipped if it had ended (``trained.json``), and starts afresh
otherwise. A ``done.json`` marked ``capped`` (written before caps left runs unfinished) is not a
result either: such a run is redone. The heuristics are evaluated once per scale into
``RUNS/heuristics/<scale>/``.
"""

from __future__ import annotations

import ctypes
import json
import os
import shlex
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import yaml

from sb3_swarm.envs.config import make_config
from sb3_swarm.errors import SwarmError
from sb3_swarm.evaluation import evaluate_methods, write_results
from sb3_swarm.experiments.sweep.spec import RunSpec, SweepSpec
from sb3_swarm.storage.checkpoint import CHECKPOINTS, LATEST, CheckpointError, read_checkpoint
from sb3_swarm.storage.files import atomic_copy, atomic_write_text
from sb3_swarm.storage.runs import DONE, HEURISTICS_DIR, TRAINED, UNFINISHED, portable_command

#: Seconds a capped launcher gets to write its checkpoint after SIGTERM.
TERM_GRACE_S = 120


class RunFailed(SwarmError, RuntimeError):
    """A run could not finish; the message says why, in one line."""


class RunUnfinished(SwarmError, RuntimeError):
    """A run was stopped by its wall-clock cap and checkpointed; the next sweep resumes it."""


def run_folder(runs_dir: Path, run: RunSpec) -> Path:
    """The folder of ``run`` under ``runs_dir``."""
    return Path(runs_dir) / run.key


def heuristics_folder(runs_dir: Path, scale: str) -> Path:
    """The folder of the heuristics' evaluation at ``scale``."""
    return Path(runs_dir) / HEURISTICS_DIR / scale


def read_done(folder: Path) -> dict[str, Any] | None:
    """The folder's ``done.json``, or ``None`` when it is missing or unreadable."""
    try:
        return json.loads((Path(folder) / DONE).read_text())
    except (OSError, ValueError):
        return None


def _eval_settings(spec: SweepSpec) -> dict[str, Any]:
    return {**spec.eval, "env_kwargs": spec.env_kwargs}


def run_is_done(spec: SweepSpec, runs_dir: Path, run: RunSpec) -> bool:
    """Whether the run trained to the spec's budget (not stopped by a cap) with its training
    env_kwargs, and was evaluated with the spec's settings at its scales."""
    done = read_done(run_folder(runs_dir, run))
    return (done is not None and done.get("budget") == run.algo.budget[run.scale]
            and not done.get("capped")
            and done.get("train_env_kwargs", {}) == run.algo.env_kwargs
            and done.get("eval") == _eval_settings(spec)
            and set(run.eval_scales) <= set(done.get("eval_scales", [])))


def heuristics_are_done(spec: SweepSpec, runs_dir: Path, scale: str) -> bool:
    """Whether the heuristics were evaluated at ``scale`` with the spec's settings."""
    done = read_done(heuristics_folder(runs_dir, scale))
    return (done is not None and done.get("eval") == _eval_settings(spec)
            and set(spec.heuristics) <= set(done.get("methods", [])))


def _write_json(path: Path, data: dict[str, Any]) -> None:
    atomic_write_text(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def _evaluate(methods: list[str], labels: dict[str, str], spec: SweepSpec, scale: str,
              out: Path) -> None:
    """Evaluate ``methods`` at ``scale`` on the spec's held-out suite into ``out``."""
    config = make_config(preset=scale, **spec.env_kwargs)
    rows, summary = evaluate_methods(methods, config, n_scenarios=spec.eval["scenarios"],
                                     first_seed=spec.eval["first_seed"])
    for row in [*rows, *summary]:
        row["method"] = labels.get(row["method"], row["method"])
    write_results(out, rows, summary, f"{scale}: {spec.eval['scenarios']} held-out scenarios from "
                                      f"seed {spec.eval['first_seed']}")


def _zoo_run(train_dir: Path, run: RunSpec) -> Path | None:
    """The launcher's run folder (``train/<algo>/<scale>_<id>``), if it made one."""
    found = sorted((train_dir / run.algo.algo).glob(f"{run.scale}_*"))
    return found[-1] if found else None


def _option_values(options: dict[str, Any]) -> list[str]:
    return [f"{key}:{value!r}" for key, value in options.items()]


def train_command(spec: SweepSpec, run: RunSpec, folder: Path) -> list[str]:
    """The ``sb3-swarm train`` command line of a fresh run (as ``python -m sb3_swarm.train``)."""
    algo = run.algo
    conf = algo.conf
    content = yaml.safe_load(conf.read_text()) or {}
    if run.scale not in content and "default" not in content:
        conf = folder / "conf.yml"
        atomic_write_text(conf, yaml.safe_dump({run.scale: content[algo.conf_entry]}, sort_keys=False))
    command = [sys.executable, "-m", "sb3_swarm.train", "--algo", algo.algo, "--env", run.scale,
               "--conf", str(conf), "--seed", str(run.seed), "-n", str(algo.budget[run.scale]),
               "-f", str(folder / "train"), "--num-threads", "1",
               "--eval-freq", str(spec.train["eval_freq"]),
               "--eval-episodes", str(spec.train["eval_episodes"]),
               "--save-freq", str(spec.train["save_freq"])]
    env_kwargs = {**spec.env_kwargs, **algo.env_kwargs}
    if env_kwargs:
        command += ["--env-kwargs", *_option_values(env_kwargs)]
    if algo.hyperparams:
        command += ["-params", *_option_values(algo.hyperparams)]
    return command


def stop_launchers(runs_dir: Path, keys: list[str], grace_s: float = TERM_GRACE_S) -> None:
    """SIGTERM the launchers of the runs ``keys`` (each writes a checkpoint) and wait for them,
    so that stopping a sweep loses no training; for the sweep's Ctrl-C, before Ray goes down."""
    pids = []
    for key in keys:
        try:
            pid = json.loads((Path(runs_dir) / key / "run.json").read_text())["launcher_pid"]
            os.kill(pid, signal.SIGTERM)
            pids.append(pid)
        except (OSError, ValueError, KeyError):
            continue  # not started, finished already, or no launcher (heuristics)
    deadline = time.monotonic() + grace_s
    while pids and time.monotonic() < deadline:
        time.sleep(0.5)
        pids = [pid for pid in pids if _running(pid)]


def _running(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as handle:
            return handle.read().split(") ")[-1][0] != "Z"
    except OSError:
        return False


def _die_with_parent() -> None:
    """In the launcher's process: get SIGTERM (a checkpoint) when the worker dies (Linux)."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def _launch(command: list[str], folder: Path, cap_s: float) -> tuple[int, bool]:
    """Run the launcher, appending to ``train.log`` and noting its pid in ``run.json``;
    SIGTERM it after ``cap_s`` seconds. Returns its exit status and whether the cap stopped it.
    """
    log_path = folder / "train.log"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    with open(log_path, "a") as log:
        log.write(f"\n=== {time.strftime('%Y-%m-%d %H:%M:%S')} {shlex.join(command)}\n")
        log.flush()
        process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT, env=env,
                                   preexec_fn=_die_with_parent if sys.platform == "linux" else None)
        _write_json(folder / "run.json", {**json.loads((folder / "run.json").read_text()),
                                          "launcher_pid": process.pid})
        try:
            return process.wait(timeout=cap_s), False
        except subprocess.TimeoutExpired:
            process.send_signal(signal.SIGTERM)  # the launcher writes a checkpoint and exits
            try:
                return process.wait(timeout=TERM_GRACE_S), True
            except subprocess.TimeoutExpired:
                process.kill()
                return process.wait(), True


def _last_line(path: Path) -> str:
    lines = [line for line in path.read_text(errors="replace").splitlines() if line.strip()]
    return lines[-1].strip() if lines else "(no output)"


def _unfinished(folder: Path) -> dict[str, Any]:
    try:
        return json.loads((folder / UNFINISHED).read_text())
    except (OSError, ValueError):
        return {}


def train_run(spec: SweepSpec, run: RunSpec, folder: Path) -> dict[str, Any]:
    """Train (or resume, or skip training of) ``run``; return what ``done.json`` records of it.

    Raises :class:`RunUnfinished` when the wall-clock cap stopped it (checkpointed, resumable).
    """
    trained = folder / TRAINED
    previous = json.loads(trained.read_text()) if trained.is_file() else None
    if previous is not None and (folder / "model.zip").is_file() and not previous.get("capped"):
        return previous  # trained already; only the evaluation was lost
    train_dir = folder / "train"
    zoo = _zoo_run(train_dir, run)
    resumed = zoo is not None and (zoo / CHECKPOINTS / LATEST).is_file()
    # the training time of earlier attempts (stopped by the cap) counts in the run's wall-clock
    spent = _unfinished(folder).get("train_wall_clock_s", 0.0) if resumed else 0.0
    if resumed:
        command = [sys.executable, "-m", "sb3_swarm.train", "--resume", str(zoo)]
    else:
        shutil.rmtree(train_dir, ignore_errors=True)
        command = train_command(spec, run, folder)
    start = time.perf_counter()
    rc, capped = _launch(command, folder, run.algo.wall_clock_cap_s)
    seconds = spent + time.perf_counter() - start
    zoo = _zoo_run(train_dir, run)
    if not (rc == 0 or (capped and rc == 130)) or zoo is None:
        raise RunFailed(f"training exited with status {rc}: {_last_line(folder / 'train.log')} "
                        f"(see {folder / 'train.log'})")
    budget = run.algo.budget[run.scale]
    if capped:
        try:
            timesteps = int(read_checkpoint(zoo).manifest["num_timesteps"])
        except CheckpointError as error:
            raise RunFailed(f"stopped by the wall-clock cap without a usable checkpoint: {error}") from None
        _write_json(folder / UNFINISHED, {"timesteps": timesteps, "budget": budget,
                                          "train_wall_clock_s": round(seconds, 1)})
        raise RunUnfinished(f"stopped by its wall-clock cap ({run.algo.wall_clock_cap_s:.0f} s) at "
                            f"{timesteps} of {budget} timesteps and checkpointed: run the sweep "
                            f"again to resume it")
    candidates = [("best_model.zip", zoo / "best_model.zip"), ("final", zoo / f"{run.scale}.zip")]
    source, model = next(((name, path) for name, path in candidates if path.is_file()), (None, None))
    if model is None:
        raise RunFailed(f"training left no model in {zoo}")
    atomic_copy(model, folder / "model.zip")
    record = {"command": portable_command(command), "resumed": resumed, "capped": False,
              "timesteps": budget, "train_wall_clock_s": round(seconds, 1), "model_source": source,
              "zoo_run": str(zoo.relative_to(folder))}
    _write_json(folder / TRAINED, record)
    (folder / UNFINISHED).unlink(missing_ok=True)
    return record


def execute_run(spec: SweepSpec, runs_dir: str, run: RunSpec) -> dict[str, Any]:
    """Do one run (the Ray task): train, evaluate at each of its scales, write ``done.json``.

    Returns ``{"key", "status": "done" | "unfinished" | "failed", "error"?, "wall_clock_s"}``;
    a worker that dies returns nothing and its folder stays incomplete.
    """
    import torch

    torch.set_num_threads(1)
    folder = run_folder(Path(runs_dir), run)
    folder.mkdir(parents=True, exist_ok=True)
    start = time.perf_counter()
    previous = read_done(folder)
    if previous is not None and previous.get("budget") not in (None, run.algo.budget[run.scale]):
        return {"key": run.key, "status": "failed", "wall_clock_s": 0.0,
                "error": f"{folder} was trained with budget {previous['budget']}, the spec says "
                         f"{run.algo.budget[run.scale]}: use another --runs-dir"}
    (folder / DONE).unlink(missing_ok=True)
    _write_json(folder / "run.json", {"pid": os.getpid(), "host": socket.gethostname(),
                                      "started": time.strftime("%Y-%m-%dT%H:%M:%S")})
    try:
        record = train_run(spec, run, folder)
        eval_start = time.perf_counter()
        model = str(folder / "model.zip")
        labels = {model: run.algo.name, f"{model}+pi": f"{run.algo.name}+pi"}
        for scale in run.eval_scales:
            _evaluate([model, f"{model}+pi"], labels, spec, scale, folder / "eval" / scale)
    except (RunFailed, RunUnfinished, ValueError, OSError) as error:
        return {"key": run.key, "status": "unfinished" if isinstance(error, RunUnfinished) else "failed",
                "error": str(error), "wall_clock_s": round(time.perf_counter() - start, 1)}
    record.update({"algo": run.algo.name, "scale": run.scale, "seed": run.seed,
                   "budget": run.algo.budget[run.scale], "train_env_kwargs": run.algo.env_kwargs,
                   "eval": _eval_settings(spec),
                   "eval_scales": list(run.eval_scales),
                   "eval_wall_clock_s": round(time.perf_counter() - eval_start, 1),
                   "finished": time.strftime("%Y-%m-%dT%H:%M:%S")})
    _write_json(folder / DONE, record)
    return {"key": run.key, "status": "done", "wall_clock_s": round(time.perf_counter() - start, 1)}


def execute_heuristics(spec: SweepSpec, runs_dir: str, scale: str) -> dict[str, Any]:
    """Evaluate the spec's heuristics at ``scale`` (a Ray task) into ``RUNS/heuristics/<scale>/``."""
    folder = heuristics_folder(Path(runs_dir), scale)
    key = f"{HEURISTICS_DIR}/{scale}"
    start = time.perf_counter()
    (folder / DONE).unlink(missing_ok=True)
    try:
        _evaluate(list(spec.heuristics), {}, spec, scale, folder)
    except (ValueError, OSError) as error:
        return {"key": key, "status": "failed", "error": str(error), "wall_clock_s": 0.0}
    seconds = round(time.perf_counter() - start, 1)
    _write_json(folder / DONE, {"scale": scale, "methods": list(spec.heuristics),
                                "eval": _eval_settings(spec), "eval_wall_clock_s": seconds,
                                "finished": time.strftime("%Y-%m-%dT%H:%M:%S")})
    return {"key": key, "status": "done", "wall_clock_s": seconds}
