"""armtrack plan checks every plan for self-collision before writing it (--srdf,
--allow-collisions), and reads xacro robots (--package-path, --xacro-arg)."""

from pathlib import Path

import pytest

from armtrack.cli import main

FIX = Path(__file__).resolve().parents[1] / "robots" / "fixtures"
FOLDING = str(FIX / "folding" / "folding_arm.urdf")
PKG_DIR = FIX / "xacro_panda" / "panda_test_description"
XACRO = str(PKG_DIR / "urdf" / "panda.urdf.xacro")


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def fold(tmp_path):
    p = tmp_path / "fold.csv"
    p.write_text("0,0,0\n0,0.6,0.3\n0,1.5,0.2\n")
    return p


@pytest.mark.parametrize("extra", [[], ["--time-optimal", "--max-acceleration", "3"],
                                   ["--method", "trapezoidal", "--max-acceleration", "3"]])
def test_a_folding_plan_is_refused_in_one_line(capsys, tmp_path, fold, extra):
    out_csv = tmp_path / "plan.csv"
    code, out, err = run(capsys, "plan", "--robot", FOLDING, "--waypoints", fold, "--out", out_csv, *extra)
    assert code == 2 and out == "" and not out_csv.exists()
    assert len(err.strip().splitlines()) == 1
    assert err.startswith("armtrack: error: the plan collides with itself: links base_link and link3 touch at t = ")
    assert err.rstrip().endswith("or pass --allow-collisions to write it anyway")


def test_tool_waypoints_into_the_base_are_refused(capsys, tmp_path):
    """--cartesian (IK at each tool position; --cartesian-line, which needs 6 joints, ends in
    the same check before writing)."""
    tool = tmp_path / "tool.csv"
    tool.write_text("x,y,z\n0.6,0,0.4\n0.1,0,0.12\n")
    code, _, err = run(capsys, "plan", "--robot", FOLDING, "--waypoints", tool, "--cartesian",
                       "--out", tmp_path / "p.csv")
    assert code == 2 and "the plan collides with itself: links base_link and " in err


def test_allow_collisions_writes_it_with_a_warning(capsys, tmp_path, fold):
    out_csv = tmp_path / "plan.csv"
    code, out, err = run(capsys, "plan", "--robot", FOLDING, "--waypoints", fold, "--out", out_csv, "--allow-collisions")
    assert code == 0 and out_csv.is_file()
    assert err.startswith("armtrack: warning: the plan collides with itself: links base_link and link3 touch at t = ")
    assert "(allowed by --allow-collisions)" in err
    assert out.splitlines()[0].endswith("; links base_link and link3 collide (written by --allow-collisions)")


def test_an_srdf_lets_the_pairs_it_disables_touch(capsys, tmp_path):
    srdf = tmp_path / "arm.srdf"
    srdf.write_text('<robot name="folding_arm"><disable_collisions link1="base_link" link2="link3" reason="Never"/>'
                    '<disable_collisions link1="base_link" link2="link2" reason="Never"/>'
                    '<disable_collisions link1="base_link" link2="tool_link" reason="Never"/></robot>')
    way = tmp_path / "w.csv"
    way.write_text("0,0,0\n0,0.6,0.3\n0,1.2,0.2\n")
    code, out, err = run(capsys, "plan", "--robot", FOLDING, "--waypoints", way, "--out", tmp_path / "p.csv",
                         "--srdf", srdf)
    assert code == 0, err
    assert out.splitlines()[0].endswith("; no self-collision in 2251 samples "
                                        "(3 link pairs checked (1 rigid, 3 adjacent, 3 srdf left out))")
    code, _, err = run(capsys, "plan", "--robot", FOLDING, "--waypoints", way, "--out", tmp_path / "p.csv",
                       "--srdf", tmp_path / "none.srdf")
    assert code == 2 and err.startswith("armtrack: error: --srdf: SRDF ") and "none.srdf" in err


def test_a_robot_without_geometry_is_said_not_checked_once(capsys, tmp_path):
    way = tmp_path / "w.csv"
    way.write_text("0,0,0,0,0,0\n0.3,0.2,0,-1.2,0,1.6\n")
    code, out, err = run(capsys, "plan", "--robot", "ur5", "--waypoints", way, "--out", tmp_path / "p.csv")
    assert code == 0 and err == ""
    assert out.count("no collision geometry: not checked") == 1
    assert out.splitlines()[0].endswith(" 6 joints -> " + str(tmp_path / "p.csv") + "; no collision geometry: not checked")


def test_panda_plans_are_checked_against_its_collision_meshes(capsys, tmp_path):
    way = tmp_path / "w.csv"
    way.write_text("0,0,0,-1.5,0,1.5,0\n0.3,0.2,0,-1.2,0,1.6,0.2\n")
    code, out, err = run(capsys, "plan", "--robot", "panda", "--waypoints", way, "--out", tmp_path / "p.csv")
    assert code == 0 and err == ""
    assert out.splitlines()[0].endswith(" samples (40 link pairs checked (6 rigid, 7 adjacent, 2 home left out))")
    assert "; no self-collision in " in out.splitlines()[0]
    way.write_text("0,0,0,-1.5708,0,0,0\n0,0,0,-3.0,0,0.3,0\n")
    code, out, err = run(capsys, "plan", "--robot", "panda", "--waypoints", way, "--out", tmp_path / "p.csv")
    assert code == 2 and "links panda_hand and panda_link1 touch at t = " in err


def test_plan_and_robots_read_a_xacro_robot(capsys, tmp_path):
    code, out, err = run(capsys, "robots", "--robot", XACRO, "--package-path", f"panda_test_description={PKG_DIR}")
    assert code == 0, err
    assert out.startswith("panda.urdf.xacro: 7 joints, base frame panda_link0, tool frame panda_hand_tcp")
    code, out, err = run(capsys, "robots", "--robot", XACRO, "--package-path", f"panda_test_description={PKG_DIR}",
                         "--xacro-arg", "arm_id=fr3", "--xacro-arg", "hand=false")
    assert code == 0 and "tool frame fr3_link8" in out
    way = tmp_path / "w.csv"
    way.write_text("0,0,0,-1.5,0,1.5,0\n0.3,0.2,0,-1.2,0,1.6,0.2\n")
    code, out, err = run(capsys, "plan", "--robot", XACRO, "--package-path", f"panda_test_description={PKG_DIR}",
                         "--waypoints", way, "--out", tmp_path / "p.csv")
    assert code == 0, err


@pytest.mark.parametrize("argv, start", [
    (["--robot", XACRO], "armtrack: error: path: cannot expand xacro "),
    (["--robot", XACRO, "--package-path", "panda_test_description"], "armtrack: error: --package-path[0]: must be PKG=DIR"),
    (["--robot", FOLDING, "--xacro-arg", "a=b"], "armtrack: error: --xacro-arg: applies to a .xacro --robot only"),
    (["--robot", "ur5", "--package-path", "a=."], "armtrack: error: --package-path: must be used with a URDF --robot"),
])
def test_xacro_mistakes_are_one_line(capsys, monkeypatch, argv, start):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    code, out, err = run(capsys, "robots", *argv)
    assert code == 2 and err.startswith(start) and len(err.strip().splitlines()) == 1
