"""Known answers for every claim: a constructed results document in which each of the
paper's claims holds (the paper's own numbers, its orders), then, claim by claim, one
change that makes it fail, and, alternative by alternative, one change that makes it fail
under that alternative alone. Everything runs through :func:`verdicts.judge`, the code the
report uses; a rule or a metric name that cannot see its claim fails here."""

from __future__ import annotations

import copy

import pytest

from armtrack.experiments import claims as C
from armtrack.experiments import verdicts as V
from armtrack.experiments import published
from armtrack.experiments import results as R

PLANNERS = published.PLANNERS
FOUR = published.PAPER_CONTROLLERS
N = C.MIN_DRAWS
SPACINGS = [10.0, 5.0, 1.0]
THR = C.CONVERGENCE_THRESHOLDS_RAD
REC = C.RECOVERY_THRESHOLDS_RAD


def _rect_metrics() -> dict:
    pr = published.rectangle()
    vel = {"cubic": 0.28, "quintic": 0.25, "bspline5": 0.18}
    return {m: {
        "joint1_displacement_change_rad": pr["joint1_displacement_change_rad"][m],
        "joint1_velocity_band_rad_s": vel[m],
        "jerk_squared_integral_total": {"cubic": 30.0, "quintic": 20.0, "bspline5": 10.0}[m],
        "max_jerk_max": {"cubic": 9.0, "quintic": 8.0, "bspline5": 5.0}[m],
        "max_acceleration_jump_rad_s2": 0.0,
        "max_cartesian_error_cm": pr["max_cartesian_error_cm"][m],
        "mean_position_error_rad": [{"cubic": 0.09, "quintic": 0.08, "bspline5": 0.05}[m], 0.01],
        "mean_velocity_error_rad_s": [{"cubic": 0.09, "quintic": 0.08, "bspline5": 0.04}[m], 0.01],
        # read by no claim: any values
        "max_abs_position_error_rad": [0.1, 0.1], "max_abs_velocity_error_rad_s": [0.1, 0.1],
        "max_jerk_rad_s3": [5.0, 5.0], "jerk_squared_integral": [5.0, 5.0], "max_path_error_cm": 0.01,
        "jerk_squared_integral_rectangle_total": 10.0,
    } for m in PLANNERS}


def _cell(**m) -> dict:
    return {"setting": 1, "label": "", "params": {}, "status": "ok", "error": "", "metrics": m}


def _sens_rows() -> dict:
    sp = published.sensitivity()
    w1, w2 = sp["w_init_mean_error_joint1_3_3p3s"]["values"], sp["w_init_mean_error_joint2_5_5p3s"]["values"]
    c1, c2 = sp["c_init_mean_error_fig7b_3_3p3s"]["values"], sp["c_init_mean_error_fig7a_5_5p3s"]["values"]

    def flat(e1, e2):
        return [_cell(e1_mean_3s=a, e2_mean_5s=b, band=1e-5, band_p95=5e-6) for a, b in zip(e1, e2)]

    conv = (0.14, 0.10, 0.07)
    band = (1e-4, 2e-5, 3e-5)
    gw = [_cell(**{f"convergence_time_s@{C.tag(t)}": conv[k] for t in THR}, band=band[k], band_p95=band[k] / 2)
          for k in range(3)]
    gc = [_cell(max_e_1_2s=x) for x in (3e-5, 3e-5, 0.9e-4)]
    return {"w_init": flat(w1, w2), "c_init": flat(c1, c2), "gamma_w": gw, "gamma_c": gc}


def _fric(c) -> dict:
    b = {"afnnc": (2e-6, 2e-6), "rbf": (2e-5, 3e-5), "ntsm": (5e-5, 4e-5), "smc": (5e-5, 3.5e-5)}[c]
    rec = {"afnnc": 0.1, "rbf": 0.5, "ntsm": 1.0, "smc": 1.0}[c]
    m = {"band": max(b), "band_p95": max(b) / 2}
    for j in (1, 2):
        m[f"band.j{j}"], m[f"band_p95.j{j}"] = b[j - 1], b[j - 1] / 2
    for t in REC:
        m[f"recovery_s@{C.tag(t)}"] = m[f"recovery_s@{C.tag(t)}.j1"] = rec
    return m


