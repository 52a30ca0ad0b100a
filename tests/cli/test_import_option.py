"""``--import MODULE``: a user's own controller from the command line.

The commands that run a user's module are started in a new interpreter (``python -P -m
armtrack.cli``, as the console script starts: the current folder is not on the path), so
that what the module registers does not leak into other tests.
"""

import csv
import os
import subprocess
import sys
import tomllib
from concurrent.futures import Future
from pathlib import Path

import pytest
import tomli_w

from armtrack.cli import build_parser, main
from armtrack.errors import InputError

ROOT = Path(__file__).resolve().parents[2]

#: A controller of the user's own, numpy only (the plain-Python engine: no compile time)
MODULE = '''
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from armtrack import control


@dataclass(frozen=True, eq=False)
class Mine(control.ControllerBase):
    name: ClassVar[str] = "mine"
    kp: float = 2000.0

    def step(self, t, dt, q, dq, qd, dqd, ddqd, Mh, Ch, Gh, state, tau_out, fhat_out):
        tau_out[:] = Mh @ ddqd + Gh - self.kp * (q - qd) - self.kd * (dq - dqd)
        self._clip(tau_out)
        fhat_out[:] = np.nan


control.register(Mine)
'''

Q1 = [0, 0.6, 0.2, -0.4, 0.3, 0.8, 0.0, -0.6, 0.2, 0.5, -0.2, 0]
Q2 = [0, -0.4, 0.5, 0.8, -0.2, -0.6, 0.3, 0.7, -0.3, 0.0, 0.4, 0]


def _scenario(tmp_path, controller="pd") -> Path:
    d = {"name": "short", "robot": "planar2", "duration_s": 0.2,
         "reference": {"method": "bspline5", "segment_s": 2.0, "waypoints": [list(p) for p in zip(Q1, Q2)]},
         "initial": {"q_offset": [0.05, -0.05]}, "gains": {"lam": 50.0, "kd": 200.0, "ks": 2.0, "phi": 0.01},
         "controller": {"name": controller}, "plant": {"payload_mass_kg": 2.0},
         "metrics": {"steady_state_window_s": [0.1, 0.2], "band_window_s": [0.05, 0.2]}}
    path = tmp_path / "sc.toml"
    path.write_text(tomli_w.dumps(d))
    return path


@pytest.fixture
def folder(tmp_path):
    """``tmp_path/mods/mymod.py`` registering controller ``mine``, and a short scenario."""
    (tmp_path / "mods").mkdir()
    (tmp_path / "mods" / "mymod.py").write_text(MODULE)
    _scenario(tmp_path)
    return tmp_path


