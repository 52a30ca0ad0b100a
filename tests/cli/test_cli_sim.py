"""``armtrack simulate`` and ``armtrack compare``, run in-process through ``main``."""

import csv
import json
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from armtrack.cli import main

Q1 = [0, 0.6, 0.2, -0.4, 0.3, 0.8, 0.0, -0.6, 0.2, 0.5, -0.2, 0]
Q2 = [0, -0.4, 0.5, 0.8, -0.2, -0.6, 0.3, 0.7, -0.3, 0.0, 0.4, 0]
ALL = ["afnnc", "rbf", "ntsm", "smc", "ctc", "pd"]
PER_JOINT = ["q{i}", "dq{i}", "q{i}_ref", "dq{i}_ref", "e{i}", "tau{i}", "f{i}", "fhat{i}"]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def scenario(duration_s=0.2, events=None, controller=None, **top) -> dict:
    d = {
        "name": "cli short",
        "robot": "planar2",
        "duration_s": duration_s,
        "reference": {"method": "bspline5", "segment_s": 2.0, "waypoints": [list(p) for p in zip(Q1, Q2)]},
        "initial": {"q_offset": [0.05, -0.05]},
        "gains": {"lam": 50.0, "kd": 200.0, "ks": 2.0, "phi": 0.01},
        "controller": controller or {"name": "afnnc", "gamma_w": 1e5, "gamma_c": 50.0, "gamma_kappa": 50.0},
        "plant": {"payload_mass_kg": 2.0},
        "events": [{"time_s": 0.1, "kind": "payload_mass_kg", "value": 3.0}] if events is None else events,
    }
    d.update(top)
    return d


def write(tmp_path, data, name="sc.toml") -> Path:
    p = tmp_path / name
    p.write_text(tomli_w.dumps(data))
    return p


def header(n=2):
    return ["t"] + [c.format(i=i) for i in range(1, n + 1) for c in PER_JOINT]


def read_csv(path):
    with open(path, newline="") as fh:
        rows = list(csv.reader(fh))
    return rows[0], rows[1:]


PROGRESS_LINE = re.compile(r"^[\w.-]+: \d+%")


def messages(err: str) -> list[str]:
    """stderr without the progress bar (shown when a run, e.g. a cold numba compile, takes > 1 s)
    and without the one-time compile notice."""
    from armtrack.sim._kernels import COMPILING_MESSAGE

    # On a terminal the bar redraws itself with "\r…"; on a pipe (here) it writes lines
    # "pd: 40%, ETA 0:01". Drop both, keep message lines.
    return [line for line in re.sub(r"\r[^\r\n]*", "", err).split("\n")
            if line.strip() and line.strip() != COMPILING_MESSAGE and not PROGRESS_LINE.match(line)]


def one_error_line(err: str) -> str:
    lines = messages(err)
    assert len(lines) == 1, err
    assert lines[0].startswith("armtrack: error: "), err
    assert "Traceback" not in err
    return lines[0]


