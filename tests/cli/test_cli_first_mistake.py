"""Every mistake before the heavy imports: each command, given a bad file or option, is
refused in one line (exit 2) before numba, scipy, Pinocchio or matplotlib is imported.

Each case runs the command line in a fresh interpreter, which prints, once ``main``
returned with the error, the top-level packages it had imported: so what was imported
when the error was found (nothing runs after it)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
HEAVY = ("numba", "scipy", "pinocchio", "matplotlib", "plotly", "optuna")

_PROBE = """
import json, sys
import armtrack.cli as c
rc = c.main(sys.argv[1:])
print(json.dumps({"rc": rc, "modules": sorted({m.split('.')[0] for m in sys.modules})}))
"""


def _first_mistake(tmp_path, argv):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", _PROBE, *map(str, argv)], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    d = json.loads(out.stdout.splitlines()[-1])
    return d["rc"], out.stderr, [m for m in HEAVY if m in d["modules"]]


def _files(tmp: Path) -> None:
    (tmp / "bad.toml").write_text('name = "x"\nrobot = "planar2"\nduraton_s = 1.0\n')
    lc = (EXAMPLES / "planar2_load_change.toml").read_text()
    (tmp / "dup.toml").write_text(lc.replace("time_s = 17.0", "time_s = 5.0").replace("value = 2.0", "value = 3.0"))
    (tmp / "late.toml").write_text(lc.replace("time_s = 17.0", "time_s = 30.0"))
    (tmp / "cell.csv").write_text("0,0\n1,abc\n")
    (tmp / "deg.csv").write_text("x,y,z,roll,pitch,yaw\n0.4,0,0.4,0,-90,0\n0.4,0.1,0.4,0,-90,0\n")
    (tmp / "degcol.csv").write_text("x,y,z,roll_deg,pitch_deg,yaw_deg\n0.4,0,0.4,0,-9,0\n0.4,0.1,0.4,0,-9,0\n")
    (tmp / "quat.csv").write_text("x,y,z,qx,qy,qz,qw\n0.4,0,0.4,0,0,0,2\n0.4,0.1,0.4,0,0,0,1\n")
    (tmp / "run").mkdir()
    (tmp / "foreign").mkdir()
    (tmp / "foreign" / "notes.txt").write_text("mine\n")


LC = str(EXAMPLES / "planar2_load_change.toml")
WP = str(EXAMPLES / "planar2_waypoints.csv")

CASES = [
    # simulate, compare: the scenario file and the options
    (["simulate", "bad.toml", "--out", "o"], "duraton_s: unknown key (did you mean 'duration_s'?)"),
    (["simulate", "dup.toml", "--out", "o"], "events[0] and events[1]: both set payload_mass_kg at t = 5 s"),
    (["simulate", "late.toml", "--out", "o"], "events[1].time_s: 30.0 is after the end of the run (22 s)"),
    (["simulate", "missing.toml", "--out", "o"], "missing.toml"),
    (["simulate", LC, "--controller", "afnc", "--out", "o"], "--controller: unknown controller 'afnc'"),
    (["simulate", LC, "--out", "foreign"], "--out: folder 'foreign' exists and does not hold armtrack output"),
    (["compare", LC, "--out", "foreign"], "--out: folder 'foreign' exists and does not hold armtrack output"),
    (["compare", "bad.toml", "--out", "o"], "duraton_s: unknown key"),
    (["compare", LC, "--controllers", "afnnc,rbff", "--out", "o"], "--controllers: unknown controller 'rbff'"),
    # plan: options, the robot's name or file, joint waypoint and pose files
    (["plan", "--robot", "planar2", "--waypoints", "nope.csv", "--out", "p.csv"], "--waypoints: file 'nope.csv' does not exist"),
    (["plan", "--robot", "planar22", "--waypoints", WP, "--out", "p.csv"], "--robot: unknown robot 'planar22'"),
    (["plan", "--robot", "arm/none.urdf", "--waypoints", WP, "--out", "p.csv"], "--robot: file 'arm/none.urdf' does not exist"),
    (["plan", "--robot", "planar2", "--waypoints", "cell.csv", "--out", "p.csv"], "row 2, column 2: must be a number, got 'abc'"),
    (["plan", "--robot", "planar2", "--waypoints", WP, "--method", "quintc", "--out", "p.csv"], "--method: unknown planner 'quintc'"),
    (["plan", "--robot", "planar2", "--waypoints", WP, "--dt", "-1", "--out", "p.csv"], "--dt: must be > 0"),
    (["plan", "--robot", "planar2", "--waypoints", WP, "--times", "0,x", "--out", "p.csv"], "--times: must be comma-separated"),
    (["plan", "--robot", "planar2", "--waypoints", WP, "--plot", "p.svg", "--out", "p.csv"], "--plot: must name a .png file"),
    (["plan", "--robot", "ur5", "--cartesian", "--waypoints", "deg.csv", "--out", "p.csv"], "pitch = -90: can only be degrees"),
    (["plan", "--robot", "ur5", "--cartesian-line", "--waypoints", "degcol.csv", "--out", "p.csv"], "'pitch_deg' holds degrees"),
    (["plan", "--robot", "ur5", "--cartesian", "--waypoints", "quat.csv", "--out", "p.csv"], "must have norm 1"),
    (["plan", "--robot", "ur5", "--cartesian-line", "--waypoints", "deg.csv", "--degrees", "--max-step", "0", "--out", "p.csv"],
     "--max-step: must be > 0"),
    # robots, rectangle, animate, reproduce, docs, bench
    (["robots", "--robot", "ur55"], "--robot: unknown robot 'ur55' (did you mean 'ur5'?)"),
    (["rectangle", "--spacing-cm", "-1", "--out", "r"], "--spacing-cm: must be > 0, got -1.0"),
    (["rectangle", "--robot", "ur55", "--out", "r"], "--robot: unknown robot 'ur55'"),
    (["animate", "nope", "--out", "a.html"], "source: 'nope' does not exist"),
    (["animate", "run", "--out", "a.html"], "is not a folder written by armtrack simulate"),
    (["animate", "run", "--out", "a.png"], "--out: must name an .html file"),
    (["reproduce", "--workers", "0"], "--workers: must be an integer >= 1"),
    (["docs", "method", "§99"], "method has no section '§99'"),
    (["bench", "--quik"], "unrecognized arguments: --quik"),
]


@pytest.mark.parametrize("argv, message", CASES, ids=[" ".join(a[:3]) for a, _ in CASES])
def test_a_mistake_is_one_line_before_any_heavy_import(tmp_path, argv, message):
    _files(tmp_path)
    rc, err, heavy = _first_mistake(tmp_path, argv)
    assert rc == 2, err
    assert err.count("\n") == 1 and err.startswith("armtrack: error: ") and message in err, err
    assert heavy == [], f"imported {heavy} before refusing: {err}"


def test_the_probe_sees_a_heavy_import_when_there_is_one(tmp_path):
    # a mistake that needs the robot's model (6 joints, a file of 2): found after Pinocchio, in one line
    rc, err, heavy = _first_mistake(tmp_path, ["plan", "--robot", "ur5", "--waypoints", WP, "--out", "p.csv"])
    assert rc == 2 and "header naming the 6 columns" in err
    assert "pinocchio" in heavy and "scipy" not in heavy and "matplotlib" not in heavy


@pytest.mark.parametrize("command, example", [("sweep", "sweep_gains.toml"), ("tune", "tune_friction_step.toml")])
@pytest.mark.parametrize("mistake, message", [
    ("\nbogus_key = 1\n", "bogus_key: unknown key"),
    ("\nname = 3\n", "name: must be a string, got 3"),
])
def test_a_sweep_or_tune_file_mistake_before_any_heavy_import(tmp_path, command, example, mistake, message):
    import re

    text = (EXAMPLES / example).read_text()
    if "name = " in mistake:
        text = re.sub(r"^name = .*$", "", text, count=1, flags=re.M)
    (tmp_path / example).write_text(mistake.lstrip("\n") + text)  # top level: before the first table
    rc, err, heavy = _first_mistake(tmp_path, [command, example, "--out", "o"])
    assert rc == 2 and err.count("\n") == 1 and message in err, err
    assert heavy == [], f"imported {heavy} before refusing: {err}"


@pytest.mark.parametrize("command, example", [("sweep", "sweep_gains.toml"), ("tune", "tune_friction_step.toml")])
def test_a_missing_base_scenario_is_named_before_any_heavy_import(tmp_path, command, example):
    import re

    text = re.sub(r'^base = ".*"$', 'base = "no_such_scenario.toml"', (EXAMPLES / example).read_text(), flags=re.M)
    (tmp_path / example).write_text(text)
    rc, err, heavy = _first_mistake(tmp_path, [command, example, "--out", "o"])
    assert rc == 2 and "base: scenario file" in err and "no_such_scenario.toml" in err, err
    assert heavy == [], heavy


@pytest.mark.parametrize("command, example", [("sweep", "sweep_gains.toml"), ("tune", "tune_friction_step.toml")])
def test_the_full_parse_says_the_same_as_the_first_check(tmp_path, command, example):
    from armtrack.studies import Sweep, SweepError, TuneError, TuneSpec

    (tmp_path / example).write_text("bogus_key = 1\n" + (EXAMPLES / example).read_text())
    parse, error = (Sweep.from_toml, SweepError) if command == "sweep" else (TuneSpec.from_toml, TuneError)
    with pytest.raises(error) as full:
        parse(tmp_path / example)
    rc, err, _ = _first_mistake(tmp_path, [command, example, "--out", "o"])
    assert str(full.value) in err


def test_the_light_robot_names_are_the_robot_packages():
    from armtrack import _robot_names, robots
    from armtrack.robots.builtin import BUILTINS
    from armtrack.robots.urdf import PACKAGE_PREFIX

    assert _robot_names.names() == robots.names()
    assert set(_robot_names.BUILTIN) == set(BUILTINS) and set(_robot_names.SHIPPED_URDF) == set(robots.SHIPPED_URDF)
    assert _robot_names.PACKAGE_PREFIX == PACKAGE_PREFIX
