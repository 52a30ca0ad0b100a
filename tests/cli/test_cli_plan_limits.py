"""``armtrack plan`` keeps plans inside the robot's position limits: a curve that leaves
them between waypoints is refused in one line before anything is written (its ROS bag,
YAML and JSON included), ``--allow-limit-violation`` writes it with a warning, and
``--time-optimal`` gives a plan that stays inside. Messages name the option the user gave."""

import numpy as np
import pytest

from armtrack import robots
from armtrack.cli import main

PANDA = robots.from_urdf(robots.panda_urdf_path())


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def waypoints(tmp_path):
    """Five Panda waypoints, each >= 0.3 rad inside the limits, whose bspline5 at 0.9 of the
    speed limits reaches 5.191 rad on joint 6 (limit 3.7525) between them."""
    Q = np.random.default_rng(7).uniform(PANDA.position_lower + 0.3, PANDA.position_upper - 0.3, size=(5, 7))
    p = tmp_path / "W.csv"
    np.savetxt(p, Q, delimiter=",", fmt="%.17g")
    return p


def plan_args(tmp_path, waypoints, *extra):
    return ("plan", "--robot", robots.panda_urdf_path(), "--waypoints", waypoints, "--method", "bspline5",
            "--speed-fraction", "0.9", "--out", tmp_path / "p.csv", *extra)


def test_a_plan_outside_the_position_limits_is_refused_and_nothing_is_written(tmp_path, capsys, waypoints):
    outputs = ("--ros-bag", tmp_path / "bag", "--ros-yaml", tmp_path / "p.yaml", "--save", tmp_path / "p.json")
    code, out, err = run(capsys, *plan_args(tmp_path, waypoints, *outputs))
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    line = lines[0]
    assert line.startswith("armtrack: error: joint 6 (panda_joint6) leaves its position limits [-0.0175, 3.7525] rad")
    # the Panda publishes acceleration limits: --time-optimal needs nothing more
    for part in ("reaches 5.19119 rad at t = ", "above the upper limit 3.7525 rad",
                 "; --time-optimal keeps positions inside", "add waypoints", "--allow-limit-violation"):
        assert part in line, (part, line)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["W.csv"]


def test_the_cartesian_path_is_checked_the_same_way(tmp_path, capsys):
    # tool positions of the five waypoints above: IK gives other joint waypoints, whose
    # bspline5 also leaves the limits between them (joint 1 reaches 4.13 rad, limit 2.897)
    Q = np.random.default_rng(7).uniform(PANDA.position_lower + 0.3, PANDA.position_upper - 0.3, size=(5, 7))
    p = tmp_path / "P.csv"
    np.savetxt(p, [PANDA.tool_position(q) for q in Q], delimiter=",", fmt="%.17g", header="x,y,z", comments="")
    code, _, err = run(capsys, "plan", "--robot", robots.panda_urdf_path(), "--waypoints", p, "--cartesian",
                       "--speed-fraction", "0.9", "--out", tmp_path / "p.csv", "--ros-yaml", tmp_path / "p.yaml")
    assert code == 2
    assert err.startswith("armtrack: error: joint 1 (panda_joint1) leaves its position limits [-2.8973, 2.8973] rad")
    assert "--time-optimal keeps positions inside" in err and "--allow-limit-violation" in err
    assert sorted(x.name for x in tmp_path.iterdir()) == ["P.csv"]


def test_where_the_robot_publishes_no_acceleration_limit_the_hint_asks_for_one(tmp_path, capsys):
    assert robots.load("puma560").acceleration_limit is None
    W = np.array(_puma_dipping()["reference"]["waypoints"])
    p = tmp_path / "W.csv"
    np.savetxt(p, W, delimiter=",", fmt="%.17g")
    code, _, err = run(capsys, "plan", "--robot", "puma560", "--waypoints", p, "--times",
                       ",".join(str(2.0 * k) for k in range(len(W))), "--out", tmp_path / "p.csv")
    assert code == 2
    assert err.startswith("armtrack: error: joint 2 (joint2) leaves its position limits [-0.785398, 3.92699] rad: "
                          "it reaches -0.937944 rad at t = 4.96") and "below the lower limit" in err
    assert "; --time-optimal with --max-acceleration keeps positions inside" in err


