"""Sweep files: validation, grid semantics, Monte Carlo draws, run identity."""

import copy
import math
import tomllib

import numpy as np
import pytest
from conftest import grid_sweep, mc_sweep, short_base
from scipy import stats

from armtrack.scenario import parse_scenario, resolve
from armtrack.studies import Sweep, SweepError
from armtrack.studies.sweep import Distribution, _draw_numbers


# ------------------------------------------------------------------ validation
@pytest.mark.parametrize("mutate, msg", [
    (lambda d: d.update(grids={}), "grids: unknown key (did you mean 'grid'?)"),
    (lambda d: d.update(grid={}), "grid: empty"),
    (lambda d: d.update(grid={"mode": "product"}), "grid: empty"),
    (lambda d: d["grid"].update({"gains.lam": []}), 'grid."gains.lam": must be a non-empty list'),
    (lambda d: d["grid"].update({"controller.lam": [1.0]}), 'grid."controller.lam": lam is a shared gain; write "gains.lam"'),
    (lambda d: d["grid"].update({"controller.gamma_q": [1.0]}), "no controller of ['afnnc', 'smc'] has a parameter 'gamma_q'"),
    (lambda d: d["grid"].update({"controller.gamma_w": [1e4, -1.0]}), 'grid."controller.gamma_w"[1]: controller.gamma_w'),
    (lambda d: d["grid"].update({"mode": "zip", "gains.lam": [30.0, 40.0, 50.0]}), 'grid: mode = "zip" needs lists of one length'),
    (lambda d: d["grid"].update({"mode": "diagonal"}), "grid.mode: must be 'product' or 'zip', got 'diagonal'"),
    (lambda d: d.update(controllers=["afnnc", "lqr"]), "controllers[1]: unknown controller 'lqr'"),
    (lambda d: d.update(controllers=[]), "controllers: must be a non-empty list"),
    (lambda d: d.pop("base"), "base: required key is missing"),
    (lambda d: d.update(base="no_such_scenario.toml"), "base: scenario file 'no_such_scenario.toml' does not exist"),
    (lambda d: d["base"].update(duration_s=-1.0), "base: duration_s: must be > 0"),
    (lambda d: d.update(metrics={"e1": {"kind": "mean_error"}}), "metrics.e1.kind: unknown metric kind 'mean_error' (did you mean 'mean_abs_error'?); valid: "),
    (lambda d: d.update(metrics={"j": {"kind": "jump_error"}}), "metrics.j: kind 'jump_error' needs event_s"),
    (lambda d: d.update(metrics={"j": {"kind": "band", "event_s": 1.0}}), "metrics.j: event_s does not apply to kind 'band'"),
    (lambda d: d.update(metrics={"e": {"kind": "band", "window_s": [0.3, 0.1]}}), "metrics.e: window_s must be [start, end]"),
    (lambda d: d.update(metrics={"e": {"kind": "band", "colour": 1}}), "metrics.e.colour: unknown key"),
    (lambda d: d.update(metrics={"primary": "e2", "e": {"kind": "band"}}), "metrics.primary: 'e2' is not one of the named metrics"),
    (lambda d: d.update(metrics={"band_window": [0, 1]}), "metrics.band_window: unknown key"),
])
def test_bad_grid_sweeps(mutate, msg):
    d = grid_sweep()
    mutate(d)
    with pytest.raises(SweepError) as ei:
        Sweep.from_dict(d)
    assert msg in str(ei.value)


