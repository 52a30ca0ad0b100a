"""Scenario mistakes that used to be accepted or named an intermediate: two events
on one quantity at one time, metric windows after the run's end, "did you mean" for every
enumerated name, messages that name the user's input, an initial velocity beyond the
limit, a log_every that leaves a metric window empty, and numbers that are not finite."""

import math
import re

import numpy as np
import pytest

from armtrack import control, robots
from armtrack.errors import InputError
from armtrack.planning import plan, plan_within_velocity
from armtrack.scenario import ScenarioError, parse_scenario, resolve
from armtrack.sim import Event, PlantSpec, SimOptions, simulate

from test_scenario import short_dict


def refused(d, cls=ScenarioError) -> str:
    with pytest.raises(cls) as info:
        resolve(parse_scenario(d))
    return str(info.value)


# ------------------------------------------------------------------ two events, one quantity
def test_two_events_on_one_quantity_at_one_time_are_refused_naming_both():
    d = short_dict(events=[
        {"time_s": 0.05, "kind": "payload_mass_kg", "value": 3.0},
        {"time_s": 0.1, "kind": "coulomb_scale", "value": 0.5},
        {"time_s": 0.1, "kind": "payload_mass_kg", "value": 4.0},
        {"time_s": 0.1, "kind": "payload_mass_kg", "value": 1.0},
    ])
    msg = refused(d)
    assert msg.startswith("events[2] and events[3]: both set payload_mass_kg at t = 0.1 s, to 4.0 and 1.0")
    assert "drop one or give them different times" in msg


def test_two_events_within_one_control_period_clash_too_and_other_kinds_do_not():
    # control_dt_s = 1 ms: both take effect at the first control instant at or after them, 0.101 s
    d = short_dict(events=[{"time_s": 0.1002, "kind": "payload_mass_kg", "value": 3.0},
                           {"time_s": 0.1004, "kind": "payload_mass_kg", "value": 4.0}])
    assert ("events[0] and events[1]: both set payload_mass_kg at the same control instant t = 0.101 s "
            "(at 0.1002 s and 0.1004 s)") in refused(d)
    d["events"][1]["time_s"] = 0.1014  # next control period: fine
    resolve(parse_scenario(d))
    d["events"][1].update(time_s=0.1002, kind="coulomb_scale")  # same time, another quantity: fine
    resolve(parse_scenario(d))


def test_simulate_refuses_them_too():
    robot = robots.load("planar2")
    ref = plan([0.0, 1.0], [[0.0, 0.0], [0.1, 0.1]], "quintic")
    with pytest.raises(InputError, match=r"events\[0\] and events\[1\]: both set friction_coefficient"):
        simulate(robot, ref, control.make("pd", 2), plant=PlantSpec(2),
                 events=[Event(0.1, "friction_coefficient", 0.5), Event(0.1, "friction_coefficient", 2.0)],
                 options=SimOptions(duration_s=0.2))


# ------------------------------------------------------------------ windows after the end
@pytest.mark.parametrize("key, value, message", [
    ("steady_state_window_s", [5.0, 6.0], "metrics.steady_state_window_s: starts at 5 s, at or after the end of the run (duration_s = 0.2 s)"),
    ("band_window_s", [0.2, 1.0], "metrics.band_window_s: starts at 0.2 s, at or after the end of the run"),
    ("settling_time_s", 0.3, "metrics.settling_time_s: 0.3 s is at or after the end of the run"),
])
def test_a_scenario_metric_window_after_the_end_is_refused(key, value, message):
    d = short_dict(events=[])
    d["metrics"] = {key: value}
    assert message in refused(d)


# ------------------------------------------------------------------ did you mean
@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["controller"].update(name="afnc"), "controller.name: unknown controller 'afnc' (did you mean 'afnnc'?); valid: "),
    (lambda d: d.update(controller_params={"smcc": {}}), "controller_params.smcc: unknown controller 'smcc' (did you mean 'smc'?)"),
    (lambda d: d["reference"].update(method="bsplin5"), "reference.method: unknown planner 'bsplin5' (did you mean 'bspline5'?); valid: cubic, quintic, bspline5"),
    (lambda d: d.update(robot="puma56"), "robot: unknown robot 'puma56' (did you mean 'puma560'?)"),
    (lambda d: d.update(engine="compild"), "engine: unknown engine 'compild' (did you mean 'compiled'?)"),
    (lambda d: d["events"][0].update(kind="payload_mass"), "events[0].kind: unknown event kind 'payload_mass' (did you mean 'payload_mass_kg'?)"),
    (lambda d: d.update(duration=1.0), "duration: unknown key (did you mean 'duration_s'?)"),
    (lambda d: d["controller"].update(gama_w=1.0), "controller.gama_w: unknown key for controller 'afnnc' (did you mean 'gamma_w'?)"),
])
def test_every_enumerated_name_in_a_scenario_gets_a_did_you_mean(mutate, message):
    d = short_dict()
    mutate(d)
    assert message in refused(d)


