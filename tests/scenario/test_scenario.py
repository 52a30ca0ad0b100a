"""Scenario files (TOML, pydantic): the shipped examples against docs/method.md §3/§7, the resolved
round trip, ``with_controller`` and every kind of bad input."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
import tomli_w

from armtrack.errors import InputError
from armtrack.scenario import ScenarioError, load_scenario, parse_scenario, resolve

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"

# docs/method.md §7, written out here on purpose (not read from the files under test).
PAPER_Q1 = [0, 0.6, 0.2, -0.4, 0.3, 0.8, 0.0, -0.6, 0.2, 0.5, -0.2, 0]
PAPER_Q2 = [0, -0.4, 0.5, 0.8, -0.2, -0.6, 0.3, 0.7, -0.3, 0.0, 0.4, 0]
PAPER_TIMES = [2.0 * k for k in range(12)]  # every 2 s from 0 to 22 s
PAPER_OFFSET = [0.05, -0.05]
CONTROLLERS = ["afnnc", "rbf", "ntsm", "smc", "ctc", "pd"]


def short_dict(duration_s=0.2, events=None) -> dict:
    """A planar2 load-change scenario, written inline, cut to ``duration_s``."""
    return {
        "name": "short",
        "robot": "planar2",
        "duration_s": duration_s,
        "reference": {"method": "bspline5", "segment_s": 2.0,
                      "waypoints": [list(p) for p in zip(PAPER_Q1, PAPER_Q2)]},
        "initial": {"q_offset": PAPER_OFFSET},
        "gains": {"lam": 50.0, "kd": 200.0, "ks": 2.0, "phi": 0.01},
        "controller": {"name": "afnnc", "gamma_w": 1e5, "gamma_c": 50.0, "gamma_kappa": 50.0},
        "plant": {"payload_mass_kg": 2.0},
        "events": [{"time_s": 0.1, "kind": "payload_mass_kg", "value": 3.0}] if events is None else events,
    }


def write(tmp_path, data, name="sc.toml") -> Path:
    p = tmp_path / name
    p.write_text(tomli_w.dumps(data))
    return p


def csv_bytes(scenario, path) -> bytes:
    scenario.run().to_csv(path)
    return Path(path).read_bytes()


# ------------------------------------------------------------------------ the examples
@pytest.mark.parametrize("name", ["planar2_load_change", "planar2_friction_step", "puma560_tracking"])
def test_examples_load(name):
    sc = load_scenario(EXAMPLES / f"{name}.toml")
    assert sc.robot.dof == len(sc.q0) == len(sc.dq0)
    assert sc.reference.t0 == 0.0 and sc.reference.tf >= sc.options.duration_s
    assert sc.name


def _check_spec7_reference_and_start(sc):
    assert sc.robot.name == "planar2"
    m = sc.model
    assert m.control_dt_s == 1e-3 and m.substeps == 1
    assert sc.options.control_dt_s == 1e-3 and sc.options.substeps == 1
    ref = sc.reference
    assert ref.method == "bspline5"
    np.testing.assert_array_equal(ref.times, PAPER_TIMES)
    np.testing.assert_array_equal(ref.waypoints, np.column_stack([PAPER_Q1, PAPER_Q2]))
    # the reference passes through the waypoints, ends at rest (zero velocity and acceleration)
    np.testing.assert_allclose(ref(np.array(PAPER_TIMES)), np.column_stack([PAPER_Q1, PAPER_Q2]), atol=1e-12)
    for t in (0.0, 22.0):
        np.testing.assert_allclose(ref(t, 1), [0, 0], atol=1e-12)
        np.testing.assert_allclose(ref(t, 2), [0, 0], atol=1e-12)
    # q(0) = q_d(0) + (0.05, -0.05), dq(0) = 0
    np.testing.assert_allclose(sc.q0, np.array([PAPER_Q1[0], PAPER_Q2[0]]) + PAPER_OFFSET, atol=1e-15)
    np.testing.assert_array_equal(sc.dq0, [0.0, 0.0])
    # docs/method.md §3 planar2 plant
    p = sc.plant
    np.testing.assert_array_equal(p.coulomb_nm, [4.0, 2.5])
    np.testing.assert_array_equal(p.viscous_nms, [2.0, 1.2])
    assert p.stribeck_velocity == 0.02
    assert p.payload_mass_kg == 2.0
    assert p.saturate is True
    # d(t) = (0.5 sin 2t, 0.3 cos 2t)
    t = 0.37
    d = p.disturbance_scale * p.disturbance_amplitude_nm * np.sin(p.disturbance_frequency_rad_s * t + p.disturbance_phase_rad)
    np.testing.assert_allclose(d, [0.5 * math.sin(2 * t), 0.3 * math.cos(2 * t)], atol=1e-15)


def test_load_change_example_is_spec7():
    sc = load_scenario(EXAMPLES / "planar2_load_change.toml")
    _check_spec7_reference_and_start(sc)
    assert sc.options.duration_s == 22.0
    assert sc.plant.friction_coefficient == 1.0
    assert [(e.time_s, e.kind, e.value) for e in sc.events] == [
        (5.0, "payload_mass_kg", 3.0), (17.0, "payload_mass_kg", 2.0)]


def test_friction_step_example_is_spec7():
    sc = load_scenario(EXAMPLES / "planar2_friction_step.toml")
    _check_spec7_reference_and_start(sc)
    assert sc.options.duration_s == 20.0
    assert sc.plant.friction_coefficient == 0.75
    assert [(e.time_s, e.kind, e.value) for e in sc.events] == [(10.0, "friction_coefficient", 1.0)]


def test_examples_are_the_shipped_package_data():
    from armtrack.scenario import builtin_scenario_path

    for name in ("planar2_load_change", "planar2_friction_step", "puma560_tracking"):
        assert (EXAMPLES / f"{name}.toml").read_bytes() == builtin_scenario_path(name).read_bytes()


# ------------------------------------------------------------------------ resolved form
@pytest.mark.parametrize("controller", CONTROLLERS)
def test_resolved_toml_reruns_to_identical_bytes(tmp_path, controller):
    sc = resolve(parse_scenario(short_dict())).with_controller(controller)
    text = sc.to_toml()
    again = load_scenario(write_text(tmp_path / "resolved.toml", text))
    assert again.to_toml() == text  # resolving is idempotent
    assert csv_bytes(sc, tmp_path / "a.csv") == csv_bytes(again, tmp_path / "b.csv")


def write_text(path, text) -> Path:
    path.write_text(text)
    return path


def test_resolved_dict_has_every_default_filled_in():
    d = resolve(parse_scenario(short_dict())).resolved_dict()
    assert d["controller"]["name"] == "afnnc"
    assert d["controller"]["gamma_w"] == 1e5
    for key in ("n2", "c_init", "kappa_init", "w_init", "kappa_min"):
        assert key in d["controller"], key
    assert d["plant"]["coulomb_nm"] == [4.0, 2.5] and d["plant"]["viscous_nms"] == [2.0, 1.2]
    assert d["plant"]["friction_coefficient"] == 1.0 and d["plant"]["stribeck_velocity"] == 0.02
    assert d["initial"]["q"] == [0.05, -0.05] and d["initial"]["dq"] == [0.0, 0.0]
    assert d["reference"]["times_s"] == PAPER_TIMES
    assert d["gains"]["lam"] == 50.0 and d["gains"]["kd"] == 200.0
    assert d["events"] == [{"time_s": 0.1, "kind": "payload_mass_kg", "value": 3.0}]
    assert d["control_dt_s"] == 1e-3 and d["substeps"] == 1


def test_same_scenario_twice_gives_identical_bytes(tmp_path):
    path = write(tmp_path, short_dict())
    a = csv_bytes(load_scenario(path), tmp_path / "a.csv")
    b = csv_bytes(load_scenario(path), tmp_path / "b.csv")
    assert a == b and len(a) > 1000


def test_with_controller_keeps_shared_gains_and_rate():
    d = short_dict()
    d["control_dt_s"] = 2e-3
    d["substeps"] = 2
    d["gains"] = {"lam": 30.0, "kd": [150.0, 120.0], "ks": 1.5, "phi": 0.02}
    d["controller_params"] = {"rbf": {"gamma_w": 777.0}}
    sc = resolve(parse_scenario(d))
    for name in CONTROLLERS:
        v = sc.with_controller(name)
        c = v.controller
        assert c.name == name
        np.testing.assert_array_equal(c.lam, [30.0, 30.0])
        np.testing.assert_array_equal(c.kd, [150.0, 120.0])
        assert v.options.control_dt_s == 2e-3 and v.options.substeps == 2
        assert v.options.duration_s == sc.options.duration_s
        assert [e.as_dict() for e in v.events] == [e.as_dict() for e in sc.events]
        np.testing.assert_array_equal(v.q0, sc.q0)
        np.testing.assert_array_equal(v.plant.coulomb_nm, sc.plant.coulomb_nm)
        if name in ("smc", "ntsm", "rbf", "afnnc"):
            np.testing.assert_array_equal(c.ks, [1.5, 1.5])
            np.testing.assert_array_equal(c.phi, [0.02, 0.02])
    # own parameters: [controller_params.rbf] for rbf, [controller] extras stay with afnnc
    assert sc.with_controller("rbf").controller.gamma_w == 777.0
    assert sc.with_controller("afnnc").controller.gamma_w == 1e5
    assert sc.with_controller("afnnc").controller.gamma_c == 50.0


# ------------------------------------------------------------------------ bad input
def _set(path, value):
    def mut(d):
        *head, last = path
        node = d
        for k in head:
            node = node[k]
        node[last] = value
    return mut


def _del(path):
    def mut(d):
        *head, last = path
        node = d
        for k in head:
            node = node[k]
        del node[last]
    return mut


BAD = [
    # unknown keys, with the closest valid key suggested
    ("unknown-top", _set(["duraton_s"], 1.0), ["duraton_s", "duration_s"]),
    ("unknown-controller", _set(["controller", "gama_w"], 1.0), ["controller.gama_w", "gamma_w"]),
    ("unknown-plant", _set(["plant", "colomb_nm"], [1.0, 1.0]), ["plant.colomb_nm", "coulomb_nm"]),
    ("unknown-reference", _set(["reference", "segmnt_s"], 1.0), ["reference.segmnt_s", "segment_s"]),
    ("unknown-event", _set(["events", 0, "tme_s"], 1.0), ["events[0].tme_s", "time_s"]),
    ("unknown-gains", _set(["gains", "kp"], 1.0), ["gains.kp"]),
    ("unknown-controller-params", _set(["controller_params"], {"rbf": {"gama_w": 1.0}}),
     ["controller_params.rbf.gama_w", "gamma_w"]),
    ("shared-gain-in-controller", _set(["controller", "lam"], 3.0), ["controller.lam", "[gains]"]),
    # wrong types
    ("type-duration", _set(["duration_s"], "long"), ["duration_s", "'long'"]),
    ("type-duration-bool", _set(["duration_s"], True), ["duration_s", "True"]),
    ("type-saturate", _set(["plant", "saturate"], "no"), ["plant.saturate", "'no'"]),
    ("type-substeps", _set(["substeps"], 1.5), ["substeps", "1.5"]),
    ("type-gamma_w", _set(["controller", "gamma_w"], "big"), ["controller.gamma_w", "'big'"]),
    ("type-events", _set(["events"], 3), ["events", "3"]),
    ("type-controller-name", _set(["controller", "name"], 3), ["controller.name", "3"]),
    # non-positive gains, widths, time steps
    ("gamma_w", _set(["controller", "gamma_w"], -1), ["controller.gamma_w: must be > 0, got -1"]),
    ("kappa_init", _set(["controller", "kappa_init"], 0), ["controller.kappa_init", "> 0", "0"]),
    ("lam", _set(["gains", "lam"], 0.0), ["gains.lam", "> 0", "0"]),
    ("kd", _set(["gains", "kd"], -1.0), ["gains.kd", ">= 0", "-1"]),
    ("phi", _set(["gains", "phi"], [0.01, 0.0]), ["gains.phi", "> 0", "0"]),
    ("controller-params-gamma_w", _set(["controller_params"], {"rbf": {"gamma_w": -2.0}}),
     ["controller_params.rbf.gamma_w", "> 0", "-2"]),
    ("control_dt", _set(["control_dt_s"], 0), ["control_dt_s", "> 0", "got 0"]),
    ("substeps", _set(["substeps"], 0), ["substeps", ">= 1", "got 0"]),
    ("duration-zero", _set(["duration_s"], 0.0), ["duration_s", "> 0", "0.0"]),
    ("stribeck", _set(["plant", "stribeck_velocity"], 0.0), ["plant.stribeck_velocity", "> 0"]),
    ("coulomb-negative", _set(["plant", "coulomb_nm"], [-1.0, 1.0]), ["plant.coulomb_nm[0]", "-1"]),
    ("payload-negative", _set(["plant", "payload_mass_kg"], -1.0), ["plant.payload_mass_kg", "-1"]),
    # the reference must cover the run
    ("duration-not-covered", _set(["duration_s"], 30.0), ["duration_s", "30", "22"]),
    # events
    ("event-after-end", _set(["events", 0, "time_s"], 5.0), ["events[0].time_s", "5.0", "0.2"]),
    ("event-negative", _set(["events", 0, "time_s"], -1.0), ["events[0].time_s", "-1"]),
    ("event-kind", _set(["events", 0, "kind"], "mass"), ["events[0].kind", "'mass'"]),
    ("event-mass-negative", _set(["events", 0, "value"], -1.0), ["events[0]", "-1"]),
    ("event-step-length", _set(["events", 0], {"time_s": 0.1, "kind": "disturbance_step_nm", "value": [1.0, 2.0, 3.0]}),
     ["events[0].value", "(2,)", "(3,)"]),
    ("event-scale-vector", _set(["events", 0], {"time_s": 0.1, "kind": "coulomb_scale", "value": [1.0, 2.0]}),
     ["events[0].value", "coulomb_scale takes one number", "[1.0, 2.0]"]),
    ("event-scale-negative", _set(["events", 0], {"time_s": 0.1, "kind": "viscous_scale", "value": -1.0}),
     ["events[0]", "viscous_scale", "-1"]),
    ("plant-step-length", _set(["plant", "disturbance_step_nm"], [1.0]), ["plant.disturbance_step_nm", "2", "1"]),
    ("plant-scale-negative", _set(["plant", "coulomb_scale"], -0.5), ["plant.coulomb_scale", ">= 0", "-0.5"]),
    # initial state of the wrong length
    ("q_offset-length", _set(["initial", "q_offset"], [0.1, 0.1, 0.1]), ["initial.q_offset", "2", "3"]),
    ("dq-length", _set(["initial", "dq"], [0.1]), ["initial.dq", "2", "1"]),
    ("q0-outside-limits", _set(["initial", "q_offset"], [4.0, 0.0]), ["initial.q", "joint 1", "4"]),
    ("coulomb-length", _set(["plant", "coulomb_nm"], [1.0, 1.0, 1.0]), ["plant.coulomb_nm", "2", "3"]),
    # unknown names list the valid ones
    ("controller-name", _set(["controller", "name"], "afnn"),
     ["controller.name", "'afnn'", "afnnc", "rbf", "ntsm", "smc", "ctc", "pd"]),
    ("robot-name", _set(["robot"], "planar3"), ["robot", "'planar3'", "planar2", "puma560", "ur5"]),
    ("controller-params-name", _set(["controller_params"], {"foo": {}}), ["controller_params.foo", "afnnc"]),
    # waypoints outside the joint limits (planar2: |q| <= pi)
    ("waypoint-limit", _set(["reference", "waypoints", 3], [3.5, 0.0]), ["reference.waypoints", "3.5"]),
    ("waypoint-limit-neg", _set(["reference", "waypoints", 1], [0.0, -3.2]), ["reference.waypoints", "-3.2"]),
    ("waypoint-width", _set(["reference", "waypoints", 1], [0.0, 0.1, 0.2]), ["reference.waypoints", "2"]),
    # missing keys, windows
    ("missing-robot", _del(["robot"]), ["robot", "missing"]),
    ("missing-reference", _del(["reference"]), ["reference", "missing"]),
    ("metrics-window", _set(["metrics"], {"band_window_s": [3.0, 1.0]}), ["metrics.band_window_s", "[3.0, 1.0]"]),
]


@pytest.mark.parametrize("mutate, expected", [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_scenario_names_key_and_value(tmp_path, mutate, expected):
    d = short_dict()
    mutate(d)
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, d))
    msg = str(info.value)
    assert isinstance(info.value, InputError) and isinstance(info.value, ValueError)
    assert "\n" not in msg
    assert msg.count(", got") <= 1, msg  # the value is named once
    for part in expected:
        assert part in msg, (part, msg)


def test_bad_dict_fails_the_same_without_a_file():
    d = short_dict()
    d["controller"]["gamma_w"] = -1
    with pytest.raises(ScenarioError, match=r"^controller\.gamma_w: must be > 0, got -1$"):
        resolve(parse_scenario(d))


def test_good_short_scenario_is_accepted(tmp_path):
    # the base of every bad case above is itself valid: each failure is the mutation's
    sc = load_scenario(write(tmp_path, short_dict()))
    assert sc.controller.name == "afnnc" and sc.options.duration_s == 0.2


def test_missing_file(tmp_path):
    missing = tmp_path / "nope.toml"
    with pytest.raises(ScenarioError, match="nope.toml.*does not exist"):
        load_scenario(missing)


def test_invalid_toml(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('robot = "planar2"\nduration_s = = 1\n')
    with pytest.raises(ScenarioError) as info:
        load_scenario(p)
    assert "bad.toml" in str(info.value) and "TOML" in str(info.value)
    assert "\n" not in str(info.value)


def test_shared_file_is_not_mutated_by_validation(tmp_path):
    d = short_dict()
    before = copy.deepcopy(d)
    resolve(parse_scenario(d))
    assert d == before


# ------------------------------------------------------------------------ review additions
def test_controller_params_of_the_scenario_controller_apply_to_simulate_as_to_compare():
    # [controller_params.afnnc] used to be ignored by the scenario's own run but used by
    # with_controller("afnnc"), so simulate and compare ran afnnc with different Γ_w.
    d = short_dict()
    d["controller_params"] = {"afnnc": {"gamma_w": 2e4}}
    sc = resolve(parse_scenario(d))
    assert sc.controller.gamma_w == 2e4
    assert sc.with_controller("afnnc").controller.gamma_w == 2e4
    assert sc.controller.gamma_c == 50.0  # the rest of [controller] still applies


def test_resolved_scenario_keeps_other_controllers_params(tmp_path):
    d = short_dict()
    d["controller_params"] = {"rbf": {"gamma_w": 777.0, "width": 0.5}, "ntsm": {"k1": 3.0}}
    sc = resolve(parse_scenario(d))
    text = sc.to_toml()
    again = load_scenario(write_text(tmp_path / "resolved.toml", text))
    assert again.to_toml() == text
    rbf = again.with_controller("rbf").controller
    assert rbf.gamma_w == 777.0 and np.all(rbf.width == 0.5) and rbf.n_nodes == 7
    assert again.with_controller("ntsm").controller.k1 == 3.0
    for name in ("rbf", "ntsm"):
        a, b = sc.with_controller(name), again.with_controller(name)
        assert csv_bytes(a, tmp_path / f"{name}_a.csv") == csv_bytes(b, tmp_path / f"{name}_b.csv")


@pytest.mark.parametrize("mutate, expected", [
    (_set(["duration_s"], 0.2005), ["duration_s", "whole number", "control_dt_s = 0.001", "0.2005"]),
    (_set(["duration_s"], 0.0004), ["control_dt_s, duration_s", "at least 10 control periods", "0.0004"]),
    (_set(["reference"], {"method": "cubic", "times_s": [0.0, 2.0, 1.0], "waypoints": [[0, 0], [0.1, 0], [0.2, 0]]}),
     ["reference.times_s[2]", "1.0"]),
], ids=["duration-not-whole-periods", "duration-below-one-period", "times_s-key"])
def test_more_bad_scenarios_name_key_and_value(tmp_path, mutate, expected):
    d = short_dict()
    mutate(d)
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, d))
    msg = str(info.value)
    assert "\n" not in msg
    for part in expected:
        assert part in msg, (part, msg)


def test_scenario_runs_log_saturation_although_controllers_clip_at_the_effort_limit():
    # tau_limit = "effort" (the default) makes the controller clip; the log must still
    # show the drives at their limits during the start-up transient.
    d = short_dict(duration_s=0.1, events=[])
    d["initial"] = {"q_offset": [0.5, -0.5]}
    d["controller"] = {"name": "pd"}
    sc = resolve(parse_scenario(d))
    res = sc.run()
    assert res.saturated[0].all()
    np.testing.assert_array_equal(np.abs(res.tau[0]), sc.robot.effort_limit)
    from armtrack.scenario.metrics import run_metrics

    assert run_metrics(res, sc)["saturated_fraction"] > 0


def test_bad_controller_params_for_the_scenario_controller_name_their_table(tmp_path):
    d = short_dict()
    d["controller_params"] = {"afnnc": {"gamma_w": -3.0}}
    with pytest.raises(ScenarioError, match=r"^controller_params\.afnnc\.gamma_w: must be > 0, got -3"):
        load_scenario(write(tmp_path, d))


# ------------------------------------------------------------------------ plant defaults, new events
def test_every_builtin_robot_has_a_default_plant_and_planar2_is_method_section_3():
    from armtrack import robots
    from armtrack.scenario import default_plant, plant_defaults

    table = plant_defaults()
    assert set(table) == set(robots.names())
    for name in robots.names():
        assert default_plant(name, robots.load(name).dof).n_dof == robots.load(name).dof
    p = default_plant("planar2", 2)  # docs/method.md §3, written out here
    np.testing.assert_array_equal(p.coulomb_nm, [4.0, 2.5])
    np.testing.assert_array_equal(p.viscous_nms, [2.0, 1.2])
    assert (p.stribeck_velocity, p.friction_coefficient) == (0.02, 1.0)
    t = 0.81
    wave = p.disturbance_amplitude_nm * np.sin(p.disturbance_frequency_rad_s * t + p.disturbance_phase_rad)
    np.testing.assert_allclose(wave, [0.5 * math.sin(2 * t), 0.3 * math.cos(2 * t)], atol=1e-15)
    # a URDF robot gets no friction, whatever it is called
    assert not default_plant("arms/planar2.urdf", 2).coulomb_nm.any()


def test_a_scenario_without_plant_keys_starts_from_its_robots_default_plant(tmp_path):
    from armtrack.scenario import default_plant

    d = short_dict()
    del d["plant"]
    sc = load_scenario(write(tmp_path, d))
    ref = default_plant("planar2", 2)
    for key in ("coulomb_nm", "viscous_nms", "disturbance_amplitude_nm", "disturbance_phase_rad"):
        np.testing.assert_array_equal(getattr(sc.plant, key), getattr(ref, key))
    # keys given replace the default one by one
    d["plant"] = {"coulomb_nm": [1.0, 1.0], "viscous_scale": 0.5}
    sc = load_scenario(write(tmp_path, d))
    np.testing.assert_array_equal(sc.plant.coulomb_nm, [1.0, 1.0])
    np.testing.assert_array_equal(sc.plant.viscous_nms, ref.viscous_nms)
    assert sc.plant.viscous_scale == 0.5


def test_new_event_kinds_load_run_and_round_trip(tmp_path):
    events = [
        {"time_s": 0.05, "kind": "disturbance_step_nm", "value": [2.0, -1.0]},
        {"time_s": 0.1, "kind": "coulomb_scale", "value": 0.5},
        {"time_s": 0.15, "kind": "viscous_scale", "value": 2.0},
    ]
    d = short_dict(events=events)
    d["plant"]["disturbance_step_nm"] = [0.1, 0.2]
    sc = load_scenario(write(tmp_path, d))
    assert [e.as_dict() for e in sc.events] == events
    res = sc.run()
    assert [e["kind"] for e in res.events] == [e["kind"] for e in events]
    again = load_scenario(write(tmp_path, sc.resolved_dict(), "resolved.toml"))
    assert [e.as_dict() for e in again.events] == events
    np.testing.assert_array_equal(again.plant.disturbance_step_nm, [0.1, 0.2])
    assert again.run().q.tobytes() == res.q.tobytes()


# ------------------------------------------------------------ schema follows the domain
def test_schema_takes_its_literals_and_defaults_from_the_domain():
    import typing

    from armtrack import control
    from armtrack.planning import METHODS
    from armtrack.scenario.schema import EventModel, GainsModel, ReferenceModel, ScenarioModel
    from armtrack.sim import SimOptions
    from armtrack.sim.plant import EVENT_KINDS
    from armtrack.sim.simulator import ENGINES

    assert typing.get_args(ReferenceModel.model_fields["method"].annotation) == METHODS
    from armtrack.planning import plan

    assert ReferenceModel.model_fields["method"].default == __import__("inspect").signature(plan).parameters["method"].default
    assert typing.get_args(EventModel.model_fields["kind"].annotation) == EVENT_KINDS
    assert typing.get_args(ScenarioModel.model_fields["engine"].annotation) == ENGINES
    base = control.ControllerBase(n_dof=1)
    for key in ("lam", "kd", "ks", "phi"):
        assert GainsModel().__getattribute__(key) == float(getattr(base, key)[0])
    opts = SimOptions(duration_s=1.0)
    m = parse_scenario(short_dict())
    assert (m.control_dt_s, m.substeps, m.position_margin_rad) == (opts.control_dt_s, opts.substeps, opts.position_margin_rad)
    assert m.controller.name == control.DEFAULT_CONTROLLER == "afnnc"


@pytest.mark.parametrize("key, value, message", [
    ("duration_s", math.inf, "duration_s: must be finite, got inf"),
    ("control_dt_s", 1e-300, "control_dt_s: 1e-300 s over duration_s = 0.2 s gives 2e+299 control steps"),
    ("control_dt_s", 0.2, "control_dt_s, duration_s: a run needs at least 10 control periods, got control_dt_s = "
                          "0.2 s for duration_s = 0.2 s (control_dt_s at most 0.02 s"),
])
def test_timing_mistakes_in_a_scenario_are_one_line(tmp_path, key, value, message):
    d = short_dict(events=[])
    d[key] = value
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, d))
    assert str(info.value).startswith(message), str(info.value)