# ------------------------------------------------------------------------ simulate
def test_simulate_writes_resolved_scenario_timeseries_metrics_and_plot(tmp_path, capsys):
    src = write(tmp_path, scenario())
    out = tmp_path / "run"
    code, text, err = run(capsys, "simulate", src, "--out", out)
    assert code == 0, err
    # 0.2 s of which the first ~0.1 s saturate joint 1 (s(0) = Λ·0.05): an honest warning
    assert messages(err) == [
        line for line in messages(err) if line.startswith("armtrack: warning: afnnc: limits exceeded: joint 1 torque saturated")
    ] and len(messages(err)) == 1, err
    assert sorted(p.name for p in out.iterdir()) == [
        ".armtrack-output", "metrics.json", "scenario.toml", "timeseries.csv", "tracking.png"]

    # scenario.toml: fully resolved
    resolved = tomllib.loads((out / "scenario.toml").read_text())
    assert resolved["controller"]["name"] == "afnnc"
    assert resolved["controller"]["gamma_w"] == 1e5
    assert "kappa_init" in resolved["controller"] and "n2" in resolved["controller"]
    assert resolved["plant"]["coulomb_nm"] == [4.0, 2.5]
    assert resolved["plant"]["viscous_nms"] == [2.0, 1.2]
    assert resolved["plant"]["stribeck_velocity"] == 0.02
    assert resolved["plant"]["friction_coefficient"] == 1.0
    assert resolved["initial"]["q"] == [0.05, -0.05]
    assert resolved["control_dt_s"] == 0.001 and resolved["substeps"] == 1

    # timeseries.csv: t, then per joint q, dq, q_ref, dq_ref, e, tau, f, fhat
    cols, rows = read_csv(out / "timeseries.csv")
    assert cols == header(2)
    assert len(rows) == 201  # 0 … 0.2 s at 1 kHz
    data = np.array([[float(x) for x in r] for r in rows])  # afnnc: fhat filled everywhere
    np.testing.assert_allclose(data[:, 0], np.arange(201) * 1e-3, atol=1e-12)
    c = {name: k for k, name in enumerate(cols)}
    np.testing.assert_allclose(data[0, [c["q1"], c["q2"]]], [0.05, -0.05], atol=1e-15)
    np.testing.assert_allclose(data[:, c["e1"]], data[:, c["q1"]] - data[:, c["q1_ref"]], atol=1e-12)
    np.testing.assert_allclose(data[:, c["e2"]], data[:, c["q2"]] - data[:, c["q2_ref"]], atol=1e-12)
    assert np.all(np.isfinite(data))

    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "limits_exceeded" and metrics["controller"] == "afnnc"
    assert "joint 1 torque saturated" in metrics["message"]
    assert len(metrics["max_abs_error_rad"]) == 2
    # max |e| after the settling time (half of this 0.2 s run), the start offset apart
    settled = data[:, 0] >= 0.1 - 1e-12
    assert metrics["windows_s"]["settled"] == [0.1, None]
    assert metrics["max_abs_error_rad"][0] == pytest.approx(np.abs(data[settled, c["e1"]]).max(), rel=1e-15)
    assert metrics["max_abs_error_whole_run_rad"][0] == pytest.approx(np.abs(data[:, c["e1"]]).max(), rel=1e-15)
    assert metrics["initial_abs_error_rad"] == pytest.approx([0.05, 0.05], abs=1e-15)
    assert metrics["max_abs_error_rad"][0] < 0.5 * metrics["initial_abs_error_rad"][0]
    assert "0.1" in metrics["jump_error_rad"]
    assert (out / "tracking.png").read_bytes()[:8] == PNG_MAGIC

    # a summary on stdout
    assert "afnnc" in text and "planar2" in text and "max |e|" in text
    assert "0.2 s of 0.2 s logged" in text and "status                 limits_exceeded" in text


def test_simulate_ctc_leaves_fhat_empty(tmp_path, capsys):
    src = write(tmp_path, scenario(controller={"name": "ctc"}))
    out = tmp_path / "run"
    code, _, err = run(capsys, "simulate", src, "--out", out)
    assert code == 0, err
    cols, rows = read_csv(out / "timeseries.csv")
    assert cols == header(2)
    fh = [cols.index("fhat1"), cols.index("fhat2")]
    others = [k for k in range(len(cols)) if k not in fh]
    assert all(r[k] == "" for r in rows for k in fh)
    assert all(r[k] != "" for r in rows for k in others)
    assert tomllib.loads((out / "scenario.toml").read_text())["controller"]["name"] == "ctc"


