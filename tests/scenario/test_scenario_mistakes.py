"""Scenario mistakes that used to be accepted or named an intermediate: two events
on one quantity at one time, metric windows after the run's end, "did you mean" for every
enumerated name, and messages that name the user's input."""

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
