"""The claims' table decided on results the pipeline produced (the shared ``--quick``
report): the counting, the decision rule re-implemented here, shares recomputed from the
draws, rules that flip when their numbers do, texts generated from the constants, and the
``cannot_fail`` reasons backed by a computation."""

import copy
import json

import numpy as np
import pytest

from armtrack._json import json_ready

from armtrack import control
from armtrack.experiments import claims as C
from armtrack.experiments import verdicts as V
from armtrack.experiments import published
from armtrack.experiments import results as R


@pytest.fixture(scope="module")
def d(quick_report):
    return json.loads((quick_report / "results.json").read_text(encoding="utf-8"))


def _by_id(claims):
    return {c["id"]: c for c in claims}


def _rejudge(d):
    return _by_id(V.as_dicts(V.judge(R.load(d))))


def test_each_paper_claim_once_extensions_apart_and_the_count(d):
    ids = [c["id"] for c in d["claims"]]
    assert len(ids) == len(set(ids)) == len(C.CLAIMS)
    paper = [c for c in d["claims"] if c["kind"] == C.PAPER]
    ext = [c for c in d["claims"] if c["kind"] == C.EXTENSION]
    assert len(paper) == d["count"]["n"] == 25 and ext
    assert sum(d["count"][v] for v in C.VERDICTS) == d["count"]["n"]
    # the claims the earlier report did not judge are in, Table 3 judged as its text claims
    for cid in ("plan_joint1_velocity", "plan_joint1_change", "plan_table1_bounds", "fric_afnnc_faster_than_rbf",
                "fnn_faster_than_rbf", "load_table3", "sens_gamma_w_too_large", "sens_gamma_w_values",
                "sens_gamma_c_value", "fnn_fits_better", "fnn_error_range"):
        assert cid in ids
    assert all(c["id"].startswith("ext_table3_order_") for c in ext)
    # every claim states the paper's words, a section, a rule and how it was decided
    for c in d["claims"]:
        assert c["words"] and c["section"] and c["rule"] and c["decision"]["basis"]
        assert c["verdict"] in C.VERDICTS


def test_results_json_is_the_serialisation_of_the_typed_results(d):
    from armtrack.report.reproduction import results_json

    typed = R.load(d)
    again = json.loads(results_json(json_ready(V.as_dicts(V.judge(typed)))))
    assert _by_id(again) == _by_id(d["claims"])
    assert all(isinstance(r, V.ClaimResult) and isinstance(r.decision, V.Decision) for r in typed.claims)
    assert all(isinstance(o, V.Outcome) for r in typed.claims for o in r.decision.outcomes)


def test_verdicts_follow_the_stated_share_rule(d):
    """The rule re-implemented here with scipy's beta quantiles (Clopper–Pearson)."""
    from scipy.stats import beta

    for c in d["claims"]:
        dec = c["decision"]
        outs = [o for o in dec["outcomes"] if o["share"] is not None]
        if c["cannot_fail"]:
            assert c["verdict"] == C.CANNOT_FAIL
            continue
        if c["experiment"] in C.DRAWN:
            lows = [beta.ppf(0.025, o["k"], o["n"] - o["k"] + 1) if o["k"] else 0.0 for o in outs]
            highs = [beta.ppf(0.975, o["k"] + 1, o["n"] - o["k"]) if o["k"] < o["n"] else 1.0 for o in outs]
            assert [o["low"] for o in outs] == pytest.approx(lows) and [o["high"] for o in outs] == pytest.approx(highs)
            holds, fails = [x >= 0.90 for x in lows], [x <= 0.10 for x in highs]
        else:
            holds, fails = [o["share"] == 1 for o in outs], [o["share"] == 0 for o in outs]
        want = C.CONFIRMED if all(holds) else C.NOT_CONFIRMED if all(fails) else C.INCONCLUSIVE
        assert c["verdict"] == want, c["id"]
        if want == C.INCONCLUSIVE:
            flip = [o["label"] for o, h in zip(outs, holds) if not h]
            assert all(lab in dec["flips"] for lab in flip), (c["id"], dec["flips"])


