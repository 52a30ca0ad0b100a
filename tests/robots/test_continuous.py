"""Continuous joints the short way (issue 29): waypoints unwrapped to the equivalent angle
nearest the previous one, ``continuous="as_given"`` keeps them, IK on the nearest branch.
On the Kinova JACO2 j2s6s200 (joints 1, 4 and 6 continuous) and the UR10 (all revolute) of
example-robot-data (tests/robots/fixtures)."""

import warnings
from pathlib import Path

import numpy as np
import pytest

import armtrack.robots as robots
from armtrack.errors import InputError, InputTypeError
from armtrack.planning import plan, plan_time_optimal
from armtrack.robots.continuous import check_continuous_mode, nearest_equivalent, unwrap_note, unwrap_waypoints

FIX = Path(__file__).parent / "fixtures"
KINOVA = FIX / "kinova" / "kinova.urdf"
UR10 = FIX / "ur10" / "ur10_robot.urdf"
HOME = np.array([0.0, 2.9, 1.5, 0.0, 1.5, 0.0])  # inside the Kinova's revolute ranges


@pytest.fixture(scope="module")
def kinova():
    return robots.from_urdf(KINOVA)


@pytest.fixture(scope="module")
def ur10():
    return robots.from_urdf(UR10)


def _travel(traj, j):
    s = traj.sample(0.001)
    return float(np.sum(np.abs(np.diff(s.q[:, j]))))


def test_kinova_continuous_joints_are_1_4_6(kinova, ur10):
    assert kinova.continuous.tolist() == [True, False, False, True, False, True]
    assert not ur10.continuous.any()  # revolute ±2π: literal angles


def test_kinova_joint1_3_to_minus3_plans_through_0_283_rad(kinova):
    Q = np.array([HOME, HOME])
    Q[0, 0], Q[1, 0] = 3.0, -3.0
    traj = plan([0.0, 2.0], Q, "bspline5", position_lower=kinova.position_lower, position_upper=kinova.position_upper)
    assert traj.waypoints[1, 0] == pytest.approx(-3.0 + 2 * np.pi, abs=1e-15)
    assert _travel(traj, 0) == pytest.approx(2 * np.pi - 6.0, abs=1e-9)  # 0.283 rad
    literal = plan([0.0, 2.0], Q, "bspline5", position_lower=kinova.position_lower,
                   position_upper=kinova.position_upper, continuous="as_given")
    assert _travel(literal, 0) == pytest.approx(6.0, abs=1e-9)
    # without the limits plan() knows no continuous joint: literal angles
    assert _travel(plan([0.0, 2.0], Q, "bspline5"), 0) == pytest.approx(6.0, abs=1e-9)


def test_each_waypoint_nearest_the_previous_one_and_the_first_kept(kinova):
    Q = np.tile(HOME, (4, 1))
    Q[:, 3] = [7.0, -3.0, 3.0, 0.1]  # joint 4: first literal, then each nearest the previous
    out = unwrap_waypoints(Q, kinova.continuous)
    assert out[0, 3] == 7.0
    assert np.all(np.abs(np.diff(out[:, 3])) <= np.pi)
    assert np.allclose(np.mod(out[:, 3] - Q[:, 3] + np.pi, 2 * np.pi) - np.pi, 0.0, atol=1e-12)
    assert np.array_equal(out[:, [1, 2, 4]], Q[:, [1, 2, 4]])


def test_ur10_revolute_joints_keep_their_literal_angles(ur10):
    Q = np.zeros((2, 6))
    Q[0, 0], Q[1, 0] = 3.0, -3.0
    traj = plan([0.0, 3.0], Q, "quintic", position_lower=ur10.position_lower, position_upper=ur10.position_upper)
    assert np.array_equal(traj.waypoints, Q)
    assert _travel(traj, 0) == pytest.approx(6.0, abs=1e-9)


