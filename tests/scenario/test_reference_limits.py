"""A scenario whose reference leaves the robot's position limits is refused before it runs,
unless it says ``allow_limit_violation = true``; then the result and the run record say
``reference_outside_limits``. Every shipped scenario stays inside."""

import tomllib
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from armtrack import robots
from armtrack.scenario import ScenarioError, builtin_scenario_path, load_scenario, parse_scenario, resolve
from armtrack.sim import SimResult

ROOT = Path(__file__).resolve().parents[2]
PUMA = robots.load("puma560")


def puma_dipping(duration_s: float = 0.05, **extra) -> dict:
    """The shipped PUMA 560 scenario with joint 2 at -0.7 rad twice between 0.2 rad: each
    waypoint is inside [-0.7854, 3.927] but the bspline5 dips to -0.938 rad at t ≈ 4.97 s."""
    d = tomllib.loads(builtin_scenario_path("puma560_tracking").read_text())
    W = np.array(d["reference"]["waypoints"])
    W[1:5, 1] = [0.2, -0.7, -0.7, 0.2]
    d["reference"]["waypoints"] = W.tolist()
    d["duration_s"] = duration_s
    d["events"] = []
    d["metrics"] = {}
    d["initial"] = {}  # start on the reference: a short run then stays within every limit
    d.update(extra)
    return d


def test_the_dipping_reference_is_really_outside():
    d = puma_dipping()
    assert np.all(np.array(d["reference"]["waypoints"])[:, 1] >= PUMA.position_lower[1])
    sc = resolve(parse_scenario(d | {"allow_limit_violation": True}))
    q = sc.reference.sample(0.0005).q[:, 1]  # the sampled curve confirms the exact check
    assert q.min() < -0.93 and PUMA.position_lower[1] == pytest.approx(-0.785398, abs=1e-6)


def test_a_reference_outside_the_limits_is_refused_naming_joint_time_value_and_limit(tmp_path):
    with pytest.raises(ScenarioError) as info:
        resolve(parse_scenario(puma_dipping()))
    msg = str(info.value)
    for part in ("reference: joint 2 (joint2)", "-0.937944 rad", "t = 4.96", "-0.785398", "below the lower limit",
                 "allow_limit_violation = true", "add waypoints"):
        assert part in msg, (part, msg)
    assert "--" not in msg


def test_allowed_it_runs_and_the_result_says_so(tmp_path):
    sc = resolve(parse_scenario(puma_dipping(allow_limit_violation=True)))
    assert sc.reference_outside_limits
    result = sc.run()
    assert result.info["reference_outside_limits"] is True
    assert result.status.value == "ok"  # not a new status: the run itself went fine
    result.save(tmp_path / "r.npz")
    assert SimResult.load(tmp_path / "r.npz").info["reference_outside_limits"] is True
    # written back, the scenario re-runs the same way
    again = resolve(parse_scenario(sc.resolved_dict()))
    assert again.reference_outside_limits and again.model.allow_limit_violation


def test_a_scenario_inside_says_false_and_keeps_its_resolved_form():
    sc = load_scenario(builtin_scenario_path("planar2_load_change"))
    assert not sc.reference_outside_limits
    # the key is written back only when set, so every other scenario (and sweep hash) is unchanged
    assert "allow_limit_violation" not in sc.resolved_dict()


@pytest.mark.parametrize("path", sorted((ROOT / "examples").glob("*.toml")) + sorted(
    (ROOT / "src/armtrack/scenario/examples").glob("*.toml")), ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_scenario_reference_stays_inside(path):
    d = tomllib.loads(path.read_text())
    if path.name.startswith("tune_"):  # a tune file: its base (or sweep) is resolved when it loads
        from armtrack.studies.tunefile import TuneSpec

        TuneSpec.from_toml(path)
        return
    if "base" in d:  # a sweep: its base and grid are resolved (and so checked) when it loads
        from armtrack.studies import Sweep

        Sweep.from_toml(path)
        return
    assert "allow_limit_violation" not in d
    assert not load_scenario(path).reference_outside_limits


def test_a_sweep_refuses_such_a_base_and_records_the_flag_when_allowed(tmp_path):
    from armtrack.studies import Sweep, SweepError, load_results, run

    with pytest.raises(SweepError, match=r"base: reference: joint 2 \(joint2\)"):
        Sweep.from_dict({"base": puma_dipping(), "controllers": ["pd"]})
    sweep = Sweep.from_dict({"base": puma_dipping(0.01, allow_limit_violation=True), "controllers": ["pd", "smc"]})
    with ThreadPoolExecutor(1) as ex:
        summary = run(sweep, tmp_path / "s", ex)
    assert summary["done"] == 2
    res = load_results(tmp_path / "s")
    assert [r.reference_outside_limits for r in res] == [True, True]
    assert [r.status for r in res] == ["ok", "ok"]
