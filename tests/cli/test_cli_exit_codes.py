"""Exit codes: the user's mistake (2, one line), the infrastructure (1, one line), a bug in
armtrack (1, traceback and one line saying so), Ctrl-C (130)."""

import pytest

from armtrack.cli import main
from armtrack.errors import InfrastructureError


def _raising(exc):
    def run(args):
        raise exc
    return run


@pytest.mark.parametrize("exc, code, last", [
    (ValueError("internal slip"), 1, "armtrack: this is a bug in armtrack"),
    (TypeError("bad call"), 1, "armtrack: this is a bug in armtrack"),
    (InfrastructureError("every Dask worker lost; 7 runs still to do"), 1,
     "armtrack: error: every Dask worker lost; 7 runs still to do"),
    (KeyboardInterrupt(), 130, "armtrack: interrupted"),
    (FileNotFoundError(2, "No such file or directory", "/nowhere/of/ours.bin"), 1, "armtrack: this is a bug"),
])
def test_what_is_not_the_users_mistake_is_not_reported_as_one(monkeypatch, capsys, exc, code, last):
    from armtrack.cli import robots

    monkeypatch.setattr(robots, "run", _raising(exc))
    assert main(["robots"]) == code
    err = capsys.readouterr().err
    assert err.splitlines()[-1].startswith(last)
    if last.startswith("armtrack: this is a bug"):
        assert "Traceback (most recent call last)" in err  # the bug keeps its traceback
    else:
        assert "Traceback" not in err


def test_an_os_error_about_a_path_the_user_gave_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    from armtrack.cli import robots

    given = tmp_path / "arm.urdf"
    monkeypatch.setattr(robots, "run", _raising(PermissionError(13, "Permission denied", str(given))))
    assert main(["robots", "--robot", str(given)]) == 2
    err = capsys.readouterr().err
    assert err == f"armtrack: error: Permission denied: {given}\n"


def test_an_argument_mistake_has_one_prefix(capsys):
    assert main(["plan", "--robot"]) == 2
    err = capsys.readouterr().err
    assert err == "armtrack: error: plan: argument --robot: expected one argument\n"


def _console(tmp_path, code: str):
    import os
    import subprocess
    import sys

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env, capture_output=True, text=True)


def test_the_program_ends_without_teardown_but_with_its_status_its_output_and_the_exit_handlers(tmp_path):
    # a handler registered while the command runs (a temporary folder's, numba's private cache's) still runs
    out = _console(tmp_path, "import atexit, pathlib, sys\nimport armtrack.cli as c\nreal = c.main\n"
                             "def main():\n    atexit.register(pathlib.Path('handler-ran').write_text, 'yes')\n"
                             "    print('x' * 200000)\n    return real(['docs', 'method'])\n"
                             "c.main = main\nsys.argv = ['armtrack']\nc.console()\nprint('never')\n")
    assert out.returncode == 0, out.stderr
    assert (tmp_path / "handler-ran").read_text() == "yes"
    from armtrack import docs

    assert out.stdout == "x" * 200000 + "\n" + docs.text("method")  # every byte, through a pipe
    mistake = _console(tmp_path, "import sys\nfrom armtrack.cli import console\n"
                                 "sys.argv = ['armtrack', 'robots', '--robot', 'ur55']\nconsole()\n")
    assert mistake.returncode == 2 and mistake.stderr.startswith("armtrack: error: --robot: unknown robot 'ur55'")


def test_python_m_armtrack_cli_and_the_installed_script_are_the_console():
    from pathlib import Path

    root = Path(__file__).resolve().parents[2]
    assert "armtrack.cli:console" in (root / "pyproject.toml").read_text()
    assert "console()" in (root / "src" / "armtrack" / "cli" / "__main__.py").read_text()