def _load(c) -> dict:
    t3 = published.table3()[c]
    m = {"jump_5s": t3[0], "jump_17s": t3[1], "steady_state": t3[2]}
    if c in ("afnnc", "rbf"):
        resp = 0.03 if c == "afnnc" else 0.06
        err = 1.5 if c == "afnnc" else 3.0
        m.update(approx_response_5s=resp, approx_response_17s=resp, approx_error_max=err, approx_error_steady=err / 2)
    return m


def paper_world() -> dict:
    """Results in which every claim of the paper holds, in every draw."""
    rect = _rect_metrics()
    draws = {"n": N, "seed": C.MIN_DRAWS, "indices": [0, N], "tuner_seed": 0, "model": {}, "status": {}}
    sens = _sens_rows()
    draws["sensitivity"] = {"rows": {row: [[{"draw": i, "status": "ok", "error": "",
                                             "metrics": copy.deepcopy(c["metrics"])} for i in range(N)]
                                           for c in cells] for row, cells in sens.items()}}
    for exp, f in (("friction_step", _fric), ("load_change", _load)):
        draws[exp] = {"runs": {c: [{"draw": i, "status": "ok", "error": "", "metrics": f(c)} for i in range(N)]
                               for c in FOUR}}
    return _document(rect, sens, draws)


def _document(rect, sens, draws) -> dict:
    """A complete results.json document around the numbers the claims read (the rest is
    filler no claim reads)."""
    line = {"fraction": 1.0, "stop": None, "tool_rpy_rad": [0.0] * 3, "duration_s": 1.0, "segment_durations_s": [],
            "max_path_error_cm": 0.0, "max_sample_error_m": 0.0, "max_orientation_error_rad": 0.0, "max_jerk": [],
            "jerk_squared_integral": [], "n_samples": 1, "jerk_squared_integral_total": 0.0}
    settings = {"quick": False, "seed": 0, "spacings_cm": SPACINGS, "rectangle_spacing_cm": 5.0, "ik_grid_cm": 0.1,
                "sensitivity_duration_s": 20.0, "friction_duration_s": 20.0, "load_events_s": [5.0, 17.0],
                "load_duration_s": 22.0, "load_steady_window_s": [13.0, 17.0], "draws": N, "draw_seed": 1000,
                "tuned_gains": "package:tuned_gains.toml", "base_overrides": {}, "arms": False}

    def shared(f):
        return {"runs": {c: {"status": "ok", "error": "", "metrics": f(c)} for c in FOUR}, "primary": "band",
                "gains": {}, "afnnc": {}, "control_dt_s": 1e-3, "duration_s": 20.0, "events": []}

    return {
        "schema": R.SCHEMA, "armtrack_version": "0", "quick": False, "seed": 0, "settings": settings, "paper": {},
        "failures": [], "limits_exceeded": [],
        "rectangle": {"robot": "ur5", "spacing_cm": 5.0, "n_waypoints": 2, "max_waypoint_step_rad": 0.1,
                      "n_samples": 200, "t_window_s": [2.0, 10.0], "joint1_window_s": [2.0, 3.0], "ik_grid_cm": 0.1,
                      "methods": copy.deepcopy(rect), "cartesian_line": line},
        "spacing_study": {"spacings_cm": SPACINGS, "ranking": [["bspline5", "quintic", "cubic"]] * 3,
                          "max_cartesian_error_cm": {m: [rect[m]["max_cartesian_error_cm"]] * 3 for m in PLANNERS},
                          "max_abs_mean_position_error_rad": {}, "max_abs_mean_velocity_error_rad_s": {},
                          "n_waypoints": [2] * 3, "paper_magnitude_spacing_cm": {}},
        "rectangle_branches": {b: {f"{sp:g}": copy.deepcopy(rect) for sp in SPACINGS} for b in C.IK_BRANCHES},
        "ik_branches": {},
        "table1_consistency": {"implied_max_cartesian_error_cm": {m: 3.0 for m in PLANNERS},
                               "implied_if_degrees_cm": {m: 0.05 for m in PLANNERS},
                               "paper_max_cartesian_error_cm": {m: 0.03 for m in PLANNERS}, "ratio": {}, "rule": ""},
        "sensitivity": {"base": {}, "rows": sens, "base_note": ""},
        "friction_step": shared(_fric),
        "load_change": shared(_load),
        "tuned": {"source": "", "placeholder": False, "seed": 0, "meta": {}, "gains": {}, "definition_check": {}},
        "draws": draws,
    }