def test_time_optimal_unwraps_with_the_robot(kinova):
    Q = np.array([HOME, HOME])
    Q[0, 5], Q[1, 5] = -3.0, 3.0
    kw = dict(max_acceleration=2.0, robot=kinova)
    short = plan_time_optimal(Q, **kw)
    assert short.waypoints[1, 5] == pytest.approx(3.0 - 2 * np.pi)
    long = plan_time_optimal(Q, continuous="as_given", **kw)
    assert long.waypoints[1, 5] == 3.0 and long.duration > 2 * short.duration


def test_unwrap_note_names_joints_and_waypoints(kinova):
    Q = np.array([HOME, HOME])
    Q[0, 0], Q[1, 0] = 3.0, -3.0
    note = unwrap_note(Q, unwrap_waypoints(Q, kinova.continuous), kinova.joint_names)
    assert "\n" not in note and "j2s6s200_joint_1 waypoint 1 (-3 -> 3.28319)" in note
    assert unwrap_note(Q, Q, kinova.joint_names) is None


@pytest.mark.parametrize("bad", ["literal", 3, None])
def test_bad_mode_named(bad):
    with pytest.raises((InputError, InputTypeError), match="continuous: must be one of shortest, as_given"):
        check_continuous_mode(bad)
    with pytest.raises((InputError, InputTypeError), match="continuous"):
        plan([0.0, 1.0], np.zeros((2, 2)), position_lower=[-1, -1], position_upper=[1, 1], continuous=bad)


def test_ik_without_seed_gives_no_warning_and_the_nearest_branch(kinova):
    q_true = np.array([3.0, 2.5, 1.8, 0.5, 2.0, -2.9])
    T = kinova.fk(q_true)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        q = kinova.ik(T)  # default seed: 0 on the continuous joints, no inf - inf
    assert np.allclose(kinova.fk(q), T, atol=1e-8)
    assert np.all(np.abs(q[kinova.continuous]) <= np.pi + 1e-9)  # nearest the seed 0
    seed = q.copy()
    seed[0] += 4 * np.pi  # the same pose two turns on: the solution follows its seed
    q2 = kinova.ik(T, q0=seed)
    assert q2[0] == pytest.approx(q[0] + 4 * np.pi, abs=1e-6)


def test_nearest_equivalent_moves_only_masked_joints():
    out = nearest_equivalent([3.0, 3.0], [-3.0, -3.0], [True, False])
    assert out[0] == pytest.approx(3.0 - 2 * np.pi) and out[1] == 3.0


# ------------------------------------------------------------------------------- CLI
class _Run:
    def __init__(self, returncode, stdout, stderr):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


@pytest.fixture
def _cli(capsys, monkeypatch):
    from armtrack.cli import main

    def run(*args, cwd):
        monkeypatch.chdir(cwd)
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return _Run(code, out, err)

    return run