# ------------------------------------------------------------------ the user's input, not an intermediate
@pytest.mark.parametrize("vmax", [1e-300, 1e-200])
def test_a_tiny_speed_cap_names_max_velocity_and_its_value(vmax):
    Q = [[0.0, 0.0], [1.0, 0.5], [0.0, 1.0]]
    for call in (lambda: plan(None, Q, "bspline5", max_velocity=vmax), lambda: plan_within_velocity(Q, vmax)):
        with pytest.raises(InputError) as info:
            call()
        msg = str(info.value)
        assert msg.startswith(f"max_velocity[0] (joint 1): must be large enough"), msg
        assert repr(vmax) in msg and "times[" not in msg and "nan" not in msg
    # a small but workable cap still plans
    assert np.isfinite(plan(None, Q, "cubic", max_velocity=1e-6).tf)


# ------------------------------------------------------------------ initial velocity beyond the limit
@pytest.mark.parametrize("dq, j", [([1e6, 0.0], 0), ([0.0, -1e6], 1)])
@pytest.mark.parametrize("allow", [False, True])  # like initial.q: allow_limit_violation is for the reference
def test_an_initial_velocity_beyond_the_joints_velocity_limit_is_refused(dq, j, allow):
    d = short_dict()
    d["initial"]["dq"] = dq
    d["allow_limit_violation"] = allow
    vlim = robots.load("planar2").velocity_limit[j]
    msg = refused(d)
    assert msg.startswith(f"initial.dq[{j}]: joint {j + 1} velocity {dq[j]:.6g} rad/s exceeds its limit "
                          f"{vlim:.6g} rad/s of robot 'planar2'"), msg
    assert "\n" not in msg and msg.count(", got") <= 1


def test_an_initial_velocity_at_the_limit_is_accepted():
    d = short_dict()
    vlim = robots.load("planar2").velocity_limit
    d["initial"]["dq"] = [float(vlim[0]), -float(vlim[1])]
    np.testing.assert_array_equal(resolve(parse_scenario(d)).dq0, d["initial"]["dq"])


# ------------------------------------------------------------------ windows that end after the run
@pytest.mark.parametrize("metrics, message", [
    ({"steady_state_window_s": [0.1, 0.3]},
     "metrics.steady_state_window_s: ends at 0.3 s, after the end of the run (duration_s = 0.2 s); "
     "must end by it, got [0.1, 0.3]"),
    ({"band_window_s": [0.05, 0.25]}, "metrics.band_window_s: ends at 0.25 s, after the end of the run"),
])
def test_a_scenario_metric_window_that_ends_after_the_run_is_refused(metrics, message):
    d = short_dict()
    d["metrics"] = metrics
    msg = refused(d)
    assert msg.startswith(message), msg
    assert "\n" not in msg and msg.count(", got") <= 1


def test_a_window_that_ends_with_the_run_is_accepted():
    d = short_dict()
    d["metrics"] = {"steady_state_window_s": [0.15, 0.2], "band_window_s": [0.05, 0.2], "jump_span_s": 0.1}
    sc = resolve(parse_scenario(d))
    assert sc.model.metrics.band_window_s == [0.05, 0.2]


def test_a_named_metric_window_that_ends_after_the_run_is_refused():
    from armtrack.scenario.metrics import MetricSpec, resolve_specs

    sc = resolve(parse_scenario(short_dict()))
    with pytest.raises(InputError) as info:
        resolve_specs([MetricSpec("late", "band", window_s=(0.1, 0.3))], sc)
    assert str(info.value).startswith("metrics.late.window_s: ends at 0.3 s, after the end of the run "
                                      "(duration_s = 0.2 s)"), str(info.value)
    resolve_specs([MetricSpec("ok", "band", window_s=(0.1, 0.2))], sc)


