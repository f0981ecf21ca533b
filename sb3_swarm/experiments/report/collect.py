"""Read a sweep's runs dir (``sb3-swarm sweep``): finished runs, their evaluations and curves."""

from __future__ import annotations

import csv
import json
import shutil
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sb3_swarm.envs.config import parse_preset
from sb3_swarm.storage.files import replace_folder
from sb3_swarm.storage.runs import DONE, EVALUATIONS_FILE, HEURISTICS_DIR, UNFINISHED, portable_command


@dataclass(frozen=True)
class Evaluation:
    """One ``scenarios.csv`` / ``summary.csv`` pair: per-scenario arrays by method."""

    folder: str  # relative to the runs dir
    seeds: np.ndarray  # scenario seeds, in scenario order
    utility: dict[str, np.ndarray]
    natu: dict[str, np.ndarray]
    natc: dict[str, np.ndarray]


@dataclass(frozen=True)
class Run:
    """A finished run: its ``done.json``, evaluations by scale, validation curve."""

    algo: str
    scale: str
    seed: int
    folder: str  # relative to the runs dir
    done: dict
    evals: dict[str, Evaluation]
    curve: dict[str, np.ndarray] | None  # evaluations.npz: timesteps, natu, natu_greedy, ...


@dataclass
class RunsDir:
    """Everything finished in a runs dir; ``incomplete`` lists the folders without a result (no
    done.json, or one of a run stopped by its wall-clock cap)."""

    root: Path
    runs: list[Run] = field(default_factory=list)
    heuristics: dict[str, Evaluation] = field(default_factory=dict)
    incomplete: list[str] = field(default_factory=list)

    def algorithms(self) -> list[str]:
        """Algorithms with at least one finished run, in order of appearance."""
        return list(dict.fromkeys(run.algo for run in self.runs))

    def train_scales(self) -> list[str]:
        """Scales something was trained at, smallest first."""
        return sorted({run.scale for run in self.runs}, key=parse_preset)

    def seeds(self, algo: str, scale: str) -> dict[int, Run]:
        """The finished runs of ``algo`` trained at ``scale``, by training seed."""
        return {run.seed: run for run in self.runs if run.algo == algo and run.scale == scale}


def read_evaluation(root: Path, folder: Path) -> Evaluation:
    """The per-scenario results in ``folder/scenarios.csv``."""
    with open(folder / "scenarios.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    scenarios = sorted({int(row["scenario"]) for row in rows})
    seeds = np.zeros(len(scenarios), dtype=int)
    arrays: dict[str, dict[str, np.ndarray]] = {"utility": {}, "natu": {}, "natc": {}}
    for row in rows:
        k = int(row["scenario"])
        seeds[k] = int(row["seed"])
        for metric, by_method in arrays.items():
            by_method.setdefault(row["method"], np.full(len(scenarios), np.nan))[k] = float(row[metric])
    return Evaluation(str(folder.relative_to(root)), seeds, arrays["utility"], arrays["natu"],
                      arrays["natc"])


def _curve(path: Path) -> dict[str, np.ndarray] | None:
    if not path.is_file():
        return None
    with np.load(path) as data:
        return {key: np.asarray(data[key]) for key in data.files}


def load_runs(root: str | Path) -> RunsDir:
    """Read every finished run and heuristics evaluation under ``root``."""
    root = Path(root).resolve()
    if not root.is_dir():
        raise FileNotFoundError(f"runs dir not found: {root}")
    result = RunsDir(root)
    for done_path in sorted((root / HEURISTICS_DIR).glob(f"*/{DONE}")):
        result.heuristics[done_path.parent.name] = read_evaluation(root, done_path.parent)
    for folder in sorted(root.glob("*/*/seed*")):
        if folder.parts[-3] == HEURISTICS_DIR or not folder.is_dir():
            continue
        try:
            done = json.loads((folder / DONE).read_text())
        except (OSError, ValueError):
            done = None
        if done is None or done.get("capped"):  # a capped run is unfinished, not a result
            result.incomplete.append(str(folder.relative_to(root)))
            continue
        evals = {scale: read_evaluation(root, folder / "eval" / scale) for scale in done["eval_scales"]}
        curve = _curve(folder / done["zoo_run"] / EVALUATIONS_FILE)
        result.runs.append(Run(done["algo"], done["scale"], int(done["seed"]),
                               str(folder.relative_to(root)), done, evals, curve))
    for run in result.runs:
        for scale, evaluation in run.evals.items():
            baseline = result.heuristics.get(scale)
            if baseline is not None and not np.array_equal(baseline.seeds, evaluation.seeds):
                raise ValueError(f"{evaluation.folder} and {baseline.folder} were evaluated on "
                                 f"different scenarios: re-run the sweep with one eval setting")
    return result


def _why_unfinished(folder: Path) -> dict:
    """What an unfinished run's folder says of it (its ``unfinished.json``, a capped ``done.json``)."""
    for name in (UNFINISHED, DONE):
        try:
            record = json.loads((folder / name).read_text())
        except (OSError, ValueError):
            continue
        return {key: record[key] for key in ("timesteps", "budget", "capped") if key in record}
    return {"state": "no done.json"}


def copy_inputs(root: str | Path, dest: str | Path) -> Path:
    """Copy what :func:`load_runs` reads from ``root`` (not the models) into ``dest``.

    The finished runs' ``done.json`` (their ``command`` without the paths of this machine),
    evaluation CSVs and validation curves, the heuristics' evaluations, and an
    ``unfinished.json`` for each unfinished run, so that a report can ship with the data it was
    made from. ``dest`` is replaced as a whole: built beside it, then
    swapped in.
    """
    runs = load_runs(root)
    dest = Path(dest).resolve()
    if dest == runs.root or runs.root in dest.parents:
        raise ValueError(f"{dest} is inside the runs dir {runs.root}: copy the data elsewhere")
    folders = [Path(e.folder) for e in runs.heuristics.values()]
    files = [Path(run.folder) / run.done["zoo_run"] / EVALUATIONS_FILE
              for run in runs.runs if run.curve is not None]
    folders += [Path(e.folder) for run in runs.runs for e in run.evals.values()]

    def build(building: Path) -> None:
        for folder in folders:
            shutil.copytree(runs.root / folder, building / folder, dirs_exist_ok=True)
        for file in files:
            (building / file).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(runs.root / file, building / file)
        for run in runs.runs:
            done = {**run.done, "command": portable_command(run.done["command"])}
            (building / run.folder / DONE).write_text(json.dumps(done, indent=2, sort_keys=True) + "\n")
        for folder in runs.incomplete:  # a marker, so that the copy lists them as unfinished too
            (building / folder).mkdir(parents=True, exist_ok=True)
            (building / folder / UNFINISHED).write_text(json.dumps(_why_unfinished(runs.root / folder),
                                                                   indent=2, sort_keys=True) + "\n")

    return replace_folder(build, dest)
