"""``sb3-swarm quickstart`` on a tiny budget writes its report, plot and GIF."""

from sb3_swarm.cli import main as cli_main


def test_quickstart_writes_summary_plot_and_gif(tmp_path, capsys):
    out = tmp_path / "quickstart"
    rc = cli_main(["quickstart", "--out", str(out), "--timesteps", "300", "--scenarios", "2",
                   "--validation-scenarios", "1", "--episode-steps", "8"])
    printed = capsys.readouterr().out
    assert rc == 0
    summary = (out / "summary.md").read_text()
    for method in ("| lia_maddpg |", "| lia_maddpg+pi |", "| greedy |", "| greedy_utility |",
                   "| oracle |"):
        assert method in summary
    assert "300 timesteps" in summary and "seed 100000" in summary
    assert (out / "learning_curve.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (out / "episode.gif").read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    assert (out / "summary.csv").is_file() and (out / "scenarios.csv").is_file()
    for name in ("summary.md", "learning_curve.png", "episode.gif"):
        assert str(out / name) in printed  # it says where they are
    runs = list((out / "logs" / "lia_maddpg").iterdir())
    assert len(runs) == 1 and (runs[0] / "evaluations.npz").is_file()


def test_quickstart_refuses_a_bad_budget_in_one_line(tmp_path, capsys):
    rc = cli_main(["quickstart", "--out", str(tmp_path), "--timesteps", "0"])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "\n" not in err and "timesteps" in err
