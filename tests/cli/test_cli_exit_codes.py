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
