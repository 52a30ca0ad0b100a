"""``armtrack plan``: what a robot would execute (``--save``, ``--ros-yaml``, ``--ros-bag``)
is never written from a plan outside the robot's limits, ``--time-optimal`` included; one
file is never two of the command's files; an option that would do nothing is refused; a
late failure leaves every earlier file whole."""

from pathlib import Path

import numpy as np
import pytest

from armtrack import robots
from armtrack.cli import main

ROOT = Path(__file__).resolve().parents[2]
UR5_WP = ROOT / "examples" / "ur5_waypoints.csv"
P2_WP = ROOT / "examples" / "planar2_waypoints.csv"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_error(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("armtrack: error: "), err
    return lines[0]


def _time_optimal(tmp_path, *extra):
    return ("plan", "--robot", "ur5", "--waypoints", UR5_WP, "--time-optimal", "--max-velocity", "100",
            "--max-acceleration", "50", "--max-jerk", "5000", "--out", tmp_path / "t.csv", *extra)


def test_a_time_optimal_plan_over_the_robots_velocity_limits_is_refused_unless_allowed(tmp_path, capsys):
    """--max-velocity above the UR5's pi rad/s gave a plan at 10 rad/s, written with exit 0."""
    code, _, err = run(capsys, *_time_optimal(tmp_path, "--save", tmp_path / "t.json"))
    line = one_error(err)
    assert code == 2 and "exceeds its velocity limit 3.14159 rad/s" in line and "--allow-limit-violation" in line
    assert not any(tmp_path.iterdir())
    code, _, err = run(capsys, *_time_optimal(tmp_path, "--allow-limit-violation"))
    assert code == 0 and (tmp_path / "t.csv").is_file()
    assert "exceeds its velocity limit" in err and "(allowed by --allow-limit-violation)" in err
    dq = np.loadtxt(tmp_path / "t.csv", delimiter=",", skiprows=1)[:, 7:13]
    assert np.abs(dq).max() > np.pi  # the plan as asked for, with the warning


@pytest.mark.parametrize("extra", [("--save", "p.json"), ("--ros-yaml", "p.yaml"), ("--ros-bag", "bag")])
def test_what_a_robot_executes_is_never_written_from_a_plan_outside_its_limits(tmp_path, capsys, extra):
    flag, name = extra
    code, _, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", UR5_WP, "--max-velocity", "5",
                       "--allow-limit-violation", "--out", tmp_path / "p.csv", flag, tmp_path / name)
    line = one_error(err)
    assert code == 2 and line.startswith(f"armtrack: error: {flag}: ") and "exceeds its velocity limit" in line
    assert not any(tmp_path.iterdir())  # the CSV neither: nothing half done


@pytest.mark.parametrize("flags", [("--out", "--waypoints"), ("--out", "--save"), ("--save", "--ros-yaml"),
                                   ("--out", "--plot")])
def test_one_file_is_never_two_of_the_commands_files(tmp_path, capsys, flags):
    wp = tmp_path / "w.csv"
    wp.write_bytes(P2_WP.read_bytes())
    same = wp if "--waypoints" in flags else tmp_path / ("x.png" if "--plot" in flags else "x.csv")
    argv = {"--robot": "planar2", "--waypoints": wp, "--out": tmp_path / "o.csv"}
    for f in flags:
        argv[f] = same
    code, _, err = run(capsys, "plan", *[x for kv in argv.items() for x in kv])
    line = one_error(err)
    assert code == 2 and all(f in line for f in flags)
    assert wp.read_bytes() == P2_WP.read_bytes() and not (tmp_path / "o.csv").exists() and not (tmp_path / "x.csv").exists()


@pytest.mark.parametrize("extra, flag", [
    (("--times", "0,1,2,3,4", "--speed-fraction", "0.01"), "--speed-fraction"),
    (("--max-step", "0.1"), "--max-step"),
])
def test_an_option_that_would_do_nothing_is_refused(tmp_path, capsys, extra, flag):
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", P2_WP, "--out", tmp_path / "o.csv", *extra)
    line = one_error(err)
    assert code == 2 and line.startswith(f"armtrack: error: {flag}: ") and not (tmp_path / "o.csv").exists()


def test_plan_refuses_a_velocity_cap_it_would_ignore_for_given_times():
    from armtrack.errors import InputError
    from armtrack.planning import plan

    Q = np.array([[0.0, 0.0], [0.5, 0.2], [1.0, 0.0]])
    with pytest.raises(InputError, match=r"^max_velocity: .*times"):
        plan([0.0, 1.0, 2.0], Q, "bspline5", max_velocity=0.1)


def test_a_late_failure_leaves_every_earlier_file_whole(tmp_path, capsys, monkeypatch):
    """The CSV was renamed into place before the figure failed: the old plan was lost."""
    from armtrack.report import figures

    out = tmp_path / "o.csv"
    out.write_text("the earlier plan\n")

    def broken(traj, path):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(figures, "plot_trajectory", broken)
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", P2_WP, "--out", out,
                       "--plot", tmp_path / "o.png")
    line = one_error(err)
    assert code == 2 and "--plot" in line and str(tmp_path / "o.png") in line and ".o.png." not in line
    assert out.read_text() == "the earlier plan\n" and sorted(p.name for p in tmp_path.iterdir()) == ["o.csv"]
