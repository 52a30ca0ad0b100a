"""Tool waypoint files: positions, or poses by quaternion or roll-pitch-yaw, by header."""

import math

import numpy as np
import pytest

from armtrack.errors import InputError
from armtrack.planning.poses import read_tool_waypoints, rpy_matrix


def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_rpy_is_urdf_fixed_axis_rz_ry_rx():
    r, p, y = 0.3, -1.1, 2.4
    np.testing.assert_allclose(rpy_matrix(r, p, y), _rz(y) @ _ry(p) @ _rx(r), atol=1e-15)


def test_quaternion_and_rpy_files_give_the_same_poses(tmp_path):
    r, p, y = 0.3, -1.1, 2.4
    R = _rz(y) @ _ry(p) @ _rx(r)
    # the quaternion of R by Shepperd's formula (w largest is not needed: w > 0 here)
    w = 0.5 * math.sqrt(1 + np.trace(R))
    q = [float(v) for v in ((R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w)]
    (tmp_path / "q.csv").write_text("# poses\nqw,x,y,z,qx,qy,qz\n" + f"{q[3]!r},0.1,0.2,0.3,{q[0]!r},{q[1]!r},{q[2]!r}\n"
                                    + "1,0.4,0.5,0.6,0,0,0\n")
    (tmp_path / "e.csv").write_text(f"x,y,z,roll,pitch,yaw\n0.1,0.2,0.3,{r!r},{p!r},{y!r}\n0.4,0.5,0.6,0,0,0\n")
    a, b = read_tool_waypoints(tmp_path / "q.csv"), read_tool_waypoints(tmp_path / "e.csv")
    np.testing.assert_allclose(a.positions, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])
    np.testing.assert_allclose(a.rotations, b.rotations, atol=1e-14)
    np.testing.assert_allclose(a.rotations[0], R, atol=1e-14)
    np.testing.assert_allclose(a.poses[1], np.eye(4) + np.pad(np.array([[0.4], [0.5], [0.6]]), ((0, 1), (3, 0))), atol=0)
    assert a.lines == [3, 4]


def test_position_only_files_are_read_as_before(tmp_path):
    (tmp_path / "p.csv").write_text("0.1,0.2,0.3\n0.4,0.5,0.6\n")
    (tmp_path / "h.csv").write_text("z,x,y\n0.3,0.1,0.2\n0.6,0.4,0.5\n")
    for f in ("p.csv", "h.csv"):
        w = read_tool_waypoints(tmp_path / f)
        assert w.rotations is None
        np.testing.assert_array_equal(w.poses, [[0.1, 0.2, 0.3], [0.4, 0.5, 0.6]])


def test_a_rounded_quaternion_is_normalised_a_wrong_one_refused(tmp_path):
    (tmp_path / "ok.csv").write_text("x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0.7071,0.7071\n1,0,0,0,0,0,1\n")
    R = read_tool_waypoints(tmp_path / "ok.csv").rotations[0]
    np.testing.assert_allclose(R, _rz(math.pi / 2), atol=1e-12)
    (tmp_path / "bad.csv").write_text("x,y,z,qx,qy,qz,qw\n0,0,0,0,0,0,1\n1,0,0,0,0,0.5,0.5\n")
    with pytest.raises(InputError, match=r"^--waypoints: '.*bad.csv' row 3: the quaternion qx,qy,qz,qw must have norm 1 .*got norm 0.707107"):
        read_tool_waypoints(tmp_path / "bad.csv", "--waypoints")


@pytest.mark.parametrize(
    "text, match",
    [
        ("x,y,z,qx,qy,qz\n0,0,0,0,0,0\n", r"must be numbers or a header naming the 7 columns"),
        ("x,y,z,roll,pitch,yaw\n0,0,0,0,0\n", r"row 2: must have 6 columns \(a tool pose x,y,z \[m\], roll,pitch,yaw \[rad\]\)"),
        ("x,y,z,roll,pitch,yaw\n0,0,0,0,0,nan\n", r"row 2, column 6: must be finite"),
    ],
)
def test_bad_files_name_row_and_column(tmp_path, text, match):
    (tmp_path / "w.csv").write_text(text)
    with pytest.raises(InputError, match=match):
        read_tool_waypoints(tmp_path / "w.csv", "--waypoints")


def test_roll_pitch_yaw_that_can_only_be_degrees_are_refused_naming_the_unit_or_read_with_degrees(tmp_path):
    (tmp_path / "d.csv").write_text("x,y,z,roll,pitch,yaw\n0.4,0,0.4,0,-90,0\n0.4,0.1,0.4,180,0,0\n")
    with pytest.raises(InputError) as ei:
        read_tool_waypoints(tmp_path / "d.csv", "--waypoints")
    msg = str(ei.value)
    assert msg.startswith(f"--waypoints: {str(tmp_path / 'd.csv')!r} row 2, pitch = -90: can only be degrees")
    assert "read in radians" in msg and "degrees=True" in msg
    w = read_tool_waypoints(tmp_path / "d.csv", degrees=True)
    np.testing.assert_allclose(w.rotations[0], _ry(-math.pi / 2), atol=1e-15)
    np.testing.assert_allclose(w.rotations[1], _rx(math.pi), atol=1e-15)
    # a _deg column says its unit: refused as radians, read with degrees=True
    (tmp_path / "n.csv").write_text("x,y,z,roll_deg,pitch_deg,yaw_deg\n0.4,0,0.4,0,-5,0\n0.4,0.1,0.4,0,0,0\n")
    with pytest.raises(InputError, match=r"column 'pitch_deg' holds degrees, read as radians unless degrees=True"):
        read_tool_waypoints(tmp_path / "n.csv")
    np.testing.assert_allclose(read_tool_waypoints(tmp_path / "n.csv", degrees=True).rotations[0],
                               _ry(math.radians(-5)), atol=1e-15)
    # radians within ±2π pass as before (a full turn and a bit is still radians)
    (tmp_path / "r.csv").write_text("x,y,z,roll,pitch,yaw\n0.4,0,0.4,6.28,-1.57,0\n0.4,0.1,0.4,0,0,0\n")
    assert read_tool_waypoints(tmp_path / "r.csv").rotations.shape == (2, 3, 3)
