"""One message grammar for every boundary check: ``<arg>[<index>] (joint <j>): must be <rule>, got <value>``."""

import re

import numpy as np
import pytest

from armtrack import control, robots
from armtrack._validate import (as_array, as_limit_array, as_scalar, check_choice, check_int, check_limit,
                                check_scalar, check_vector, increasing_times, joint_vector, waypoint_array)
from armtrack.errors import InputError, InputTypeError
from armtrack.planning import plan
from armtrack.sim import SimOptions

GRAMMAR = re.compile(r"^[A-Za-z_][\w.\-]*(\[\d+(, \d+)*\])?( \(joint \d+\))?: must (be|have|hold) .+, got .+$")


@pytest.mark.parametrize("call, message", [
    (lambda: joint_vector([0.0, np.nan], "dq0", 2), "dq0[1] (joint 2): must be finite, got nan"),
    (lambda: joint_vector([0.0, 0.0, 0.0], "q0", 2), "q0: must have shape (2,) (one value per joint), got shape (3,)"),
    (lambda: as_array([[0, 1], [2, np.inf]], "Q", (-1, 2), joint_axis=1), "Q[1, 1] (joint 2): must be finite, got inf"),
    (lambda: as_array(np.zeros(5), "q", (6,)), "q: must have shape (6,), got shape (5,)"),
    (lambda: as_limit_array([1.0, np.nan], "velocity_limit", 2), "velocity_limit[1] (joint 2): must be a number (inf for none), got nan"),
    (lambda: as_scalar(-1.0, "mass_kg", minimum=0.0), "mass_kg: must be >= 0, got -1.0"),
    (lambda: check_scalar(-1, "gamma_w", gt=0.0), "gamma_w: must be > 0, got -1"),
    (lambda: check_scalar(np.float64(np.inf), "gamma_w", gt=0.0), "gamma_w: must be finite, got inf"),
    (lambda: check_int(0, "n2", ge=1), "n2: must be >= 1, got 0"),
    (lambda: check_vector([1.0, -2.0], "kd", 2, ge=0.0), "kd[1] (joint 2): must be >= 0, got -2.0"),
    (lambda: check_vector(-2.0, "kd", 2, ge=0.0), "kd: must be >= 0, got -2.0"),
    (lambda: check_vector([1.0, 0.0, 1.0], "width", 3, gt=0.0, per_joint=False), "width[1]: must be > 0, got 0.0"),
    (lambda: check_limit([1.0, -1.0], "tau_limit", 2), "tau_limit[1] (joint 2): must be > 0, got -1.0"),
    (lambda: check_choice("b-3", "c_init", ("b-4", "grid")), "c_init: must be one of ['b-4', 'grid'], got 'b-3'"),
    (lambda: increasing_times([0.0, 2.0, 1.0], "times", 3), "times[2]: must be strictly increasing, got 1.0 after times[1] = 2.0"),
    (lambda: waypoint_array([[0.0, 0.0], [1.0, np.nan]]), "waypoints[1, 1] (joint 2): must be finite, got nan"),
    (lambda: waypoint_array([[0.0, 0.0]]), "waypoints: must hold at least two waypoints, got 1"),
])
def test_every_check_speaks_the_one_grammar(call, message):
    with pytest.raises(InputError) as info:
        call()
    assert str(info.value) == message
    assert GRAMMAR.match(message), message


@pytest.mark.parametrize("call, start", [
    (lambda: joint_vector("fast", "v0", 2), "v0: must be numbers, got str 'fast'"),
    (lambda: as_scalar("2 kg", "mass_kg"), "mass_kg: must be a number, got str '2 kg'"),
    (lambda: check_scalar(True, "k1"), "k1: must be a real number, got True"),
    (lambda: check_int(5.0, "p"), "p: must be an integer, got 5.0"),
])
def test_wrong_types_are_type_errors_in_the_same_grammar(call, start):
    with pytest.raises(InputTypeError) as info:
        call()
    assert str(info.value) == start and GRAMMAR.match(start)


def test_each_layer_uses_the_shared_grammar():
    # robots, planning, control and sim name argument, index, joint and value alike
    ur5 = robots.load("ur5")
    cases = [
        (lambda: ur5.gravity([0, 0, np.nan, 0, 0, 0]), "q[2] (joint 3): must be finite, got nan"),
        (lambda: plan([0, 1], [[0.0, 0.0], [1.0, 1.0]], v0=[0.0, np.inf]), "v0[1] (joint 2): must be finite, got inf"),
        (lambda: control.make("ctc", 2, lam=[1.0, -1.0]), "lam[1] (joint 2): must be > 0, got -1.0"),
        (lambda: SimOptions(duration_s=float("inf")), "duration_s: must be finite, got inf"),
    ]
    for call, message in cases:
        with pytest.raises(InputError) as info:
            call()
        assert str(info.value) == message


def test_old_validation_modules_are_gone():
    import importlib.util

    for mod in ("armtrack._checks", "armtrack.robots._validate"):
        assert importlib.util.find_spec(mod) is None, mod
    import armtrack.control.base as base

    assert base.check_vector.__module__ == "armtrack._validate"


def test_one_did_you_mean_rule_for_every_enumerated_name():
    from armtrack._validate import did_you_mean, unknown_name

    assert did_you_mean("afnc", ["pd", "afnnc", "smc"]) == " (did you mean 'afnnc'?)"
    assert did_you_mean("BSPLINE5", ("cubic", "bspline5")) == " (did you mean 'bspline5'?)"  # case aside
    assert did_you_mean("fuzzy", ["pd", "afnnc"]) == ""
    assert unknown_name("controller.name", "controller", "afnc", ["afnnc", "smc"]) == \
        "controller.name: unknown controller 'afnc' (did you mean 'afnnc'?); valid: afnnc, smc"


@pytest.mark.parametrize("bad", [0, -2, 2.0, True, np.bool_(True), "2"])
def test_workers_is_checked_once_and_refuses_bool(bad):
    from armtrack._validate import check_workers, fmt_value

    with pytest.raises(InputError) as info:
        check_workers(bad)
    assert str(info.value) == f"workers: must be an integer >= 1, got {fmt_value(bad)}"
    assert GRAMMAR.match(str(info.value))
    assert check_workers(None) is None and check_workers(np.int64(3)) == 3


def test_every_library_entry_taking_workers_uses_the_one_check():
    import inspect

    from armtrack.experiments import reproduce
    from armtrack.studies import execute, tuning

    for fn in (execute.run, tuning.tune, reproduce.run):
        src = inspect.getsource(fn)
        assert "check_workers(workers)" in src and "workers < 1" not in src, fn


@pytest.mark.parametrize("kw, message", [
    (dict(max_saturated_fraction=1.5), "max_saturated_fraction: must be in [0, 1], got 1.5"),
    (dict(position_margin_rad=-0.1), "position_margin_rad: must be >= 0, got -0.1"),
    (dict(substeps=True), "substeps: must be an integer >= 1, got True"),
    (dict(log_every=2.5), "log_every: must be an integer >= 1, got 2.5"),
])
def test_sim_options_use_the_validate_helpers(kw, message):
    with pytest.raises(InputError) as info:
        SimOptions(duration_s=1.0, **kw)
    assert str(info.value) == message
