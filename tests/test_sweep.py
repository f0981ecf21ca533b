"""``sb3-swarm sweep`` on local Ray (sweeps/ci.yml) and ``sb3-swarm report`` on its runs."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("ray")

from sb3_swarm.cli import main as cli_main  # noqa: E402
from sb3_swarm.experiments.report.tables import LIA_PAIRS  # noqa: E402
from sb3_swarm.experiments.sweep import SpecError, load_spec, read_done, run_sweep  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
CI_SPEC = ROOT / "sweeps" / "ci.yml"
RUNS = ["lia_maddpg/N6-M2/seed0", "lia_maddpg/N6-M2/seed1", "maddpg/N6-M2/seed0", "maddpg/N6-M2/seed1"]


def write_spec(tmp_path, **changes):
    """sweeps/ci.yml with top-level ``changes`` (``None`` deletes a key), conf paths absolute."""
    raw = yaml.safe_load(CI_SPEC.read_text())
    for entry in raw["algorithms"].values():
        entry["conf"] = str(ROOT / entry["conf"])
    for key, value in changes.items():
        if value is None:
            raw.pop(key, None)
        else:
            raw[key] = value
    path = tmp_path / "spec.yml"
    path.write_text(yaml.safe_dump(raw))
    return path


@pytest.fixture(scope="session")
def ci_runs(tmp_path_factory, worker_id):
    """sweeps/ci.yml swept once into a runs dir that every xdist worker shares (read-only)."""
    from filelock import FileLock

    shared = tmp_path_factory.getbasetemp()
    shared = shared if worker_id == "master" else shared.parent  # this session's, across workers
    runs_dir, spec_dir = shared / "ci_runs", shared / "ci_spec"
    with FileLock(str(shared / "ci_runs.lock")):
        spec_dir.mkdir(exist_ok=True)
        spec = load_spec(write_spec(spec_dir))
        if not (shared / "ci_runs.ok").is_file():
            result = run_sweep(spec, runs_dir, workers=2)
            assert not result.failed, result.failed
            (shared / "ci_runs.ok").touch()
    return spec, runs_dir


def _algo(name, **changes):
    entry = yaml.safe_load(CI_SPEC.read_text())["algorithms"]["lia_maddpg"]
    entry["conf"] = str(ROOT / entry["conf"])
    entry.update(changes)
    return {name: entry}


@pytest.mark.parametrize("changes, field", [
    ({"seeds": 0}, "seeds: must be >= 1"),
    ({"seeds": [1, 95000]}, "seeds: training seeds must be < 90000"),
    ({"scales": ["N6"]}, "scales[0]: unknown preset"),
    ({"scales": None}, "scales: is required"),
    ({"algorithms": _algo("sac")}, "algorithms.sac: unknown algorithm"),
    ({"algorithms": _algo("mine", algo="sac")}, "algorithms.mine.algo: unknown algorithm 'sac'"),
    ({"algorithms": _algo("lia_maddpg", budget=-3)}, "algorithms.lia_maddpg.budget: must be >= 1"),
    ({"algorithms": _algo("lia_maddpg", budget={"N30-M5": 10})},
     "algorithms.lia_maddpg.budget: no budget for scale(s) ['N6-M2']"),
    ({"algorithms": _algo("lia_maddpg", wall_clock_cap_s="1h")}, "algorithms.lia_maddpg.wall_clock_cap_s"),
    ({"algorithms": _algo("lia_maddpg", conf="nope.yml")}, "algorithms.lia_maddpg.conf: no such file"),
    ({"algorithms": _algo("lia_maddpg", conf_entry=None)}, "algorithms.lia_maddpg.conf: "),
    ({"algorithms": _algo("lia_maddpg", lr=1)}, "algorithms.lia_maddpg: unknown key(s) ['lr']"),
    ({"eval": {"scenarios": 5, "first_seed": 90000}}, "eval.first_seed: must be >= 100000"),
    ({"env_kwargs": {"max_cycles": 0}}, "env_kwargs: "),
    ({"heuristics": ["greedy", "smart"]}, "heuristics[1]: unknown heuristic 'smart'"),
    ({"heuristics": ["cbaa:rounds=x"]}, "heuristics[0]: cbaa: option rounds='x' must be int"),
    ({"heuristics": "greedy"}, "heuristics: must be a list of"),
    ({"scalability": [{"train_scale": "N60-M10", "run_scales": ["N30-M5"]}]},
     "scalability[0].train_scale: N60-M10 is not one of scales"),
    ({"scalability": [{"train_scale": "N6-M2", "run_scales": ["N9-M2"], "algorithms": ["sac"]}]},
     "scalability[0].algorithms: must be a list of the spec's algorithms"),
    ({"budget": 3}, "top level: unknown key(s) ['budget']"),
])
def test_invalid_spec_names_the_field(tmp_path, capsys, changes, field):
    path = write_spec(tmp_path, **changes)
    with pytest.raises(SpecError, match=None) as error:
        load_spec(path)
    assert str(error.value).startswith(f"{path}: ") and field in str(error.value), str(error.value)
    assert cli_main(["sweep", "--spec", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("sb3-swarm sweep: error:") and "\n" not in err and field in err, err


def test_shipped_specs_are_valid(monkeypatch):
    monkeypatch.chdir(ROOT)
    paper, session = load_spec("sweeps/paper.yml"), load_spec("sweeps/session.yml")
    assert len(paper.seeds) == 10 and set(paper.scales) == {"N30-M5", "N60-M10", "N90-M10"}
    scalability = [r for r in paper.runs() if r.scale == "N60-M10"][0]
    assert scalability.eval_scales == ("N60-M10", "N30-M5", "N100-M8", "N300-M10")
    assert session.seeds == (0, 1, 2) and session.eval["scenarios"] == 100
    # the session's scalability entry names the algorithms it applies to
    extra = {r.key: r.eval_scales for r in session.runs() if len(r.eval_scales) > 1}
    assert extra == {f"{a}/N60-M10/seed{k}": ("N60-M10", "N30-M5", "N100-M8", "N300-M10")
                     for a in ("lia_maddpg", "lia_mappo", "lia_maddpg_dagger", "lia_mappo_dagger")
                     for k in range(3)}
    # a label that is not an algorithm trains the one its entry names
    dagger = {a.name: a.algo for a in session.algorithms if a.name.endswith("_dagger")}
    assert dagger == {"lia_maddpg_dagger": "lia_maddpg", "lia_mappo_dagger": "lia_mappo"}
    fair, twins = load_spec("sweeps/session_fair.yml"), load_spec("sweeps/session_twins.yml")
    session_names = {a.name for spec in (session, fair, twins) for a in spec.algorithms}
    assert session_names == {a.name for a in paper.algorithms}
    assert fair.seeds == twins.seeds == session.seeds and fair.eval == twins.eval == session.eval
    n90 = load_spec("sweeps/session_n90.yml")  # the paper's third scale for the LIA pairs
    assert n90.scales == ("N90-M10",) and n90.eval == session.eval and n90.train == session.train
    n90_pairs = {("lia_maddpg", "maddpg"), ("lia_mappo", "mappo"), ("lia_maac", "maac")}
    assert n90_pairs <= {(lia, twin) for lia, twin, _ in LIA_PAIRS}
    assert {a.name for a in n90.algorithms} == {name for pair in n90_pairs for name in pair}


def test_sweep_writes_one_folder_per_run(ci_runs):
    spec, runs_dir = ci_runs
    for key in RUNS:
        folder = runs_dir / key
        done = read_done(folder)
        assert done["budget"] == 240 and done["timesteps"] == 240 and not done["capped"]
        assert "sb3_swarm.train --algo" in done["command"] and done["train_wall_clock_s"] > 0
        assert (folder / "model.zip").is_file() and (folder / done["zoo_run"] / "evaluations.npz").is_file()
        for scale in ("N6-M2", "N9-M2"):  # its scale and the scalability entry's
            summary = (folder / "eval" / scale / "summary.csv").read_text().splitlines()
            methods = [line.split(",")[0] for line in summary[1:]]
            assert methods == [done["algo"], f"{done['algo']}+pi", "greedy"]
            assert len((folder / "eval" / scale / "scenarios.csv").read_text().splitlines()) == 1 + 3 * 5
    for scale in ("N6-M2", "N9-M2"):
        summary = (runs_dir / "heuristics" / scale / "summary.csv").read_text()
        assert {"greedy", "greedy_utility", "oracle"} <= {line.split(",")[0] for line in summary.splitlines()}


def test_rerun_skips_finished_and_redoes_a_broken_run(ci_runs, tmp_path):
    spec, shared = ci_runs
    runs_dir = tmp_path / "runs"
    shutil.copytree(shared, runs_dir)
    stamps = {key: (runs_dir / key / "done.json").stat().st_mtime_ns for key in RUNS}
    assert run_sweep(spec, runs_dir).skipped == [f"heuristics/{s}" for s in ("N6-M2", "N9-M2")] + RUNS
    broken = runs_dir / RUNS[2]
    (broken / "done.json").unlink()
    (broken / "eval" / "N9-M2" / "summary.csv").unlink()
    result = run_sweep(spec, runs_dir, workers=1)
    assert result.done == [RUNS[2]] and not result.failed
    assert (broken / "eval" / "N9-M2" / "summary.csv").is_file()
    assert read_done(broken)["command"] is not None  # training was not redone
    assert all((runs_dir / k / "done.json").stat().st_mtime_ns == stamps[k] for k in RUNS if k != RUNS[2])


def test_a_capped_done_json_is_no_result(ci_runs, tmp_path):
    """done.json files written before caps left runs unfinished: a capped one is redone and the
    report leaves it out."""
    from sb3_swarm.experiments.report.collect import copy_inputs, load_runs
    from sb3_swarm.experiments.sweep.runner import run_is_done

    spec, shared = ci_runs
    runs_dir = tmp_path / "runs"
    shutil.copytree(shared, runs_dir)
    run = next(r for r in spec.runs() if r.key == RUNS[0])
    done_path = runs_dir / run.key / "done.json"
    done = json.loads(done_path.read_text())
    assert run_is_done(spec, runs_dir, run)
    done_path.write_text(json.dumps({**done, "capped": True}))
    assert not run_is_done(spec, runs_dir, run)
    assert run.key in load_runs(runs_dir).incomplete
    copy = copy_inputs(runs_dir, tmp_path / "copy")  # a report's data lists it as unfinished too
    assert not (copy / run.key / "done.json").exists() and load_runs(copy).incomplete == [run.key]
    assert json.loads((copy / run.key / "unfinished.json").read_text())["capped"]
    done_path.write_text(json.dumps({**done, "train_env_kwargs": {"obs_layout": "v1"}}))
    assert not run_is_done(spec, runs_dir, run), "trained with other env_kwargs than the spec's"


def _wait_for(predicate, timeout, what):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        time.sleep(0.2)
    raise AssertionError(f"timed out waiting for {what}")


def _alive(pid):
    try:
        return Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0] != "Z"
    except OSError:
        return False


def _start_one_run_sweep(tmp_path, budget, every):
    """A sweep of one LIA_MADDPG run in a subprocess: (process, spec path, runs dir, run folder)."""
    algorithms = yaml.safe_load(CI_SPEC.read_text())["algorithms"]
    entry = {**algorithms["lia_maddpg"], "conf": str(ROOT / algorithms["lia_maddpg"]["conf"]),
             "budget": budget}
    spec_path = write_spec(tmp_path, seeds=[0], algorithms={"lia_maddpg": entry}, scalability=None,
                           train={"eval_freq": every, "eval_episodes": 1, "save_freq": every})
    runs_dir = tmp_path / "runs"
    # SIGINT at its default in the child: a shell's background job (``cmd &``) ignores it, and
    # a Python started with SIGINT ignored never raises KeyboardInterrupt
    sweep = subprocess.Popen([sys.executable, "-m", "sb3_swarm", "sweep", "--spec", str(spec_path),
                              "--runs-dir", str(runs_dir), "--workers", "1"],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                             preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    return sweep, spec_path, runs_dir, runs_dir / "lia_maddpg" / "N6-M2" / "seed0"


def test_the_wall_clock_cap_leaves_a_run_unfinished_and_the_next_sweep_resumes_it(tmp_path, monkeypatch):
    from sb3_swarm.experiments.report.collect import load_runs
    from sb3_swarm.experiments.sweep import runner

    algorithms = yaml.safe_load(CI_SPEC.read_text())["algorithms"]
    entry = {**algorithms["lia_maddpg"], "conf": str(ROOT / algorithms["lia_maddpg"]["conf"]), "budget": 900}
    spec = load_spec(write_spec(tmp_path, seeds=[0], algorithms={"lia_maddpg": entry}, scalability=None,
                                train={"eval_freq": 300, "eval_episodes": 1, "save_freq": 300}))
    run, runs_dir = spec.runs()[0], tmp_path / "runs"
    folder = runs_dir / run.key
    real_launch = runner._launch

    def capped_launch(command, where, cap_s):
        """What the cap does (SIGTERM), as soon as the first checkpoint is there."""
        with open(where / "train.log", "a") as log:
            process = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        _wait_for(lambda: list(where.glob("train/*/*/checkpoints/LATEST")), 120, "a checkpoint")
        process.send_signal(signal.SIGTERM)
        return process.wait(timeout=120), True

    monkeypatch.setattr(runner, "_launch", capped_launch)
    outcome = runner.execute_run(spec, str(runs_dir), run)
    assert outcome["status"] == "unfinished" and "wall-clock cap" in outcome["error"], outcome
    assert "run the sweep again to resume it" in outcome["error"]
    assert read_done(folder) is None and not (folder / "trained.json").exists()
    assert not runner.run_is_done(spec, runs_dir, run) and load_runs(runs_dir).incomplete == [run.key]
    stopped_at = json.loads((folder / "unfinished.json").read_text())
    assert 0 < stopped_at["timesteps"] < 900 and stopped_at["train_wall_clock_s"] > 0
    monkeypatch.setattr(runner, "_launch", real_launch)
    assert runner.execute_run(spec, str(runs_dir), run)["status"] == "done"
    done = read_done(folder)
    assert done["resumed"] and "--resume" in done["command"] and not done["capped"]
    assert done["timesteps"] == 900 and done["train_wall_clock_s"] > stopped_at["train_wall_clock_s"]
    assert not (folder / "unfinished.json").exists()
    assert str(ROOT) not in done["command"] and sys.executable not in done["command"]


def test_killed_worker_loses_only_its_run(tmp_path):
    sweep, spec_path, runs_dir, folder = _start_one_run_sweep(tmp_path, 900, 300)
    try:
        _wait_for(lambda: (folder / "train" / "lia_maddpg" / "N6-M2_1" / "checkpoints" / "LATEST").is_file(),
                  120, "the first checkpoint")
        pids = json.loads((folder / "run.json").read_text())
        os.kill(pids["pid"], signal.SIGKILL)
        output, _ = sweep.communicate(timeout=120)
    finally:
        sweep.kill()
    assert sweep.returncode == 2 and "FAILED lia_maddpg/N6-M2/seed0: worker lost" in output, output
    assert read_done(runs_dir / "heuristics" / "N6-M2") is not None and read_done(folder) is None
    _wait_for(lambda: not _alive(pids["launcher_pid"]), 30, "the launcher to end with its worker")
    result = run_sweep(load_spec(spec_path), runs_dir, workers=1)
    assert result.done == ["lia_maddpg/N6-M2/seed0"] and result.skipped == ["heuristics/N6-M2"]
    done = read_done(folder)
    assert done["resumed"] and done["timesteps"] == 900 and "--resume" in done["command"]


def test_ctrl_c_of_the_sweep_checkpoints_the_runs_in_flight(tmp_path):
    sweep, _, _, folder = _start_one_run_sweep(tmp_path, 100_000, 100_000)  # no periodic checkpoint
    try:
        log = folder / "train.log"
        _wait_for(lambda: log.is_file() and "total_timesteps" in log.read_text(), 120, "training")
        sweep.send_signal(signal.SIGINT)
        output, _ = sweep.communicate(timeout=180)
    finally:
        sweep.kill()
    assert sweep.returncode != 0 and "interrupted: checkpointing 1 run(s) in flight" in output, output
    assert (folder / "train" / "lia_maddpg" / "N6-M2_1" / "checkpoints" / "LATEST").is_file(), output
    assert read_done(folder) is None


def test_report_has_the_four_tables_with_their_runs(ci_runs, tmp_path, capsys):
    _, runs_dir = ci_runs
    out = tmp_path / "report"
    assert cli_main(["report", str(runs_dir), "--out", str(out), "--reps", "100"]) == 0
    assert "skipped" not in capsys.readouterr().out
    text = (out / "report.md").read_text()
    for number in ("I", "II", "III", "IV"):
        assert f"## Table {number}:" in text
    assert "| N6-M2 | lia_maddpg | 2 |" in text and "| N6-M2 | N9-M2 | maddpg | 2 |" in text
    assert "NATU IQM [95 % CI]" in text and "`heuristics/N9-M2`" in text and "`maddpg/N6-M2/seed1`" in text
    latex = (out / "tables.tex").read_text()
    assert latex.count(r"\begin{tabular}") == 4 and r"lia\_maddpg" in latex and "% run: " in latex
    for name in ("learning_curves", "performance_profile", "dr_table_I", "dr_table_III"):
        assert (out / "plots" / f"{name}.png").stat().st_size > 1000


def test_report_copies_the_data_it_was_made_from(ci_runs, tmp_path):
    from sb3_swarm.experiments.report import write_report

    _, runs_dir = ci_runs
    out = tmp_path / "report"
    tables = write_report(runs_dir, out, reps=50, copy_data=True)
    data = out / "sweep_data"
    assert (out / "report.md").read_text().startswith(f"# Report of {data}\n")
    assert (data / "heuristics/N9-M2/scenarios.csv").is_file()
    assert (data / "maddpg/N6-M2/seed1/done.json").is_file()
    assert list(data.rglob("evaluations.npz")) and not list(data.rglob("*.zip"))
    again = write_report(data, tmp_path / "again", reps=50)  # the copy alone remakes the report
    assert {k: t.rows for k, t in again.items()} == {k: t.rows for k, t in tables.items()}
    with pytest.raises(ValueError, match="inside the runs dir"):
        write_report(data, data / "report", copy_data=True)


def test_report_skips_tables_without_their_methods(ci_runs, tmp_path):
    from sb3_swarm.experiments.report import write_report

    _, runs_dir = ci_runs
    subset = tmp_path / "runs"
    for part in ("heuristics/N6-M2", "lia_maddpg/N6-M2/seed0/eval/N6-M2"):
        shutil.copytree(runs_dir / part, subset / part)
    done = read_done(runs_dir / "lia_maddpg/N6-M2/seed0")
    (subset / "lia_maddpg/N6-M2/seed0/done.json").write_text(json.dumps({**done, "eval_scales": ["N6-M2"]}))
    (subset / "maddpg/N6-M2/seed0").mkdir(parents=True)  # an unfinished run
    tables = write_report(subset, tmp_path / "report", reps=50)
    assert tables["II"].startswith("Table II skipped: no LIA / no-LIA pair")
    assert tables["III"].startswith("Table III skipped: no run was evaluated at a scale")
    assert [row[1] for row in tables["I"].rows] == ["lia_maddpg", "greedy", "greedy_utility", "oracle"]
    text = (tmp_path / "report" / "report.md").read_text()
    assert "Table II skipped" in text and "Unfinished runs left out (1): `maddpg/N6-M2/seed0`" in text