def test_cli_plan_unwraps_says_so_and_exports_the_unwrapped_angles(tmp_path, _cli):
    (tmp_path / "w.csv").write_text("3.0,2.9,1.5,0,1.5,0\n-3.0,2.9,1.5,0,1.5,0\n")
    r = _cli("plan", "--robot", KINOVA, "--waypoints", "w.csv", "--out", "p.csv", "--ros-yaml", "p.yaml", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    notes = [ln for ln in r.stdout.splitlines() if "unwrapped" in ln]
    assert len(notes) == 1 and "j2s6s200_joint_1 waypoint 1" in notes[0]
    q1 = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)[:, 1]
    assert q1[-1] == pytest.approx(-3.0 + 2 * np.pi) and np.all(np.diff(q1) >= -1e-12)
    assert "positions: [3.28318530717" in (tmp_path / "p.yaml").read_text()
    r = _cli("plan", "--robot", KINOVA, "--waypoints", "w.csv", "--out", "q.csv", "--continuous", "as-given", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "unwrapped" not in r.stdout
    assert np.loadtxt(tmp_path / "q.csv", delimiter=",", skiprows=1)[-1, 1] == pytest.approx(-3.0)


SCENARIO = """
name = "{name}"
robot = {{ urdf = "{urdf}" }}
armature_kgm2 = 0.05
duration_s = 0.3
{extra}
[reference]
method = "quintic"
segment_s = 2.0
waypoints = [{w0}, {w1}]

[controller]
name = "ctc"

[metrics]
steady_state_window_s = [0.2, 0.3]
band_window_s = [0.0, 0.3]
"""


def _scenario(tmp_path, urdf, w0, w1, extra=""):
    p = tmp_path / f"{Path(urdf).stem}.toml"
    p.write_text(SCENARIO.format(name=p.stem, urdf=urdf, w0=[float(x) for x in w0], w1=[float(x) for x in w1], extra=extra))
    return p


def test_scenario_unwraps_and_as_given_keeps(tmp_path):
    from armtrack.cli._shared import load_scenario_file

    w0, w1 = HOME.copy(), HOME.copy()
    w0[0], w1[0] = 3.0, -3.0
    sc = load_scenario_file(_scenario(tmp_path, KINOVA, w0, w1))
    assert sc.reference.waypoints[1, 0] == pytest.approx(-3.0 + 2 * np.pi)
    assert "j2s6s200_joint_1 waypoint 1" in sc.unwrap_note
    assert "continuous" not in sc.resolved_dict()
    sc2 = load_scenario_file(_scenario(tmp_path, KINOVA, w0, w1, 'continuous = "as_given"'))
    assert sc2.reference.waypoints[1, 0] == -3.0 and sc2.unwrap_note is None
    assert sc2.resolved_dict()["continuous"] == "as_given"


@pytest.mark.parametrize("urdf", [KINOVA, UR10], ids=["kinova", "ur10"])
def test_plan_simulate_animate_on_both_arms(tmp_path, urdf, _cli):
    w0 = HOME if urdf == KINOVA else np.array([0.0, -1.5, 1.5, -1.5, -1.5, 0.0])
    w1 = w0 + np.array([0.1, 0.05, -0.05, 0.1, 0.05, 0.1])
    if urdf == KINOVA:
        w0, w1 = w0.copy(), w1.copy()
        w0[0], w1[0] = 3.1, -3.1  # the short way is 0.083 rad
    sc = _scenario(tmp_path, urdf, w0, w1)
    r = _cli("simulate", sc, "--out", "sim", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert ("unwrapped" in r.stdout) == (urdf == KINOVA)
    r = _cli("animate", "sim", "--out", "anim.html", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "anim.html").stat().st_size > 10_000
    (tmp_path / "w.csv").write_text("\n".join(",".join(map(str, w)) for w in (w0, w1)) + "\n")
    r = _cli("plan", "--robot", urdf, "--waypoints", "w.csv", "--out", "p.csv", cwd=tmp_path)
    assert r.returncode == 0, r.stderr


def test_cartesian_line_stays_on_the_branch_of_its_seed(kinova):
    from armtrack.planning import plan_cartesian

    qa = np.array([3.0 + 2 * np.pi, 2.6, 1.8, 0.4, 2.0, -2.9])  # joint 1 on its second turn
    qb = qa + np.array([0.3, 0.05, -0.05, 0.1, 0.05, 0.3])  # joint 1 crosses 3π
    traj, fraction = plan_cartesian(kinova, np.array([kinova.fk(qa), kinova.fk(qb)]), q0=qa,
                                    max_velocity=0.5, max_acceleration=2.0)
    assert fraction == 1.0
    q = traj.waypoints
    assert np.allclose(kinova.fk(q[-1]), kinova.fk(qb), atol=1e-6)
    assert np.all(np.abs(q[:, 0] - qa[0]) < 1.0) and np.all(np.abs(np.diff(q, axis=0)) < 0.1)


def test_the_scenario_key_takes_the_modes_of_robots_continuous():
    import typing

    from armtrack.robots.continuous import CONTINUOUS_MODES, DEFAULT_CONTINUOUS
    from armtrack.scenario.schema import ScenarioModel

    field = ScenarioModel.model_fields["continuous"]
    assert typing.get_args(field.annotation) == CONTINUOUS_MODES and field.default == DEFAULT_CONTINUOUS
