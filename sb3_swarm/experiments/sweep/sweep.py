"""``sb3-swarm sweep``: every run of a spec as a Ray task, skipping finished runs.

Without an address Ray starts locally with ``num_cpus = workers or os.cpu_count()``; with one
it joins that cluster (the runs dir and the project must then be reachable from every node).
Each run asks for one CPU. A worker that dies loses only its run: its folder stays incomplete
and the next invocation redoes it.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sb3_swarm.experiments.sweep.runner import (
    execute_heuristics,
    execute_run,
    heuristics_are_done,
    run_is_done,
    stop_launchers,
)
from sb3_swarm.experiments.sweep.spec import SweepSpec


@dataclass
class SweepResult:
    """What a sweep did: keys of the runs skipped and done, those stopped by their wall-clock
    cap (``unfinished``: checkpointed, resumed by the next sweep) and those failed, with why."""

    skipped: list[str] = field(default_factory=list)
    done: list[str] = field(default_factory=list)
    unfinished: dict[str, str] = field(default_factory=dict)
    failed: dict[str, str] = field(default_factory=dict)


def _start_ray(address: str | None, workers: int | None) -> bool:
    """Connect to (or start) Ray; return whether this call started it."""
    import ray

    if ray.is_initialized():
        return False
    kwargs: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                              "configure_logging": False}
    if address:
        ray.init(address=address, **kwargs)
    else:
        ray.init(num_cpus=workers or os.cpu_count(), **kwargs)
    return True


def run_sweep(spec: SweepSpec, runs_dir: str | Path, ray_address: str | None = None,
              workers: int | None = None, log: Callable[[str], None] = print) -> SweepResult:
    """Do every unfinished run of ``spec`` and the heuristics' evaluations into ``runs_dir``.

    Parameters
    ----------
    spec
        A validated spec (:func:`~sb3_swarm.experiments.sweep.spec.load_spec`).
    runs_dir
        Where the run folders go.
    ray_address
        A Ray cluster to run on; ``None``: a local Ray with ``workers`` CPUs.
    workers
        Runs at once (local Ray's ``num_cpus``; on a cluster, the most tasks in flight).
    log
        Receives one line per finished or failed run.
    """
    if workers is not None and workers < 1:
        raise ValueError(f"workers={workers}: must be >= 1")
    runs_dir = Path(runs_dir).resolve()
    result = SweepResult()
    tasks: list[tuple[str, Callable[..., dict], tuple]] = []
    for scale in spec.eval_scales():
        if heuristics_are_done(spec, runs_dir, scale):
            result.skipped.append(f"heuristics/{scale}")
        else:
            tasks.append((f"heuristics/{scale}", execute_heuristics, (spec, str(runs_dir), scale)))
    for run in spec.runs():
        if run_is_done(spec, runs_dir, run):
            result.skipped.append(run.key)
        else:
            tasks.append((run.key, execute_run, (spec, str(runs_dir), run)))
    log(f"sweep {spec.path}: {len(tasks)} to do, {len(result.skipped)} finished already, in {runs_dir}")
    if not tasks:
        return result
    try:
        import ray
    except ImportError:
        raise ValueError("sb3-swarm sweep needs Ray: pip install 'sb3-swarm[sweep]'") from None

    started = _start_ray(ray_address, workers)
    in_flight: dict[Any, str] = {}
    try:
        # a worker that dies is not retried: its run is redone by the next invocation
        remote = {func: ray.remote(num_cpus=1, max_retries=0)(func)
                  for func in (execute_run, execute_heuristics)}
        limit = workers or len(tasks)
        queue = list(tasks)
        while queue or in_flight:
            while queue and len(in_flight) < limit:
                key, func, args = queue.pop(0)
                in_flight[remote[func].remote(*args)] = key
            # a timeout, so that the interpreter gets control back each second and a Ctrl-C
            # (SIGINT) raises KeyboardInterrupt here even while every run is still training
            ready, _ = ray.wait(list(in_flight), num_returns=1, timeout=1.0)
            if not ready:
                continue
            key = in_flight.pop(ready[0])
            try:
                outcome = ray.get(ready[0])
            except ray.exceptions.RayError as error:
                outcome = {"status": "failed", "error": f"worker lost ({type(error).__name__})",
                           "wall_clock_s": float("nan")}
            if outcome["status"] == "done":
                result.done.append(key)
                log(f"done   {key} ({outcome['wall_clock_s']:.0f} s)")
            elif outcome["status"] == "unfinished":
                result.unfinished[key] = outcome["error"]
                log(f"UNFINISHED {key}: {outcome['error']}")
            else:
                result.failed[key] = outcome["error"]
                log(f"FAILED {key}: {outcome['error']}")
    except KeyboardInterrupt:
        log(f"interrupted: checkpointing {len(in_flight)} run(s) in flight; run the same command to continue")
        stop_launchers(runs_dir, list(in_flight.values()))
        raise
    finally:
        if started:
            ray.shutdown()
    return result
