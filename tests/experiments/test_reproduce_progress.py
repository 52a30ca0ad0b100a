"""reproduce's one count: runs weighted by their cost, so its ETA holds when cheap and
dear studies end at different times (the quick mode's short sensitivity runs last)."""

import pytest

from armtrack.experiments.reproduce import _Tally
from armtrack.scenario import builtin_scenario_path
from armtrack.studies import Sweep


class _Study:
    def __init__(self, n: int, cost: float):
        self.n, self.run_cost = n, cost

    def __len__(self):
        return self.n


def test_a_run_costs_its_simulated_steps_times_its_joints():
    base = str(builtin_scenario_path("planar2_load_change"))
    sw = Sweep.from_dict({"base": base, "controllers": ["pd"]}, base_dir=None)
    assert sw.run_cost == pytest.approx(22.0 / 0.001 * 1 * 2)
    sw = Sweep.from_dict({"base": base, "controllers": ["pd"],
                          "overrides": {"control_dt_s": 0.002, "substeps": 4}}, base_dir=None)
    assert sw.run_cost == pytest.approx(22.0 / 0.002 * 4 * 2)


def test_the_fraction_weighs_each_study_by_its_runs_cost_and_the_count_does_not():
    seen = []
    tally = _Tally(2, {"cheap": _Study(10, 1.0), "dear": _Study(5, 6.0)}, lambda *a: seen.append(a))
    # work: 10 x 1 + 5 x 6 = 40, and 2 rectangle jobs of a mean run (40 / 15) each
    rect = 40 / 15
    total = 40 + 2 * rect
    cheap, dear = tally.study("cheap"), tally.study("dear")
    cheap(10, 0, 10)
    assert seen[-1][:3] == (10, 17, "cheap") and seen[-1][3] == pytest.approx(10 / total)
    dear(2, 0, 5)
    assert seen[-1][:3] == (12, 17, "dear") and seen[-1][3] == pytest.approx(22 / total)
    tally.step()
    assert seen[-1][:3] == (13, 17, "rectangle") and seen[-1][3] == pytest.approx((22 + rect) / total)
    tally.reset_study("dear")  # a store of another version is run afresh: its runs come off both
    dear(5, 0, 5)
    tally.step()
    assert seen[-1][:2] == (17, 17) and seen[-1][3] == pytest.approx(1.0)
