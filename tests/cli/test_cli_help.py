"""What the command line says: one worked example per ``--help``, every choice from its
registry, hints in the command line's words, the last line of ``reproduce``."""

import shlex
from pathlib import Path

import pytest

from armtrack.cli import build_parser, main
from armtrack.cli._examples import EXAMPLES

ROOT = Path(__file__).resolve().parents[2]


def _help(capsys, *argv) -> str:
    with pytest.raises(SystemExit) as ei:
        main([*argv, "--help"])
    assert ei.value.code == 0
    return capsys.readouterr().out


def test_every_command_has_an_example():
    assert set(EXAMPLES) == set(build_parser()._subparsers._group_actions[0].choices)


@pytest.mark.parametrize("command", sorted(EXAMPLES))
def test_every_help_ends_with_its_worked_example_which_parses_and_names_files_that_exist(capsys, command):
    out = _help(capsys, command)
    what, line = EXAMPLES[command]
    assert out.rstrip().endswith(f"example ({what}):\n  $ {line}")  # kept on its own line, not reflowed
    words = shlex.split(line)
    assert words[:2] == ["armtrack", command]
    args = build_parser().parse_args(words[1:])
    assert args.command == command
    for w in words:
        if w.startswith("examples/"):
            assert (ROOT / w).is_file(), w


def test_plan_method_help_lists_every_planner_of_the_registry_with_the_profiles(capsys):
    from armtrack.planning import METHODS, PROFILES

    out = " ".join(_help(capsys, "plan").split())
    assert "trapezoidal" in PROFILES
    assert f"planner, one of: {', '.join(METHODS + PROFILES)}" in out


def _mimic_urdf(tmp_path) -> Path:
    def link(n):
        return (f'<link name="{n}"><inertial><mass value="1"/>'
                '<inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.015"/></inertial></link>')

    def joint(n, parent, child, extra=""):
        return (f'<joint name="{n}" type="revolute"><parent link="{parent}"/><child link="{child}"/>'
                f'<origin xyz="0 0 0.3"/><axis xyz="0 1 0"/><limit lower="-2" upper="2" effort="40" velocity="2"/>'
                f'{extra}</joint>')

    body = "".join(link(n) for n in ("base", "a", "b", "c"))
    body += joint("j1", "base", "a") + joint("j2", "a", "b") + joint("j3", "b", "c", '<mimic joint="j2" multiplier="2"/>')
    p = tmp_path / "mimic.urdf"
    p.write_text(f'<?xml version="1.0"?>\n<robot name="t">{body}</robot>\n')
    return p


def test_the_mimic_refusal_speaks_python_in_python_and_options_on_the_command_line(tmp_path, capsys):
    from armtrack import robots
    from armtrack.errors import InputError

    p = _mimic_urdf(tmp_path)
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p)
    assert "choose joints=['j1', 'j2'], without it" in str(ei.value)
    assert main(["robots", "--robot", str(p)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "joints=[" not in err
    assert "choose --joints j1,j2, without it" in err
    assert main(["robots", "--robot", str(p), "--joints", "j1,j2"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "joints=[" not in err and "locked={" not in err
    assert "or choose --joints j1, without 'j2'" in err
    assert "locked = { j3 = VALUE } in a scenario file's robot table" in err


def test_the_last_line_of_reproduce_says_what_the_counted_runs_are_and_where_they_are_listed():
    from armtrack.cli.reproduce import counts_line

    d = {"count": {"n": 25, "confirmed": 1, "not confirmed": 8, "inconclusive": 16, "cannot fail": 0, "not judged": 0},
         "limits_exceeded": [{}] * 25, "failures": [{}] * 2}
    line = counts_line(d, Path("armtrack-report") / "index.html")
    assert "\n" not in line
    assert "25 runs exceeded a limit (they finished, but a drive's torque saturated too often or a joint left its " \
           "velocity or position limits: counted in every number and marked)" in line
    assert "2 diverged or failed (left out of every number)" in line
    assert line.endswith('listed in armtrack-report/index.html section 6 "Runs that exceeded a limit, diverged or '
                         'failed" and in results.json (limits_exceeded, failures)')


def test_the_default_report_folders_are_ignored_by_git():
    lines = (ROOT / ".gitignore").read_text().splitlines()
    from armtrack.cli.reproduce import DEFAULT_OUT, DEFAULT_OUT_QUICK

    assert f"{DEFAULT_OUT}/" in lines and f"{DEFAULT_OUT_QUICK}/" in lines


def test_docs_help_lists_the_shipped_documents(capsys):
    from armtrack.docs import NAMES

    out = " ".join(_help(capsys, "docs").split())
    assert f"the document, one of: {', '.join(NAMES)}" in out