@pytest.mark.parametrize("mutate, msg", [
    (lambda mc: mc.update(samples=0), "monte_carlo.samples: must be >= 1, got 0"),
    (lambda mc: mc["coulomb_friction"].update(std=-0.1), "monte_carlo.coulomb_friction.std: must be >= 0, got -0.1"),
    (lambda mc: mc["link_mass"].update(low=0.3), "monte_carlo.link_mass: high must be > low"),
    (lambda mc: mc["link_mass"].update(low=-1.5), "monte_carlo.link_mass.low: a relative draw below -1 gives a negative value"),
    (lambda mc: mc["link_mass"].update(joints=[3]), "monte_carlo.link_mass.joints: joint 3 does not exist"),
    (lambda mc: mc["payload"].update(low=-1.0), "monte_carlo.payload.low: must be >= 0 for apply = 'absolute'"),
    (lambda mc: mc["com_offset"].update(apply="relative"), "monte_carlo.com_offset.apply: a centre-of-mass offset is absolute"),
    (lambda mc: mc.update(friction={"low": 0, "high": 1}), "monte_carlo.friction: unknown key"),
    (lambda mc: mc["link_mass"].update(dist="beta"), "monte_carlo.link_mass.dist: unknown distribution 'beta'; valid: uniform, normal, lognormal"),
    (lambda mc: mc["disturbance_amplitude"].pop("sigma"), "monte_carlo.disturbance_amplitude: lognormal needs sigma"),
    (lambda mc: mc.update(samples=2.5), "monte_carlo.samples: must be a valid integer"),
])
def test_bad_monte_carlo(mutate, msg):
    d = mc_sweep()
    mutate(d["monte_carlo"])
    with pytest.raises(SweepError) as ei:
        Sweep.from_dict(d)
    assert msg in str(ei.value)