def armtrack(cwd, *argv, pythonpath=None):
    env = dict(os.environ, MPLBACKEND="Agg")
    env["PYTHONPATH"] = os.pathsep.join([*([str(pythonpath)] if pythonpath else []), str(ROOT / "src")])
    return subprocess.run([sys.executable, "-P", "-m", "armtrack.cli", *map(str, argv)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def test_simulate_runs_the_controller_a_module_on_pythonpath_registers(folder):
    proc = armtrack(folder, "simulate", "sc.toml", "--import", "mymod", "--controller", "mine", "--out", "run",
                    pythonpath=folder / "mods")
    assert proc.returncode == 0, proc.stderr
    assert "short: mine on planar2" in proc.stdout
    # the resolved scenario names the controller, never the module
    written = (folder / "run" / "scenario.toml").read_text()
    assert tomllib.loads(written)["controller"]["name"] == "mine" and "mymod" not in written


def test_compare_finds_the_module_in_the_current_folder(folder):
    proc = armtrack(folder / "mods", "compare", "../sc.toml", "--import", "mymod", "--controllers", "mine,pd",
                    "--out", "../cmp")
    assert proc.returncode == 0, proc.stderr
    with open(folder / "cmp" / "comparison.csv", newline="") as fh:
        rows = list(csv.reader(fh))
    assert [r[0] for r in rows[1:]] == ["mine", "pd"], rows


def test_the_pool_workers_of_a_sweep_import_the_module(folder):
    sweep = {"base": "sc.toml", "controllers": ["mine"], "grid": {"gains.lam": [30.0, 50.0]}}
    (folder / "sweep.toml").write_text(tomli_w.dumps(sweep))
    proc = armtrack(folder, "sweep", "sweep.toml", "--import", "mymod", "--out", "out", "--workers", "1",
                    pythonpath=folder / "mods")
    assert proc.returncode == 0, proc.stderr
    from armtrack.studies import load_results

    runs = list(load_results(folder / "out"))
    assert [(r.controller, r.status) for r in runs] == [("mine", "ok")] * 2, runs
    # the study folder stores no module name: a resume gives --import again
    assert b"mymod" not in (folder / "out" / "runs.sqlite").read_bytes()


def test_the_dask_workers_of_a_sweep_import_the_module(folder):
    pytest.importorskip("distributed")
    sweep = {"base": "sc.toml", "controllers": ["mine"], "grid": {"gains.lam": [30.0, 50.0]}}
    (folder / "sweep.toml").write_text(tomli_w.dumps(sweep))
    # the module found in the current folder: the local cluster's workers import it by name
    (folder / "mymod.py").write_text(MODULE)
    proc = armtrack(folder, "sweep", "sweep.toml", "--import", "mymod", "--out", "out", "--dask-local", "1")
    assert proc.returncode == 0, proc.stderr
    from armtrack.studies import load_results

    assert [(r.controller, r.status) for r in load_results(folder / "out")] == [("mine", "ok")] * 2


def test_tune_searches_the_users_controller_and_stores_no_module_name(folder):
    pytest.importorskip("optuna")
    tune = {"name": "tiny", "base": "sc.toml", "controllers": ["mine"], "seed": 3, "draws": 2, "validation_draws": 2,
            "monte_carlo": {"seed": 7, "payload": {"low": 1.0, "high": 3.5, "apply": "absolute"}},
            "objective": {"metric": "band_rad", "aggregate": "mean"}, "budget": {"trials": 2, "batch_size": 2},
            "search": {"mine": {"controller.kp": {"low": 500.0, "high": 5000.0, "log": True}}}}
    (folder / "tune.toml").write_text(tomli_w.dumps(tune))
    proc = armtrack(folder, "tune", "tune.toml", "--import", "mymod", "--out", "out", "--workers", "1", "--no-figures",
                    pythonpath=folder / "mods")
    assert proc.returncode == 0, proc.stderr
    assert (folder / "out" / "best_mine.toml").is_file()
    # nothing in the tune folder names the module: it is imported from the command line only
    assert [p.name for p in (folder / "out").rglob("*") if p.is_file() and b"mymod" in p.read_bytes()] == []


def test_without_the_import_the_name_is_unknown_and_the_message_says_how(folder, capsys):
    assert main(["simulate", str(folder / "sc.toml"), "--controller", "mine", "--out", str(folder / "r")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    from armtrack import control

    # valid: every registered controller (the built-in ones, and any a test registered)
    assert err == [f"armtrack: error: --controller: unknown controller 'mine'; valid: {', '.join(control.names())} "
                   "(a controller of your own: --import the module that registers it)"]
    from armtrack.control.registry import BUILTIN_CONTROLLERS

    assert {entry[0] for entry in BUILTIN_CONTROLLERS} <= set(control.names())


@pytest.mark.parametrize("module, source, message", [
    ("nosuch_armtrack_mod", None, "--import nosuch_armtrack_mod: no module named 'nosuch_armtrack_mod' on Python's "
                                  "path or in the current folder"),
    ("mods/mymod.py", None, "--import mods/mymod.py: not a module name (a module name, not a file: --import mymod,"),
    ("bad-name", None, "--import bad-name: not a module name"),
    ("raises_mod", "raise RuntimeError('no drive found')\n",
     "--import raises_mod: importing it raised RuntimeError: no drive found"),
    ("syntax_mod", "def f(:\n", "--import syntax_mod: importing it raised SyntaxError: "),
    ("needs_mod", "import nosuch_dependency_xyz\n",
     "--import needs_mod: importing it failed: ModuleNotFoundError: No module named 'nosuch_dependency_xyz'"),
])
def test_a_module_that_cannot_be_imported_is_one_line_exit_2(folder, capsys, monkeypatch, module, source, message):
    monkeypatch.setattr(sys, "path", list(sys.path))  # main() adds the current folder: undone after
    monkeypatch.chdir(folder)
    if source is not None:
        (folder / f"{module}.py").write_text(source)
    code = main(["simulate", "sc.toml", "--import", module, "--controller", "pd", "--out", "r"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and err[0].startswith("armtrack: error: " + message), err
    assert not (folder / "r").exists()


@pytest.mark.parametrize("argv", [
    ["simulate", "sc.toml", "--out", "o"], ["compare", "sc.toml", "--out", "o"],
    ["sweep", "s.toml", "--out", "o"], ["tune", "t.toml", "--out", "o"]])
def test_each_running_command_takes_import_repeated(argv):
    assert build_parser().parse_args(argv + ["--import", "a", "--import", "b.c"]).imports == ["a", "b.c"]


def test_the_resume_line_gives_the_imports_again():
    from armtrack.cli._shared import resume_command

    args = build_parser().parse_args(["sweep", "s.toml", "--out", "o", "--import", "mymod", "--workers", "2"])
    assert resume_command(args, "sweep", "s.toml") == "armtrack sweep s.toml --out o --import mymod --workers 2"


# ----------------------------------------------------------------------------- Dask workers


class _Client:
    """What DaskTasks uses of a Dask client: submit(fn, *args, pure) -> a future."""

    def __init__(self):
        self.calls = []

    def submit(self, fn, *args, pure):
        self.calls.append((fn, args))
        f = Future()
        f.set_result(fn(*args))
        return f


def test_dask_tasks_carry_the_users_modules(monkeypatch):
    from armtrack import _user_modules
    from armtrack.studies import execute

    client = _Client()
    assert execute.DaskTasks(client).submit(max, 1, 2).result() == 2
    assert client.calls == [(max, (1, 2))]  # no user modules: the task as it was
    monkeypatch.setattr(_user_modules, "_IMPORTED", ["json"])
    assert execute.DaskTasks(client).submit(max, 1, 2).result() == 2
    assert client.calls[1] == (execute.with_user_modules, (("json",), max, 1, 2))


def test_a_worker_imports_the_modules_before_the_task_and_names_itself_if_it_cannot(tmp_path, monkeypatch):
    from armtrack.studies import execute

    (tmp_path / "late_mod_xyz.py").write_text("LOADED = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "late_mod_xyz", raising=False)
    assert execute.with_user_modules(("late_mod_xyz",), lambda: sys.modules["late_mod_xyz"].LOADED) is True
    with pytest.raises(InputError, match=r"^--import nosuch_xyz: no module named 'nosuch_xyz' on the Dask worker at "):
        execute.with_user_modules(("nosuch_xyz",), lambda: None)


def test_a_commands_modules_end_with_it_and_a_worker_remembers_none(folder, tmp_path, monkeypatch):
    """One process running many commands (a test suite, a notebook) never hands one
    command's modules to the next one's workers."""
    from armtrack import _user_modules
    from armtrack.studies import execute

    assert _user_modules.imported() == ()
    # a command that imports a module and then stops at a mistake
    assert main(["simulate", str(folder / "sc.toml"), "--import", "json", "--controller", "mine",
                 "--out", str(folder / "r")]) == 2
    assert _user_modules.imported() == ()
    (tmp_path / "worker_side_xyz.py").write_text("X = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert execute.with_user_modules(("worker_side_xyz",), lambda: 7) == 7  # a worker's import
    assert _user_modules.imported() == ()
    with _user_modules.session(["json"]):
        assert _user_modules.imported() == ("json",)
    assert _user_modules.imported() == ()
