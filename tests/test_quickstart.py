"""``sb3-swarm quickstart`` on a tiny budget writes its report, plot and GIF."""

from pathlib import Path

import yaml

from sb3_swarm.cli import main as cli_main
from sb3_swarm.experiments.quickstart import HYPERPARAMS
from sb3_swarm.heuristics import LADDER

ROOT = Path(__file__).resolve().parents[1]


def test_quickstart_writes_summary_plot_and_gif(tmp_path, capsys):
    out = tmp_path / "quickstart"
    rc = cli_main(["quickstart", "--out", str(out), "--timesteps", "300", "--scenarios", "2",
                   "--validation-scenarios", "1", "--episode-steps", "8", "--imitation-episodes", "1"])
    printed = capsys.readouterr().out
    assert rc == 0
    summary = (out / "summary.md").read_text()
    rows = [line.split(" | ")[0].lstrip("| ") for line in summary.splitlines()
            if line.startswith("| ") and not line.startswith("| method")]
    assert rows == [*LADDER, "lia_maddpg", "lia_maddpg+pi", "lia_maddpg+price"]
    assert "judged against local_auction first" in summary and "NATC:" in summary
    assert "nan" not in summary
    assert "300 timesteps" in summary and "seed 100000" in summary
    assert "DAgger imitation of the oracle (4 rounds of 1 episodes at N30-M5" in summary
    assert yaml.safe_load((out / "hyperparams.yml").read_text())["N30-M5"]["imitation"]["episodes"] == 1
    assert (out / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "episode.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert (out / "summary.csv").is_file() and (out / "scenarios.csv").is_file()
    for name in ("summary.md", "learning_curve.png", "episode.gif"):
        assert str(out / name) in printed  # it says where they are
    # output captured (not a terminal, as in a log file): progress as plain lines
    for stage in ("[train] timesteps 300/300 (100 %)", "[evaluate] scenarios 2/2 (100 %)",
                  "[render] episode.gif: steps 8/8 (100 %)"):
        assert stage in printed
    runs = list((out / "logs" / "lia_maddpg").iterdir())
    assert len(runs) == 1 and (runs[0] / "evaluations.npz").is_file()


def test_quickstart_refuses_a_bad_budget_in_one_line(tmp_path, capsys):
    rc = cli_main(["quickstart", "--out", str(tmp_path), "--timesteps", "0"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "timesteps" in err


def test_the_embedded_hyperparameters_are_the_recommended_ones():
    """The quickstart trains what zoo_configs/lia_maddpg_dagger.yml recommends for N30-M5."""
    recipe = yaml.safe_load((ROOT / "zoo_configs" / "lia_maddpg_dagger.yml").read_text())["N30-M5"]
    assert HYPERPARAMS == recipe