def _judged(d) -> dict:
    return {r.id: r for r in V.judge(R.load(d))}


# ----------------------------------------------------------------------------- mutations
def _rect_all(d, planner, key, value):
    for b in d["rectangle_branches"].values():
        for by in b.values():
            by[planner][key] = value


def _rect_alt(d, branch, spacing, planner, key, value):
    d["rectangle_branches"][branch][f"{spacing:g}"][planner][key] = value


def _sens(d, row, k, key, value, share=1.0):
    """Set one metric of setting k + 1 in the first ``share`` of the draws (all: and on the
    nominal plant too)."""
    if share == 1.0:
        d["sensitivity"]["rows"][row][k]["metrics"][key] = value
    draws = d["draws"]["sensitivity"]["rows"][row][k]
    for r in draws[: round(share * len(draws))]:
        r["metrics"][key] = value


def _draws(d, exp, c, updates, share=1.0):
    """Set ``updates`` in the first ``share`` of the draws of controller ``c``."""
    runs = d["draws"][exp]["runs"][c]
    for r in runs[: round(share * len(runs))]:
        r["metrics"].update(updates)


def _fric_band(d, c, j, value, stat="both"):
    keys = {"both": ("band", "band_p95"), "max": ("band",), "p95": ("band_p95",)}[stat]
    _draws(d, "friction_step", c, {f"{k}.j{j}": value for k in keys} | {k: value for k in keys})


#: claim id -> a change that makes it fail under every alternative
FAILS = {
    "plan_joint1_change": lambda d: _rect_all(d, "bspline5", "joint1_displacement_change_rad", 0.25),
    "plan_joint1_velocity": lambda d: _rect_all(d, "quintic", "joint1_velocity_band_rad_s", 0.29),
    "plan_smoothest": lambda d: _rect_all(d, "bspline5", "max_acceleration_jump_rad_s2", 1.0),
    "plan_min_cartesian": lambda d: _rect_all(d, "bspline5", "max_cartesian_error_cm", 0.03),
    "plan_cartesian_values": lambda d: _rect_all(d, "cubic", "max_cartesian_error_cm", 1.0),
    "plan_degree": lambda d: _rect_all(d, "quintic", "max_cartesian_error_cm", 0.04),
    "plan_mean_errors": lambda d: _rect_all(d, "bspline5", "mean_velocity_error_rad_s", [0.1, 0.0]),
    "plan_table1_bounds": lambda d: _rect_all(d, "bspline5", "mean_position_error_rad", [0.5, 0.0]),
    "sens_w_init": lambda d: [_sens(d, "w_init", 0, k, v) for k, v in
                              (("e1_mean_3s", 1e-4), ("band", 1e-3), ("band_p95", 1e-3))],
    "sens_c_init": lambda d: [_sens(d, "c_init", 0, k, v) for k, v in
                              (("e1_mean_3s", 1e-4), ("band", 1e-3), ("band_p95", 1e-3))],
    "sens_gamma_w": lambda d: [_sens(d, "gamma_w", 2, f"convergence_time_s@{C.tag(t)}", 0.2) for t in THR],
    "sens_gamma_w_values": lambda d: [_sens(d, "gamma_w", 0, f"convergence_time_s@{C.tag(t)}", 1.0) for t in THR],
    "sens_gamma_w_too_large": lambda d: [_sens(d, "gamma_w", 2, k, 1e-5) for k in ("band", "band_p95")],
    "sens_gamma_c": lambda d: _sens(d, "gamma_c", 0, "max_e_1_2s", 1e-4),
    "sens_gamma_c_value": lambda d: _sens(d, "gamma_c", 2, "max_e_1_2s", 1e-3),
    "fric_afnnc_smallest": lambda d: _fric_band(d, "afnnc", 1, 3e-5),
    "fric_afnnc_band": lambda d: _fric_band(d, "afnnc", 2, 1e-5),
    "fric_order": lambda d: _fric_band(d, "ntsm", 2, 1e-6),
    "fric_afnnc_faster_than_rbf": lambda d: _draws(d, "friction_step", "afnnc", {
        f"recovery_s@{C.tag(t)}.j1": None for t in REC}),  # never recovered in the window
    "load_table3": lambda d: _draws(d, "load_change", "afnnc", {"steady_state": 1e-3}),
    "load_afnnc_values": lambda d: _draws(d, "load_change", "afnnc", {"jump_5s": 1e-6}),
    "fnn_response": lambda d: _draws(d, "load_change", "afnnc", {"approx_response_17s": 0.2}),
    "fnn_faster_than_rbf": lambda d: _draws(d, "load_change", "rbf", {"approx_response_5s": 0.01}),
    "fnn_fits_better": lambda d: _draws(d, "load_change", "afnnc", {"approx_error_max": 4.0,
                                                                    "approx_error_steady": 4.0}),
    "fnn_error_range": lambda d: _draws(d, "load_change", "afnnc", {"approx_error_max": 16.4,
                                                                    "approx_error_steady": 16.4}),
    "ext_table3_order_jump_5s": lambda d: _draws(d, "load_change", "ntsm", {"jump_5s": 1e-5}),
    "ext_table3_order_jump_17s": lambda d: _draws(d, "load_change", "ntsm", {"jump_17s": 1e-5}),
    "ext_table3_order_steady_state": lambda d: _draws(d, "load_change", "smc", {"steady_state": 1e-6}),
}