def test_simulate_is_deterministic_and_its_resolved_scenario_reruns_bit_for_bit(tmp_path, capsys):
    src = write(tmp_path, scenario())
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    for out in (a, b):
        code, _, err = run(capsys, "simulate", src, "--out", out)
        assert code == 0, err
    code, _, err = run(capsys, "simulate", a / "scenario.toml", "--out", c)
    assert code == 0, err
    for name in ("timeseries.csv", "metrics.json", "scenario.toml"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
        assert (a / name).read_bytes() == (c / name).read_bytes(), name


def test_simulate_diverging_run_keeps_partial_result_and_exits_1(tmp_path, capsys):
    d = diverging()
    out = tmp_path / "run"
    code, text, err = run(capsys, "simulate", write(tmp_path, d), "--out", out)
    assert code == 1
    line = one_error_line(err)
    assert "t = " in line and "joint 1" in line
    assert "stopped early" in text
    cols, rows = read_csv(out / "timeseries.csv")
    assert cols == header(2)
    assert 1 < len(rows) < 1001
    # the log holds every sample before the one that left the limits
    t_err = float(re.search(r"t = ([0-9.eE+-]+) s", line).group(1))
    t_last = float(rows[-1][0])
    assert t_last < t_err <= t_last + 1e-3 + 1e-9
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "diverged" and "joint 1" in metrics["message"]
    assert (out / "tracking.png").read_bytes()[:8] == PNG_MAGIC
    assert tomllib.loads((out / "scenario.toml").read_text())["controller"]["name"] == "pd"


def diverging(duration_s=1.0):
    """PD with tiny gains, no saturation, started near the limit at its largest speed (a
    faster start is refused): leaves the joint limits fast."""
    d = scenario(duration_s=duration_s, events=[], controller={"name": "pd", "kp": 1e-3})
    d["gains"]["kd"] = 1e-3
    d["plant"]["saturate"] = False
    d["initial"] = {"q": [3.1, 0.0], "dq": [3.0, 0.0]}
    return d


@pytest.fixture
def progress_shown_at_once(monkeypatch):
    """Show the progress bar from the first step (normally only after ~1 s of run)."""
    from armtrack.cli import _shared, compare, simulate

    class Immediate(_shared.Progress):
        def __init__(self, label, *, delay_s=0.0):
            super().__init__(label, delay_s=0.0)

    monkeypatch.setattr(simulate, "Progress", Immediate)
    monkeypatch.setattr(compare, "Progress", Immediate)


def test_simulate_diverging_error_gets_its_own_line_after_a_progress_bar(tmp_path, capsys, progress_shown_at_once):
    code, _, err = run(capsys, "simulate", write(tmp_path, diverging()), "--out", tmp_path / "run")
    assert code == 1
    assert "%" in err  # the bar was drawn
    assert err.endswith("\n")
    lines = err.split("\n")[:-1]
    assert [ln for ln in lines if "armtrack" in ln] == [lines[-1]]
    assert lines[-1].startswith("armtrack: error: pd: simulation diverged at t = ")
    assert "joint 1" in lines[-1]


def test_a_diverged_simulate_never_replaces_a_complete_earlier_run(tmp_path, capsys):
    """A diverging re-run into a folder holding a good run replaced it with its partial run."""
    good = scenario(duration_s=0.2)
    out = tmp_path / "run"
    assert run(capsys, "simulate", write(tmp_path, good), "--out", out)[0] == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    code, text, err = run(capsys, "simulate", write(tmp_path, diverging()), "--out", out)
    assert code == 1
    kept = tmp_path / "run.diverged"
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert json.loads((kept / "metrics.json").read_text())["status"] == "diverged"
    line = [ln for ln in err.splitlines() if ln.startswith("armtrack: error: ")]
    assert len(line) == 1 and f"partial run kept in {kept}" in line[0] and f"the complete run in {out} is kept" in line[0]
    # a diverged run replaces a diverged one (nothing complete is lost), in place
    assert run(capsys, "simulate", write(tmp_path, diverging()), "--out", kept)[0] == 1
    assert not (tmp_path / "run.diverged.diverged").exists()


def test_compare_with_a_diverging_controller_keeps_going_and_exits_1(tmp_path, capsys, progress_shown_at_once):
    d = diverging(duration_s=0.3)
    out = tmp_path / "cmp"
    code, text, err = run(capsys, "compare", write(tmp_path, d), "--controllers", "pd,ntsm", "--out", out)
    assert code == 1
    assert err.endswith("\n")
    lines = err.split("\n")[:-1]
    # stderr is not a terminal here: one progress line per run, no frames
    assert "\r" not in err
    assert [ln.split(":")[0] for ln in lines[:2]] == ["pd", "ntsm"]
    assert all("%" in ln for ln in lines[:2]), err
    # then one line per diverged run (both diverge: the plant starts near a limit at full speed)
    assert len(lines) == 4
    assert [ln.split(":")[2].strip() for ln in lines[2:]] == ["pd", "ntsm"]
    for ln in lines[2:]:
        assert ln.startswith("armtrack: error: ") and "simulation diverged at t = " in ln and "partial run kept in" in ln
    cols, rows = read_csv(out / "comparison.csv")
    assert [r[:2] for r in rows][0] == ["pd", "diverged"]
    assert "diverged" in text
    payload = json.loads((out / "comparison.json").read_text())
    assert payload["runs"][0]["status"] == "diverged" and "joint" in payload["runs"][0]["message"]


def _mut(path, value=None, delete=False):
    def f(d):
        node = d
        for k in path[:-1]:
            node = node[k]
        if delete:
            del node[path[-1]]
        else:
            node[path[-1]] = value
    return f


CLI_BAD = [
    ("unknown-top", _mut(["duraton_s"], 1.0), ["duraton_s", "duration_s"]),
    ("unknown-controller", _mut(["controller", "gama_w"], 1.0), ["controller.gama_w", "gamma_w"]),
    ("unknown-plant", _mut(["plant", "colomb_nm"], [1.0, 1.0]), ["plant.colomb_nm", "coulomb_nm"]),
    ("wrong-type", _mut(["duration_s"], "long"), ["duration_s", "'long'"]),
    ("gamma_w", _mut(["controller", "gamma_w"], -1), ["controller.gamma_w: must be > 0, got -1"]),
    ("kappa_init", _mut(["controller", "kappa_init"], 0), ["controller.kappa_init", "> 0"]),
    ("control_dt", _mut(["control_dt_s"], 0), ["control_dt_s", "> 0", "0"]),
    ("substeps", _mut(["substeps"], 0), ["substeps", "0"]),
    ("kd", _mut(["gains", "kd"], -5.0), ["gains.kd", "-5"]),
    ("not-covered", _mut(["duration_s"], 23.0), ["duration_s", "23", "22"]),
    ("event-late", _mut(["events", 0, "time_s"], 0.5), ["events[0].time_s", "0.5"]),
    ("event-negative", _mut(["events", 0, "time_s"], -0.1), ["events[0].time_s", "-0.1"]),
    ("initial-length", _mut(["initial", "q_offset"], [0.1]), ["initial.q_offset", "2", "1"]),
    ("controller-name", _mut(["controller", "name"], "fnn"), ["controller.name", "'fnn'", "afnnc", "pd", "ctc"]),
    ("robot-name", _mut(["robot"], "scara"), ["robot", "'scara'", "planar2", "ur5"]),
    ("waypoint-limit", _mut(["reference", "waypoints", 2], [0.2, 3.3]), ["reference.waypoints", "3.3"]),
    ("missing-reference", _mut(["reference"], delete=True), ["reference", "missing"]),
]


@pytest.mark.parametrize("mutate, expected", [b[1:] for b in CLI_BAD], ids=[b[0] for b in CLI_BAD])
def test_simulate_bad_scenario_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, mutate, expected):
    d = scenario()
    mutate(d)
    out = tmp_path / "out"
    code, text, err = run(capsys, "simulate", write(tmp_path, d), "--out", out)
    assert code == 2
    line = one_error_line(err)
    for part in expected:
        assert part in line, (part, line)
    assert not out.exists()
    assert text == ""