def test_from_toml_errors(tmp_path):
    with pytest.raises(SweepError, match="does not exist"):
        Sweep.from_toml(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("base = [")
    with pytest.raises(SweepError, match="not valid TOML"):
        Sweep.from_toml(bad)
    # a base path is relative to the sweep file
    sub = tmp_path / "sub"
    sub.mkdir()
    import tomli_w

    (sub / "scen.toml").write_text(tomli_w.dumps(short_base()))
    (sub / "sweep.toml").write_text('base = "scen.toml"\ncontrollers = ["pd"]\n')
    s = Sweep.from_toml(sub / "sweep.toml")
    assert len(s) == 1 and s.controllers == ("pd",)


# ------------------------------------------------------------------ grid
def test_grid_product_and_missing_keys():
    s = Sweep.from_dict(grid_sweep())
    # afnnc has gamma_w: 2 x 2; smc lacks it, so it runs once per lam
    assert len(s.grid_points("afnnc")) == 4 and len(s.grid_points("smc")) == 2
    assert len(s) == 6
    runs = list(s.runs())
    assert len({r.run_id for r in runs}) == 6
    smc = [r for r in runs if r.controller == "smc"]
    assert [r.params["gains.lam"] for r in smc] == [30.0, 50.0]
    assert all("controller.gamma_w" not in r.params for r in smc)
    afnnc = [r for r in runs if r.controller == "afnnc"]
    assert {(r.params["controller.gamma_w"], r.scenario_dict["controller"]["gamma_w"]) for r in afnnc} == {(1e4, 1e4), (1e5, 1e5)}
    assert {r.scenario_dict["gains"]["lam"] for r in afnnc} == {30.0, 50.0}


def test_grid_zip_dedupes_for_controllers_without_a_key():
    s = Sweep.from_dict(grid_sweep(grid={"mode": "zip", "controller.gamma_w": [1e4, 1e5, 1e6], "gains.lam": [30.0, 30.0, 50.0]}))
    assert [p["controller.gamma_w"] for p in s.grid_points("afnnc")] == [1e4, 1e5, 1e6]
    assert s.grid_points("smc") == [{"gains.lam": 30.0}, {"gains.lam": 50.0}]


def test_repeated_values_are_distinct_runs():
    s = Sweep.from_dict(grid_sweep(controllers=["pd"], grid={"plant.friction_coefficient": [1.0, 1.0]}))
    runs = list(s.runs())
    assert len(runs) == 2 and runs[0].run_id != runs[1].run_id
    assert runs[0].scenario_dict["plant"] == runs[1].scenario_dict["plant"]


def test_sweep_hash_and_ids_are_stable():
    a, b = Sweep.from_dict(mc_sweep()), Sweep.from_dict(mc_sweep())
    assert a.hash == b.hash
    assert [r.run_id for r in a.runs()] == [r.run_id for r in b.runs()]
    c = Sweep.from_dict(mc_sweep(samples=5))
    assert c.hash != a.hash
    # the sweep rebuilt from its normalized form (as the store keeps it) gives the same runs
    r = Sweep.from_normalized(a.normalized())
    assert r.hash == a.hash and [x.run_id for x in r.runs()] == [x.run_id for x in a.runs()]


# ------------------------------------------------------------------ draws
def test_draw_depends_only_on_seed_and_index():
    s = Sweep.from_dict(mc_sweep(samples=6))
    d3 = s.draw(3)
    again = Sweep.from_dict(mc_sweep(samples=50)).draw(3)  # another sample count
    for k in d3:
        np.testing.assert_array_equal(d3[k], again[k])
    # removing one distribution does not change the others' draws
    d = mc_sweep(samples=6)
    del d["monte_carlo"]["coulomb_friction"]
    other = Sweep.from_dict(d).draw(3)
    np.testing.assert_array_equal(other["link_mass"], d3["link_mass"])
    assert not np.array_equal(s.draw(4)["link_mass"], d3["link_mass"])
    # the draw index pairs the controllers: same plant for afnnc and smc
    runs = [r for r in s.runs() if r.draw_index == 2]
    assert [r.controller for r in runs] == ["afnnc", "smc"]
    assert runs[0].scenario_dict["plant"] == runs[1].scenario_dict["plant"]
    assert runs[0].scenario_dict["initial"] == runs[1].scenario_dict["initial"]


def test_draw_numbers_against_scipy():
    rng = lambda: np.random.default_rng(5)  # noqa: E731
    u = rng().random(4000)
    # uniform: the inverse CDF of U(low, high)
    x = _draw_numbers(Distribution(dist="uniform", low=-0.2, high=0.3), rng(), 4000)
    np.testing.assert_allclose(x, stats.uniform(-0.2, 0.5).ppf(u), rtol=1e-14)
    # truncated normal: scipy's truncnorm with the same uniforms
    x = _draw_numbers(Distribution(dist="normal", mean=0.1, std=0.2, low=-0.2, high=0.3), rng(), 4000)
    ref = stats.truncnorm((-0.2 - 0.1) / 0.2, (0.3 - 0.1) / 0.2, loc=0.1, scale=0.2).ppf(u)
    np.testing.assert_allclose(x, ref, rtol=1e-10, atol=1e-12)
    assert x.min() >= -0.2 and x.max() <= 0.3
    # log-normal: scipy's lognorm (s = sigma, scale = exp(mu)), a KS test and exact quantiles
    x = _draw_numbers(Distribution(dist="lognormal", mu=0.05, sigma=0.3), rng(), 4000)
    law = stats.lognorm(s=0.3, scale=math.exp(0.05))
    np.testing.assert_allclose(x, law.ppf(u), rtol=1e-10)
    assert stats.kstest(x, law.cdf).pvalue > 0.01
    # zero spread: the mean, clipped to the bounds
    x = _draw_numbers(Distribution(dist="normal", mean=2.0, std=0.0, high=1.0), rng(), 3)
    np.testing.assert_array_equal(x, [1.0, 1.0, 1.0])


def test_drawn_plant_is_applied_and_reruns():
    s = Sweep.from_dict(mc_sweep(samples=3))
    spec = s.spec("afnnc", 0, 1)
    drawn = s.draw(1)
    d = spec.scenario_dict
    nominal = short_base()
    np.testing.assert_allclose(d["plant"]["model_error"]["link_mass_scale"], 1.0 + drawn["link_mass"])
    np.testing.assert_allclose(d["plant"]["coulomb_nm"], np.multiply(nominal["plant"]["coulomb_nm"], 1.0 + drawn["coulomb_friction"]))
    np.testing.assert_allclose(d["plant"]["disturbance_amplitude_nm"],
                               np.multiply(nominal["plant"]["disturbance_amplitude_nm"], drawn["disturbance_amplitude"]))
    p = float(drawn["payload"][0])
    assert d["plant"]["payload_mass_kg"] == p
    # the payload step 2 -> 3 kg scales with the drawn payload
    assert d["events"][0]["value"] == pytest.approx(3.0 * p / 2.0)
    off = np.asarray(d["plant"]["model_error"]["com_offset_m"])
    assert np.all(off[:, [0, 2]] == 0) and np.all(np.abs(off[:, 1]) <= 0.01)
    # viscous friction is not drawn: nominal
    assert d["plant"]["viscous_nms"] == nominal["plant"]["viscous_nms"]
    sc = resolve(parse_scenario(d))
    qd0 = sc.reference(0.0)
    np.testing.assert_allclose(sc.q0 - qd0, np.multiply([0.05, -0.05], 1.0 + drawn["initial_error"]), atol=1e-15)
    # written as TOML and read back, the drawn plant is the same scenario
    again = resolve(parse_scenario(tomllib.loads(sc.to_toml())))
    np.testing.assert_array_equal(again.run().e, sc.run().e)
    assert spec.run_id == s.spec("afnnc", 0, 1).run_id


def test_selected_joints_keep_nominal_elsewhere():
    d = mc_sweep(samples=2)
    d["monte_carlo"] = {"samples": 2, "seed": 1, "viscous_friction": {"low": 0.1, "high": 0.5, "joints": [2]}}
    s = Sweep.from_dict(d)
    v = s.spec("smc", 0, 0).scenario_dict["plant"]["viscous_nms"]
    assert v[0] == short_base()["plant"]["viscous_nms"][0] and v[1] != short_base()["plant"]["viscous_nms"][1]


def test_disturbance_phase_and_reference_waypoints_are_drawn_offsets():
    d = mc_sweep(samples=3)
    d["monte_carlo"]["disturbance_phase"] = {"low": 0.0, "high": 2 * math.pi, "apply": "absolute"}
    d["monte_carlo"]["reference_waypoints"] = {"low": -0.05, "high": 0.05, "apply": "absolute"}
    s = Sweep.from_dict(d)
    drawn = s.draw(2)
    nominal = short_base()
    sd = s.spec("afnnc", 0, 2).scenario_dict
    np.testing.assert_allclose(sd["plant"]["disturbance_phase_rad"],
                               np.add(nominal["plant"]["disturbance_phase_rad"], drawn["disturbance_phase"]))
    w0 = np.asarray(nominal["reference"]["waypoints"])
    w = np.asarray(sd["reference"]["waypoints"])
    dx = drawn["reference_waypoints"].reshape(w0.shape)
    np.testing.assert_array_equal(w[[0, -1]], w0[[0, -1]])  # q(0) and the end stay
    np.testing.assert_allclose(w[1:-1], w0[1:-1] + dx[1:-1])
    assert np.all(np.abs(dx) <= 0.05) and np.any(dx[1:-1] != 0)
    # the same draw for every controller (paired), other parameters' draws unchanged
    assert s.spec("smc", 0, 2).scenario_dict["reference"]["waypoints"] == sd["reference"]["waypoints"]
    np.testing.assert_array_equal(Sweep.from_dict(mc_sweep(samples=3)).draw(2)["link_mass"], drawn["link_mass"])
    # the drawn scenario resolves and starts at the drawn offset from the (unmoved) first waypoint
    sc = resolve(parse_scenario(sd))
    np.testing.assert_allclose(sc.reference(0.0), w0[0])
    for key in ("disturbance_phase", "reference_waypoints"):
        bad = mc_sweep(samples=1)
        bad["monte_carlo"][key] = {"low": 0.0, "high": 0.1}
        with pytest.raises(SweepError, match=f"monte_carlo.{key}.apply: .* offset"):
            Sweep.from_dict(bad)