#: (claim id, a change that makes it fail under one alternative only, the label that fails)
ONE_ALTERNATIVE = [
    ("plan_joint1_velocity", lambda d: _rect_all(d, "cubic", "joint1_velocity_band_rad_s", 0.35), "bounds strict"),
    ("plan_table1_bounds", lambda d: _rect_all(d, "bspline5", "mean_position_error_rad", [0.15, 0.0]),
     "bounds strict"),
    ("plan_min_cartesian", lambda d: _rect_alt(d, "elbow-down", 1.0, "bspline5", "max_cartesian_error_cm", 1.0),
     "elbow-down, 1 cm spacing"),
    ("sens_w_init", lambda d: _sens(d, "w_init", 1, "band_p95", 1e-3), "settings compared by band p95"),
    ("sens_w_init", lambda d: _sens(d, "w_init", 1, "band", 1e-3), "settings compared by band"),
    ("sens_w_init", lambda d: _sens(d, "w_init", 1, "e2_mean_5s", 1e-4), "settings compared by window means"),
    ("sens_gamma_w", lambda d: _sens(d, "gamma_w", 2, f"convergence_time_s@{C.tag(THR[0])}", 0.2),
     f"threshold {C.tag(THR[0])} rad"),
    ("sens_gamma_w", lambda d: _sens(d, "gamma_w", 2, "band_p95", 1e-3), "band = p95"),
    ("fric_afnnc_smallest", lambda d: _fric_band(d, "afnnc", 1, 3e-5, "p95"), "band = p95"),
    ("fric_afnnc_smallest", lambda d: _fric_band(d, "afnnc", 1, 3e-5, "max"), "band = max"),
    ("fric_afnnc_band", lambda d: _fric_band(d, "afnnc", 1, 3e-6, "p95"), "band = p95, bounds strict"),
    ("fric_afnnc_faster_than_rbf", lambda d: _draws(d, "friction_step", "afnnc", {
        f"recovery_s@{C.tag(REC[0])}.j1": 0.9}), f"recovery within {C.tag(REC[0])} rad"),
    ("fnn_fits_better", lambda d: _draws(d, "load_change", "afnnc", {"approx_error_steady": 2.0}),
     "|F − F̂| steady state"),
    ("fnn_error_range", lambda d: _draws(d, "load_change", "afnnc", {"approx_error_max": 3.0}),
     "|F − F̂| from 1 s, bounds strict"),
]


def test_every_claim_has_a_known_answer():
    assert set(FAILS) == {c.id for c in C.CLAIMS}


def test_every_claim_holds_in_the_papers_world():
    got = _judged(paper_world())
    for cid, r in got.items():
        assert r.decision.verdict == C.CONFIRMED, (cid, r.decision.flips)
        assert r.verdict == (C.CANNOT_FAIL if r.cannot_fail else C.CONFIRMED)
    assert V.count(list(got.values()))["confirmed"] == sum(c.kind == C.PAPER and not c.cannot_fail
                                                          for c in C.CLAIMS)


@pytest.mark.parametrize("cid", sorted(FAILS))
def test_each_claim_fails_on_its_planted_opposite(cid):
    d = paper_world()
    FAILS[cid](d)
    got = _judged(d)
    assert got[cid].decision.verdict == C.NOT_CONFIRMED, got[cid].decision.flips
    others = [k for k, r in got.items() if k != cid and r.decision.verdict != C.CONFIRMED]
    # the change touches its own claim; a claim sharing its numbers may move too, never all
    assert len(others) < 4, others