def test_alternatives_are_the_accepted_ones(d):
    by = _by_id(d["claims"])
    assert set(by["fric_afnnc_band"]["alternatives"]["band_stat"]) == {"max", "p95"}
    assert by["sens_gamma_w"]["alternatives"]["threshold_rad"] == [5e-4, 1e-3, 2e-3]
    rect = by["plan_min_cartesian"]["alternatives"]
    assert rect["ik_branch"] == ["elbow-up", "elbow-down"]
    assert rect["spacing_cm"] == d["spacing_study"]["spacings_cm"]
    assert len(by["plan_min_cartesian"]["decision"]["outcomes"]) == 2 * len(rect["spacing_cm"])
    # the two branches are different solutions of the same corner (the elbow flipped)
    up, down = (np.asarray(d["ik_branches"][b]["first_solution_rad"]) for b in ("elbow-up", "elbow-down"))
    assert np.sign(up[2]) != np.sign(down[2])


def test_shares_recomputed_from_the_draws(d):
    by = _by_id(d["claims"])
    runs = d["draws"]["friction_step"]["runs"]["afnnc"]
    assert len(runs) == d["draws"]["n"] >= C.MIN_DRAWS
    bound = C.MAGNITUDE_FACTOR * max(published.friction_bands()["afnnc"])
    for stat, name in C.BAND_STATS.items():
        vals = [r["metrics"][name] for r in runs if r["status"] in ("ok", "limits_exceeded")]
        share = np.mean([v <= bound for v in vals])
        o = next(o for o in by["fric_afnnc_band"]["decision"]["outcomes"] if o["alternative"]["band_stat"] == stat)
        assert o["share"] == pytest.approx(share) and o["n"] == len(vals)
    # the median and the range over draws are numpy's percentiles of the same numbers
    num = by["fric_afnnc_band"]["decision"]["numbers"][0]
    vals = [r["metrics"]["band"] for r in runs if r["status"] in ("ok", "limits_exceeded")]
    assert (num["low"], num["ours"], num["high"]) == pytest.approx(tuple(np.percentile(vals, [2.5, 50, 97.5])))


def test_draw_seed_is_recorded_and_disjoint_from_the_tuners(d):
    from armtrack.experiments import reproduce as R

    assert d["draws"]["seed"] == R.DRAW_SEED != d["draws"]["tuner_seed"]
    assert d["draws"]["indices"] == [0, d["draws"]["n"]]