def test_simulate_missing_file(tmp_path, capsys):
    out = tmp_path / "out"
    code, _, err = run(capsys, "simulate", tmp_path / "missing.toml", "--out", out)
    assert code == 2
    assert "missing.toml" in one_error_line(err)
    assert not out.exists()


def test_simulate_invalid_toml(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text('robot = "planar2"\n[reference\nmethod = "bspline5"\n')
    out = tmp_path / "out"
    code, _, err = run(capsys, "simulate", bad, "--out", out)
    assert code == 2
    line = one_error_line(err)
    assert "bad.toml" in line and "TOML" in line
    assert not out.exists()


def test_simulate_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "taken"
    f.write_text("x")
    code, _, err = run(capsys, "simulate", write(tmp_path, scenario()), "--out", f)
    assert code == 2
    assert "--out" in one_error_line(err)
    assert f.read_text() == "x"


def test_simulate_example_file_loads_through_cli_parser(tmp_path, capsys):
    # the shipped example, cut short by editing a copy of it
    root = Path(__file__).resolve().parents[2]
    d = tomllib.loads((root / "examples" / "planar2_load_change.toml").read_text())
    d["duration_s"] = 0.1
    d["events"] = []
    d.pop("metrics")  # its windows ([13, 17] s) lie after the shortened run's end
    out = tmp_path / "run"
    code, _, err = run(capsys, "simulate", write(tmp_path, d), "--out", out)
    assert code == 0, err
    _, rows = read_csv(out / "timeseries.csv")
    assert len(rows) == 101


# ------------------------------------------------------------------------ compare
COMPARE_COLUMNS = (
    ["controller", "status"]
    + [f"{name}.j{j}" for name in ("initial_abs_error_rad", "max_abs_error_rad", "max_abs_error_whole_run_rad",
                                   "rms_error_rad", "band_rad", "steady_state_error_rad", "jump_error_rad@0.3s",
                                   "convergence_time_s") for j in (1, 2)]
    + ["control_effort_n2m2s", "chattering_nm_per_s.j1", "chattering_nm_per_s.j2", "saturated_fraction"]
    + [f"{name}.j{j}" for name in ("approximation_error_max_nm", "approximation_response_time_s@0.3s") for j in (1, 2)]
)


def test_compare_six_controllers_on_a_short_load_change(tmp_path, capsys):
    d = scenario(duration_s=0.6, events=[{"time_s": 0.3, "kind": "payload_mass_kg", "value": 3.0}])
    d["metrics"] = {"band_window_s": [0.1, 0.6], "steady_state_window_s": [0.2, 0.3]}
    out = tmp_path / "cmp"
    code, text, err = run(capsys, "compare", write(tmp_path, d), "--controllers", ",".join(ALL), "--out", out)
    assert code == 0, err
    assert sorted(p.name for p in out.iterdir()) == [".armtrack-output", "comparison.csv", "comparison.json", "comparison.png"]

    cols, rows = read_csv(out / "comparison.csv")
    assert cols == COMPARE_COLUMNS
    assert [r[0] for r in rows] == ALL
    assert all(r[1] in ("ok", "limits_exceeded") for r in rows)
    # every limits_exceeded run (the saturated start is long in a 0.6 s run) gets its warning
    warned = {r[0] for r in rows if r[1] == "limits_exceeded"}
    assert warned and {w.split(":")[2].strip() for w in messages(err) if "warning" in w} == warned
    c = {name: k for k, name in enumerate(cols)}
    for r in rows:
        for key in ("max_abs_error_rad.j1", "max_abs_error_rad.j2", "band_rad.j1", "jump_error_rad@0.3s.j1",
                    "steady_state_error_rad.j2", "control_effort_n2m2s"):
            assert r[c[key]] != "" and np.isfinite(float(r[c[key]])), (r[0], key)
        assert float(r[c["band_rad.j1"]]) >= 0
        # a controller without an estimate has empty approximation columns
        assert (r[c["approximation_error_max_nm.j1"]] == "") == (r[0] not in ("afnnc", "rbf"))

    payload = json.loads((out / "comparison.json").read_text())
    assert [m["controller"] for m in payload["runs"]] == ALL
    assert payload["scenario"]["duration_s"] == 0.6
    assert payload["scenario"]["events"] == [{"time_s": 0.3, "kind": "payload_mass_kg", "value": 3.0}]
    for m, r in zip(payload["runs"], rows):
        assert float(r[c["max_abs_error_rad.j1"]]) == m["max_abs_error_rad"][0]
        assert m["max_abs_error_whole_run_rad"][0] >= float(r[c["band_rad.j1"]])
        assert float(r[c["jump_error_rad@0.3s.j2"]]) == m["jump_error_rad"]["0.3"][1]
    # learning controllers report their approximation error, the others do not
    by = {m["controller"]: m for m in payload["runs"]}
    assert "approximation_error_max_nm" in by["afnnc"] and "approximation_error_max_nm" in by["rbf"]
    assert "approximation_error_max_nm" not in by["ctc"] and "approximation_error_max_nm" not in by["pd"]
    assert (out / "comparison.png").read_bytes()[:8] == PNG_MAGIC
    for name in ALL:
        assert name in text


def test_compare_uses_shared_gains_for_every_controller(tmp_path, capsys):
    # the same controller run by simulate and by compare gives the same numbers
    d = scenario(duration_s=0.2, controller={"name": "smc"})
    d["gains"] = {"lam": 40.0, "kd": 150.0, "ks": 3.0, "phi": 0.02}
    src = write(tmp_path, d)
    code, _, err = run(capsys, "simulate", src, "--out", tmp_path / "sim")
    assert code == 0, err
    code, _, err = run(capsys, "compare", src, "--controllers", "smc,pd", "--out", tmp_path / "cmp")
    assert code == 0, err
    sim = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    cmp = json.loads((tmp_path / "cmp" / "comparison.json").read_text())
    assert cmp["runs"][0]["max_abs_error_rad"] == sim["max_abs_error_rad"]
    assert cmp["scenario"]["gains"]["lam"] == 40.0 and cmp["scenario"]["gains"]["kd"] == 150.0


@pytest.mark.parametrize("controllers", ["afnnc,fuzzy", "afnnc,afnnc", ","])
def test_compare_bad_controller_list_exits_2_and_writes_nothing(tmp_path, capsys, controllers):
    out = tmp_path / "cmp"
    code, text, err = run(capsys, "compare", write(tmp_path, scenario()), "--controllers", controllers, "--out", out)
    assert code == 2
    line = one_error_line(err)
    assert "--controllers" in line
    if "fuzzy" in controllers:
        assert "'fuzzy'" in line
        for name in ALL:
            assert name in line
    assert not out.exists()
    assert text == ""


def test_compare_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys):
    d = scenario()
    d["controller"]["gamma_w"] = -1
    out = tmp_path / "cmp"
    code, _, err = run(capsys, "compare", write(tmp_path, d), "--out", out)
    assert code == 2
    assert "controller.gamma_w: must be > 0, got -1" in one_error_line(err)
    assert not out.exists()


