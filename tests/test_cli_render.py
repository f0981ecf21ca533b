import pytest

from sb3_swarm.cli import main


def test_render_gif_numpy_and_pybullet(tmp_path, capsys):
    for backend in ("numpy", "pybullet"):
        out = tmp_path / f"{backend}.gif"
        assert main(["render", "--env", "N6-M2", "--method", "greedy", "--backend", backend,
                     "--out", str(out), "--no-progress"]) == 0
        assert out.stat().st_size > 0


@pytest.mark.parametrize("args,message", [
    (["--backend", "bogus"], "backend"),
    (["--out", "/proc/nowhere/run.gif"], "cannot write"),
    (["--out", "run.txt"], ".gif"),
    (["--accel-limit", "1.0"], "--backend pybullet"),
])
def test_render_errors_are_one_line(args, message, capsys, tmp_path):
    argv = ["render", "--env", "N6-M2", "--no-progress"]
    if "--out" not in args:
        argv += ["--out", str(tmp_path / "run.gif")]
    assert main(argv + args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


def test_evaluate_under_physics(capsys):
    assert main(["evaluate", "--env", "N6-M2", "--scenarios", "1", "--methods", "greedy",
                 "--backend", "pybullet", "--accel-limit", "1.0"]) == 0
    assert "backend pybullet" in capsys.readouterr().out