def test_allow_limit_violation_writes_its_samples_with_a_warning_and_nothing_a_robot_executes(
        tmp_path, capsys, waypoints):
    code, out, err = run(capsys, *plan_args(tmp_path, waypoints, "--allow-limit-violation"))
    assert code == 0, err
    warning = [ln for ln in err.splitlines() if ln.startswith("armtrack: warning:")]
    assert len(warning) == 1 and "joint 6 (panda_joint6)" in warning[0] and "5.19119 rad" in warning[0]
    assert "(allowed by --allow-limit-violation)" in warning[0]
    q = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)[:, 1:8]
    assert q[:, 5].max() > 5.19  # the curve as planned, not clipped
    (tmp_path / "p.csv").unlink()
    code, out, err = run(capsys, *plan_args(tmp_path, waypoints, "--allow-limit-violation", "--ros-bag",
                                            tmp_path / "bag", "--save", tmp_path / "p.json"))
    assert code == 2 and err.startswith("armtrack: error: --save: not written from a plan outside the robot's limits")
    assert "5.19119 rad" in err and len(err.strip().splitlines()) == 1
    assert not any(tmp_path.glob("p.*")) and not (tmp_path / "bag").exists()


def test_time_optimal_keeps_the_same_waypoints_inside(tmp_path, capsys, waypoints):
    code, _, err = run(capsys, "plan", "--robot", robots.panda_urdf_path(), "--waypoints", waypoints,
                       "--time-optimal", "--out", tmp_path / "p.csv",
                       "--ros-yaml", tmp_path / "p.yaml")
    assert code == 0, err
    q = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)[:, 1:8]
    assert np.all(q >= PANDA.position_lower - 1e-9) and np.all(q <= PANDA.position_upper + 1e-9)


@pytest.mark.parametrize("option, value, start", [
    ("--max-velocity", "1e-300", "armtrack: error: --max-velocity[1] (joint 2): must be large enough to move "
                                  "through the waypoints in at most 1e+09 s, got 1e-300 rad/s"),
    ("--speed-fraction", "1e-300", "armtrack: error: --speed-fraction: 1e-300 of the robot's velocity limits is too "
                                    "small to plan: max_velocity[1] (joint 2): must be large enough"),
])
def test_a_tiny_speed_cap_names_the_option_given(tmp_path, capsys, waypoints, option, value, start):
    code, _, err = run(capsys, "plan", "--robot", "planar2", "--waypoints", _planar2_csv(tmp_path),
                       option, value, "--out", tmp_path / "p.csv")
    assert code == 2
    line = err.strip()
    assert line.startswith(start), line
    assert "times[" not in line and "nan" not in line


def _planar2_csv(tmp_path):
    p = tmp_path / "planar2.csv"
    p.write_text("0,0\n0.5,0.3\n0.2,-0.4\n")
    return p


@pytest.mark.parametrize("argv, start", [
    (["plan", "--nope"], "armtrack: error: plan: "),
    (["nosuchcommand"], "armtrack: error: argument command: invalid choice"),
])
def test_an_error_line_has_one_prefix(capsys, argv, start):
    code, _, err = run(capsys, *argv)
    assert code == 2 and err.startswith(start) and err.count("armtrack:") == 1, err


def _puma_dipping(**extra) -> dict:
    """The shipped PUMA 560 scenario, 0.05 s, with a reference that dips to -0.938 rad on
    joint 2 (limit -0.7854) between waypoints that are all inside."""
    import tomllib

    from armtrack.scenario import builtin_scenario_path

    d = tomllib.loads(builtin_scenario_path("puma560_tracking").read_text())
    W = np.array(d["reference"]["waypoints"])
    W[1:5, 1] = [0.2, -0.7, -0.7, 0.2]
    d["reference"]["waypoints"] = W.tolist()
    d.update(duration_s=0.05, events=[], metrics={}, initial={}, **extra)
    return d


def test_simulate_refuses_a_reference_outside_the_limits_or_runs_it_saying_so(tmp_path, capsys):
    import json

    import tomli_w

    bad = tmp_path / "bad.toml"
    bad.write_text(tomli_w.dumps(_puma_dipping()))
    code, out, err = run(capsys, "simulate", bad, "--out", tmp_path / "run")
    assert code == 2 and not (tmp_path / "run").exists()
    assert err.startswith("armtrack: error: reference: joint 2 (joint2) leaves its position limits") and \
        "allow_limit_violation = true" in err and len(err.strip().splitlines()) == 1
    ok = tmp_path / "ok.toml"
    ok.write_text(tomli_w.dumps(_puma_dipping(allow_limit_violation=True)))
    code, out, err = run(capsys, "simulate", ok, "--out", tmp_path / "run")
    assert code == 0, err
    assert "the reference leaves the robot's position limits (allowed by allow_limit_violation = true" in err
    metrics = json.loads((tmp_path / "run" / "metrics.json").read_text())
    assert metrics["reference_outside_limits"] is True and metrics["status"] == "ok"