def test_simulate_full_load_change_example_once(tmp_path, capsys):
    """The one full-length run of this file: the shipped docs/method.md §7 load-change example."""
    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "lc"
    code, text, err = run(capsys, "simulate", root / "examples" / "planar2_load_change.toml", "--out", out)
    assert code == 0, err
    _, rows = read_csv(out / "timeseries.csv")
    assert len(rows) == 22001 and float(rows[-1][0]) == pytest.approx(22.0)
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["status"] == "ok" and metrics["message"] == ""
    assert sorted(metrics["jump_error_rad"]) == ["17", "5"]
    assert metrics["windows_s"]["steady_state"] == [13.0, 17.0]
    # tracking well inside the initial offset of 0.05 rad once converged
    assert max(metrics["steady_state_error_rad"]) < 0.01
    resolved = tomllib.loads((out / "scenario.toml").read_text())
    assert resolved["events"] == [
        {"time_s": 5.0, "kind": "payload_mass_kg", "value": 3.0},
        {"time_s": 17.0, "kind": "payload_mass_kg", "value": 2.0},
    ]
    assert resolved["plant"]["payload_mass_kg"] == 2.0 and resolved["duration_s"] == 22.0
    assert "jump error at     5 s" in text and "jump error at    17 s" in text


@pytest.mark.parametrize("repeat", ["0", "-2"])
def test_bench_bad_repeat_exits_2_without_a_traceback(capsys, repeat):
    # --repeat 0 used to end in an UnboundLocalError traceback after the warm-up runs
    code, text, err = run(capsys, "bench", "--repeat", repeat)
    assert code == 2
    line = one_error_line(err)
    assert "--repeat" in line and repeat in line
    assert text == ""
