"""The status threshold: a run whose torque saturates on more than 5 % of its steps (on
any joint) is ``limits_exceeded``, at or below it ``ok``; tested at 4 % and 6 %."""

import numpy as np
import pytest

from armtrack import control
from armtrack.planning import plan
from armtrack.sim.result import RunStatus, SimResult
from armtrack.sim.simulator import SimOptions, limits_message, simulate


def _saturated_on(count: int, steps: int = 1000) -> SimResult:
    t = np.arange(steps) * 1e-3
    z = np.zeros((steps, 2))
    sat = np.zeros((steps, 2), bool)
    sat[:count, 1] = True
    return SimResult(t=t, q=z, dq=z, q_ref=z, dq_ref=z, ddq_ref=z, tau=z, tau_command=z, saturated=sat,
                     f_true=z, f_hat=np.full_like(z, np.nan))


def test_limits_message_default_threshold_is_five_percent(planar2):
    assert limits_message(planar2, _saturated_on(40)) == ""
    assert limits_message(planar2, _saturated_on(60)) == (
        "limits exceeded: joint 2 torque saturated on 6 % of steps (allowed 5 %)")
    assert SimOptions(duration_s=1.0).max_saturated_fraction == 0.05


@pytest.mark.parametrize("log_every", [1, 5])
def test_a_run_saturating_on_4_percent_is_ok_and_on_6_percent_limits_exceeded(planar2, log_every):
    """The PD loop saturates joint 2 on its first 3 steps from a 0.05 rad offset, then never:
    3 of 76 steps (3.9 %) over 0.075 s, 3 of 51 (5.9 %) over 0.05 s."""
    ref = plan([0.0, 1.0], [[0.0, 0.0], [0.0, 0.0]], "quintic")
    runs = {}
    for duration_s in (0.075, 0.05):
        ctrl = control.make("pd", 2, tau_limit=planar2.effort_limit)
        runs[duration_s] = simulate(planar2, ref, ctrl, q0=[0.05, -0.05],
                                    options=SimOptions(duration_s=duration_s, log_every=log_every))
    four, six = runs[0.075], runs[0.05]
    if log_every == 1:
        assert four.saturated[:, 1].sum() == six.saturated[:, 1].sum() == 3 and not four.saturated[3:].any()
        assert (len(four), len(six)) == (76, 51)
    assert four.status is RunStatus.OK and four.message == ""
    assert six.status is RunStatus.LIMITS_EXCEEDED
    assert six.message == "limits exceeded: joint 2 torque saturated on 5.88 % of steps (allowed 5 %)"