@pytest.mark.parametrize("cid,change,label", ONE_ALTERNATIVE, ids=[f"{c}:{lab}" for c, _, lab in ONE_ALTERNATIVE])
def test_each_alternative_reads_its_own_number(cid, change, label):
    d = paper_world()
    change(d)
    dec = _judged(d)[cid].decision
    assert dec.verdict == C.INCONCLUSIVE, dec.flips
    failing = [o.label for o in dec.outcomes if o.reading == C.FAILS]
    # it fails exactly under the alternatives that hold the changed choice
    assert failing and all(label in f for f in failing), failing
    assert all(o.reading == C.HOLDS for o in dec.outcomes if label not in o.label), dec.flips
    assert label in dec.flips.split(", fails under ")[1]


def test_shares_carry_their_exact_interval_and_the_rule_needs_36_draws():
    from scipy.stats import beta

    assert V.share_interval(36, 36)[0] == pytest.approx(0.025 ** (1 / 36))
    lo, hi = V.share_interval(19, 20)
    assert lo == pytest.approx(beta.ppf(0.025, 19, 2)) and hi == pytest.approx(beta.ppf(0.975, 20, 1))
    assert V.share_interval(36, 36)[0] >= C.SHARE_CONFIRMED > V.share_interval(35, 35)[0]
    # a claim true in 35 of 36 draws is not confirmed: its interval starts below 0.90
    d = paper_world()
    _draws(d, "friction_step", "afnnc", {"band.j1": 3e-5, "band_p95.j1": 3e-5}, share=1 / N)
    dec = _judged(d)["fric_afnnc_smallest"].decision
    assert dec.verdict == C.INCONCLUSIVE
    assert all(o.k == N - 1 and o.n == N and o.reading == C.UNDECIDED for o in dec.outcomes)
    # with 20 draws nothing can be confirmed (20 of 20: [0.83, 1])
    d = paper_world()
    d["draws"]["n"] = 20
    for exp in ("friction_step", "load_change"):
        for c in FOUR:
            d["draws"][exp]["runs"][c] = d["draws"][exp]["runs"][c][:20]
    got = _judged(d)
    assert all(got[c.id].decision.verdict == C.INCONCLUSIVE for c in C.CLAIMS if c.experiment in C.DRAWN)


def test_failed_draws_are_left_out_of_the_share():
    d = paper_world()
    for r in d["draws"]["friction_step"]["runs"]["rbf"][:3]:
        r["status"] = "diverged"
    o = _judged(d)["fric_afnnc_smallest"].decision.outcomes[0]
    assert (o.k, o.n) == (N - 3, N - 3)


def test_numbers_over_draws_carry_the_medians_interval():
    d = paper_world()
    for i, r in enumerate(d["draws"]["load_change"]["runs"]["afnnc"]):
        r["metrics"]["jump_5s"] = 1e-4 * (1 + i)
    nums = {x.label: x for x in _judged(d)["load_afnnc_values"].decision.numbers}
    x = nums["AFNNC jump error at the first load jump [rad]"]
    assert x.n == N and x.ours == pytest.approx(1e-4 * 18.5)
    # order statistics 12 and 25 (1-based) of 36 bracket the median at >= 95 %
    assert (x.median_low, x.median_high) == (pytest.approx(1e-4 * 12), pytest.approx(1e-4 * 25))


def test_recovery_window_ends_before_the_references_next_velocity_reversal():
    """Read off the shipped friction-step reference: no joint's velocity changes sign in
    [step, step + W), with a margin for the draws' ±0.05 rad waypoints."""
    import numpy as np

    from armtrack.scenario import builtin_scenario_path
    from armtrack.scenario.core import load_scenario

    ref = load_scenario(builtin_scenario_path("planar2_friction_step")).reference
    t = np.arange(C.FRICTION_STEP_S - 1.0, ref.tf, 1e-3)
    v = ref(t, 1)
    flips = t[1:][np.any(np.signbit(v[1:]) != np.signbit(v[:-1]), axis=1)]
    after = flips[flips > C.FRICTION_STEP_S]
    assert after.size and after[0] > C.FRICTION_STEP_S + C.RECOVERY_WINDOW_S + 0.2, after[:3]
    assert C.recovery_window_s(13.0) == pytest.approx(3.0)