def test_a_band_out_of_the_papers_magnitude_in_every_draw_is_not_confirmed(d):
    d = copy.deepcopy(d)
    for r in d["draws"]["friction_step"]["runs"]["afnnc"]:
        for k in list(r["metrics"]):
            if k.startswith("band"):
                r["metrics"][k] = 1e-3
    assert _rejudge(d)["fric_afnnc_band"]["verdict"] == C.NOT_CONFIRMED
    # one draw in five holding again: its interval neither starts at 0.90 nor ends at 0.10
    for r in d["draws"]["friction_step"]["runs"]["afnnc"][: max(2, d["draws"]["n"] // 5)]:
        for k in list(r["metrics"]):
            if k.startswith("band"):
                r["metrics"][k] = 1e-7
    c = _rejudge(d)["fric_afnnc_band"]
    assert c["verdict"] == C.INCONCLUSIVE and "band = max" in c["decision"]["flips"]


def test_a_verdict_that_changes_with_one_spacing_is_inconclusive_and_names_it(d):
    d = copy.deepcopy(d)
    for b in d["rectangle_branches"].values():
        for methods in b.values():
            methods["quintic"]["max_cartesian_error_cm"] = 0.5 * methods["cubic"]["max_cartesian_error_cm"]
    assert _rejudge(d)["plan_degree"]["verdict"] == C.CONFIRMED
    sp = f"{d['spacing_study']['spacings_cm'][-1]:g}"
    m = d["rectangle_branches"]["elbow-down"][sp]
    m["quintic"]["max_cartesian_error_cm"] = 2.0 * m["cubic"]["max_cartesian_error_cm"]
    c = _rejudge(d)["plan_degree"]
    assert c["verdict"] == C.INCONCLUSIVE
    assert f"fails under elbow-down, {sp} cm spacing" in c["decision"]["flips"]


def test_failed_runs_are_left_out_and_all_failed_is_not_judged(d):
    d = copy.deepcopy(d)
    for r in d["draws"]["load_change"]["runs"]["rbf"]:
        r["status"] = "diverged"
    c = _rejudge(d)["load_table3"]
    assert c["verdict"] == C.NOT_JUDGED
    assert c["shared"]["verdict"] != C.NOT_JUDGED  # the shared run of rbf is still there


def test_rule_texts_are_generated_from_the_constants(monkeypatch):
    text = {c.id: c.rule_text() for c in C.CLAIMS}
    assert "within the paper's 2e-6 rad" in text["fric_afnnc_band"] and "at most 2× the bound" in text["fric_afnnc_band"]
    assert f"[{C.FRICTION_BAND_FROM_S:g} s, end)" in text["fric_afnnc_smallest"]
    monkeypatch.setattr(C, "MAGNITUDE_FACTOR", 3.0)
    monkeypatch.setattr(C, "FRICTION_BAND_FROM_S", 11.0)
    again = {c.id: c.rule_text() for c in C.CLAIMS}
    assert "at most 3× the bound" in again["fric_afnnc_band"]
    assert "[11 s, end)" in again["fric_afnnc_smallest"]
    assert "factor 3" in C.magnitude_rule_text()


def test_one_magnitude_rule():
    f = C.MAGNITUDE_FACTOR
    assert C.at_magnitude(2e-6 * f, 2e-6) and not C.at_magnitude(2e-6 * f * 1.01, 2e-6)
    assert C.at_magnitude(2e-6 / f, 2e-6) and not C.at_magnitude(2e-6 / f / 1.01, 2e-6)
    assert C.within_bound(1e-12, 2e-6) and not C.within_bound(2e-6 * f * 1.01, 2e-6)
    assert not C.lt(1.0, 1.0 + 1e-9) and C.lt(1.0, 1.1) and C.lt(1.0, None) and not C.lt(None, None)


def test_cannot_fail_reason_of_the_c_init_claim_holds():
    # Table 2's base Ŵ(0) is uniform: F̂ = Ŵ L with normalised firing strengths L
    # (they sum to 1), so F̂(0) is the same for every c(0), κ(0) of the row
    t2 = published.table2()
    assert t2["w_init"][1] == "tens"
    rng = np.random.default_rng(5)
    for w_init, same in (("tens", True), ("random", False)):
        fhat = []
        for c0, k0 in zip(t2["c_init"], t2["kappa_init"]):
            ctrl = control.make("afnnc", 2, w_init=w_init, c_init=c0, kappa_init=k0, seed=3)
            W, c, k = ctrl.unpack(ctrl.init_state())
            x = rng.normal(size=c.shape[0])
            from armtrack.control.afnnc import fnn_basis

            fhat.append(W @ fnn_basis(x, c, k))
        spread = np.ptp(np.array(fhat), axis=0).max()
        assert (spread < 1e-12) == same, (w_init, spread)
    # the reason is evidence, not a "cannot fail": over draws of the plant the adaptation
    # that follows does separate the settings
    from test_claims_known_answers import paper_world

    d = R.load(paper_world())
    claim = next(c for c in C.CLAIMS if c.id == "sens_c_init")
    assert not claim.cannot_fail
    assert any("uniform" in e for e in V._evidence(claim, V.Decision(
        verdict=C.INCONCLUSIVE, outcomes=(), flips="", basis="", numbers=(), numbers_under=""), d))


def test_numbers_are_formatted_for_people():
    cases = {8e-05: "8×10⁻⁵", -3.27e-20: "0", 2.07e-7: "2.07×10⁻⁷", 1.5e-6: "1.5×10⁻⁶", 0.0013: "0.0013",
             999.7: "1000", 1234.5: "1234", 12345.0: "1.23×10⁴", 9.9996e-5: "1×10⁻⁴", -5.5e-7: "−5.5×10⁻⁷",
             None: "—", False: "no", float("inf"): "∞", 3: "3"}
    assert {x: C.fmt(x) for x in cases} == cases
