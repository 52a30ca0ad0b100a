"""The arms' experiments (Beyond the paper): the paper's events scaled to each arm, a
reference inside its limits, and every controller of the comparison running on it."""

import numpy as np
import pytest

from armtrack.experiments import arms
from armtrack.scenario import builtin_scenario_path, load_scenario

CASES = [(a, e) for a in arms.ARMS for e in arms.EXPERIMENTS]


def _load(arm, exp):
    return load_scenario(builtin_scenario_path(arms.scenario_name(arm, exp)))


@pytest.mark.parametrize("arm,exp", CASES)
def test_the_papers_events_scaled_to_the_arm(arm, exp):
    sc = _load(arm, exp)
    ev = [(e.time_s, e.kind, e.value) for e in sc.events]
    if exp == "friction_step":
        # the paper's k_f 0.75 -> 1.0 at 10 s, on friction the arm's every joint has
        assert sc.plant.friction_coefficient == 0.75 and ev == [(10.0, "friction_coefficient", 1.0)]
        assert np.all(np.asarray(sc.plant.coulomb_nm) > 0) and np.all(np.asarray(sc.plant.viscous_nms) > 0)
    else:
        assert [(t, k) for t, k, _ in ev] == [(5.0, "payload_mass_kg"), (17.0, "payload_mass_kg")]
        loads = [sc.plant.payload_mass_kg] + [v for _, _, v in ev]
        assert loads[2] == loads[0] < loads[1] <= arms.RATED_PAYLOAD_KG[arm]
    assert sc.robot.name.startswith(arm) or arm == "panda"
    assert sc.reference.method == "bspline5" and not sc.reference_outside_limits
    v = sc.reference.measures().max_velocity
    assert np.all(v <= 0.5 * sc.robot.velocity_limit), v / sc.robot.velocity_limit


def test_the_pandas_fingers_stay_locked_and_its_limits_hold():
    sc = _load("panda", "load_change")
    assert sc.robot.dof == 7 and not any("finger" in n for n in sc.robot.joint_names)
    m = sc.reference.measures()
    assert np.all(m.max_acceleration <= sc.robot.acceleration_limit)
    assert np.all(m.max_jerk <= sc.robot.jerk_limit)


@pytest.mark.parametrize("arm", arms.ARMS)
def test_afnnc_tracks_each_arms_load_change_within_its_limits(arm):
    res = _load(arm, "load_change").run()
    assert res.status.value == "ok"
    assert np.abs(res.e[res.t > 1.0]).max() < 1e-3


def test_an_unknown_arm_or_experiment_is_named():
    with pytest.raises(ValueError, match="arm: 'kuka'"):
        arms.scenario_name("kuka", "load_change")
    with pytest.raises(ValueError, match="experiment: 'x'"):
        arms.scenario_name("ur5", "x")