# ------------------------------------------------------------------ log_every that leaves a metric window empty
@pytest.mark.parametrize("duration_s, events, log_every, largest, window", [
    # 2 s, no event: the steady-state window is the last quarter, [1.5, 2] s
    (2.0, [], 100000, 500, "the steady-state window [1.5, 2] s"),
    # 0.2 s, one event at 0.1 s: every window is 0.1 s long, the first is the settled one
    (0.2, None, 101, 100, "the settled window [0.1, 0.2] s"),
])
def test_a_log_every_that_leaves_a_metric_window_without_a_logged_sample_is_refused(
        duration_s, events, log_every, largest, window):
    d = short_dict(duration_s=duration_s, events=events)
    d["log_every"] = log_every
    msg = refused(d)
    assert msg.startswith(f"log_every: must be at most {largest} so that {window}"), msg
    assert msg.endswith(f", got {log_every}") and "\n" not in msg


def test_at_the_largest_log_every_every_default_metric_is_computed():
    from armtrack.scenario.metrics import run_metrics

    d = short_dict()  # 0.2 s, an event at 0.1 s: the largest log_every is 100 (above)
    d["log_every"] = 100
    sc = resolve(parse_scenario(d))
    m = run_metrics(sc.run(), sc)
    for key in ("max_abs_error_rad", "band_rad", "rms_error_rad", "steady_state_error_rad",
                "approximation_error_max_nm"):
        assert None not in m[key], (key, m[key])
    assert None not in m["jump_error_rad"]["0.1"]


# ------------------------------------------------------------------ NaN and inf are "must be finite"
@pytest.mark.parametrize("where, value", [
    ("duration_s", math.nan), ("control_dt_s", math.nan), ("control_dt_s", math.inf),
    ("position_margin_rad", math.nan),
    ("reference.segment_s", math.nan), ("reference.segment_s", math.inf),
    ("plant.stribeck_velocity", math.nan), ("plant.friction_coefficient", math.nan),
    ("plant.coulomb_scale", math.inf), ("plant.viscous_scale", math.nan),
    ("plant.payload_mass_kg", math.nan), ("plant.payload_mass_kg", math.inf),
    ("events[0].time_s", math.nan),
    ("metrics.jump_span_s", math.nan), ("metrics.jump_span_s", math.inf),
    ("metrics.settling_time_s", math.nan), ("metrics.convergence_threshold_rad", math.nan),
    ("metrics.convergence_threshold_rad", math.inf), ("metrics.approximation_band_nm", math.nan),
    ("metrics.band_window_s[1]", math.inf), ("metrics.steady_state_window_s[0]", math.nan),
])
def test_a_float_that_is_not_finite_is_refused_as_not_finite(where, value):
    d = short_dict()
    d.setdefault("metrics", {}).update(band_window_s=[0.05, 0.2], steady_state_window_s=[0.1, 0.2])
    node, parts = d, re.findall(r"[^.\[\]]+", where)
    for part in parts[:-1]:
        node = node[int(part)] if part.isdigit() else node[part]
    last = parts[-1]
    node[int(last) if last.isdigit() else last] = value
    msg = refused(d)
    assert msg == f"{where}: must be finite, got {value!r}", msg


# ------------------------------------------------------------------ the reviewer's files: simulate exits 2
@pytest.mark.parametrize("mutate, expected", [
    (lambda d: d["initial"].update(dq=[1e6, 0.0]), "initial.dq[0]: joint 1 velocity 1e+06 rad/s exceeds its limit"),
    (lambda d: d["metrics"].update(steady_state_window_s=[13.0, 30.0]),
     "metrics.steady_state_window_s: ends at 30 s, after the end of the run (duration_s = 22 s)"),
    (lambda d: d["metrics"].update(band_window_s=[1.0, 30.0]), "metrics.band_window_s: ends at 30 s"),
    (lambda d: d.update(log_every=100000), "log_every: must be at most 500 so that the jump window"),
    (lambda d: d.update(duration_s=math.nan), "duration_s: must be finite, got nan"),
])
def test_simulate_refuses_the_reviewers_example_copies_with_exit_2(tmp_path, capsys, mutate, expected):
    import tomllib

    import tomli_w

    from armtrack.cli import main
    from armtrack.scenario import builtin_scenario_path

    d = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    mutate(d)
    path = tmp_path / "sc.toml"
    path.write_text(tomli_w.dumps(d))
    out = tmp_path / "out"
    code = main(["simulate", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 2 and len(lines) == 1, err
    assert expected in lines[0], lines[0]
    assert not out.exists()
