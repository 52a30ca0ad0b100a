"""Plain mistakes a reviewer made, each answered in one line that says what is wrong."""

from pathlib import Path

import pytest

from armtrack.cli import main

ROOT = Path(__file__).resolve().parents[2]


def one_error(capsys, *argv) -> str:
    code = main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2 and len(lines) == 1 and lines[0].startswith("armtrack: error: "), (code, err)
    return lines[0]


def test_a_folder_where_a_file_is_expected_is_called_a_folder(tmp_path, capsys):
    d = tmp_path / "adir"
    d.mkdir()
    line = one_error(capsys, "plan", "--robot", "planar2", "--waypoints", d, "--out", tmp_path / "o.csv")
    assert f"--waypoints: {str(d)!r} is a folder, not a file" in line
    s = tmp_path / "sc.toml"
    s.mkdir()
    line = one_error(capsys, "simulate", s, "--out", tmp_path / "run")
    assert f"{str(s)!r} is a folder, not a file" in line


def test_an_empty_controller_name_is_refused(tmp_path, capsys):
    line = one_error(capsys, "compare", ROOT / "examples" / "planar2_load_change.toml", "--controllers", "afnnc,,pd",
                     "--out", tmp_path / "c")
    assert "--controllers: " in line and "empty" in line and "'afnnc,,pd'" in line


def test_times_of_the_wrong_count_name_the_option(tmp_path, capsys):
    line = one_error(capsys, "plan", "--robot", "planar2", "--waypoints", ROOT / "examples" / "planar2_waypoints.csv",
                     "--times", "0,1,2", "--out", tmp_path / "o.csv")
    assert line.startswith("armtrack: error: --times: ") and "waypoints" in line


def test_saving_a_trajectory_onto_a_folder_names_the_path(tmp_path):
    import numpy as np

    from armtrack.errors import InputError
    from armtrack.planning import plan

    traj = plan([0.0, 1.0], np.array([[0.0], [1.0]]), "cubic")
    with pytest.raises(InputError, match=r"^path: .* is a folder"):
        traj.save(tmp_path)


def test_library_keywords_are_named_as_the_options_the_user_gave(tmp_path, capsys):
    wp = ROOT / "examples" / "planar2_waypoints.csv"
    line = one_error(capsys, "plan", "--robot", "planar2", "--waypoints", wp, "--out", tmp_path / "o.csv",
                     "--topic", "bad topic")
    assert line.startswith("armtrack: error: --topic: ")
    line = one_error(capsys, "rectangle", "--spacing-cm", "1e-6", "--out", tmp_path / "r")
    assert line.startswith("armtrack: error: --spacing-cm: ")
    one = ROOT / "tests" / "robots" / "fixtures" / "ur5" / "ur5_robot.urdf"
    line = one_error(capsys, "robots", "--robot", one, "--joints", "no_such_joint")
    assert line.startswith("armtrack: error: --joints")
