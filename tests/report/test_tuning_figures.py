"""The tune figures' log-axis ticks: few, inside the axis, readable at any box width."""

import pytest

from armtrack.report.tuning import _log_ticks


@pytest.mark.parametrize("lo, hi", [(150.0, 330.0), (800.0, 3e5), (1e3, 1e7), (0.5, 3.0), (0.9, 1.1), (1e-3, 0.1)])
def test_a_log_axis_gets_two_to_four_ticks_inside_it(lo, hi):
    ticks = _log_ticks(lo, hi)
    assert 2 <= len(ticks) <= 4
    assert all(lo * 0.99 <= t <= hi * 1.01 for t in ticks) and ticks == sorted(set(ticks))


def test_round_values_are_preferred_where_the_axis_holds_them():
    assert _log_ticks(0.5, 3.0) == [0.5, 1.0, 2.0]
    assert _log_ticks(800.0, 3e5) == [1e3, 1e4, 1e5]
