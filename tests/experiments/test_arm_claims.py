"""Known answers of the other arms' claims (armtrack.experiments.arm_claims): worlds of draws
whose metrics are planted, so each verdict, each joints reading and each reason is known."""

import math

import pytest

from armtrack.experiments import arm_claims as AC
from armtrack.experiments import claims as C
from armtrack.experiments import results as R

N = C.MIN_DRAWS
FOUR = C.FOUR


def _names(n_joints: int) -> list[str]:
    heads = ["band", "band_p95", "jump_5s", "jump_17s", "steady_state", "approx_error_max", "approx_error_steady"]
    heads += [f"recovery_s@{C.tag(t)}" for t in AC.RECOVERY_THRESHOLDS_RAD]
    heads += [f"{h}@{C.tag(b)}" for b in AC.APPROX_BANDS_NM for h in ("approx_response_5s", "approx_response_17s")]
    return heads


def _metrics(value, c: str, draw: int, n_joints: int) -> dict:
    out = {}
    for head in _names(n_joints):
        per = [value(c, draw, head, j) for j in range(1, n_joints + 1)]
        for j, x in enumerate(per, 1):
            out[f"{head}.j{j}"] = x
        out[head] = None if any(x is None for x in per) else max(per)
    return out


def _world(value, *, n_joints=3, n=N, status=lambda c, i: "ok", untuned=()):
    def exp():
        draws = {c: [R.DrawRun(draw=i, status=status(c, i), error="", metrics=_metrics(value, c, i, n_joints))
                     for i in range(n)] for c in FOUR}
        return R.ArmExperiment(scenario="x.toml", gains={}, untuned={c: "no feasible trial in 24" for c in untuned},
                               nominal={}, draws=draws, status={})
    return {"friction_step": exp(), "load_change": exp()}


RANK = {"afnnc": 1.0, "rbf": 2.0, "smc": 3.0, "ntsm": 4.0}  # afnnc < rbf < mac < nts everywhere


def _ranked(c, draw, head, j):
    return RANK[c] * 1e-5 * (1 + 0.01 * j)


def _judge(world, n_joints=3, n=N, planar2=None):
    return {r.id: r for r in AC.judge(world, n_joints, n, planar2 or {})}


def test_every_friction_and_load_claim_of_planar2_has_one_arm_entry():
    want = [c.id for c in C.CLAIMS if c.experiment in ("friction_step", "load_change")]
    assert sorted(a.id for a in AC.ARM_CLAIMS) == sorted(want)


def test_magnitude_claims_are_not_judged_and_say_why():
    got = _judge(_world(_ranked))
    for cid in ("fric_afnnc_band", "load_afnnc_values", "fnn_response", "fnn_error_range"):
        assert got[cid].verdict == C.NOT_JUDGED
        assert got[cid].decision is None
        assert "2-DoF" in got[cid].not_judged


def test_afnnc_lowest_everywhere_confirms_the_order_claims():
    got = _judge(_world(_ranked))
    for cid in ("fric_afnnc_smallest", "fric_order", "load_table3", "fnn_fits_better"):
        assert got[cid].verdict == C.CONFIRMED, cid
        assert {o.alternative["joints"] for o in got[cid].decision.outcomes} == set(AC.JOINT_READINGS)
    # afnnc < rbf < mac < nts is Table 3's order only where the paper's own order is that
    assert got["ext_table3_order_steady_state"].verdict in (C.CONFIRMED, C.NOT_CONFIRMED)


def test_one_joint_against_the_claim_flips_every_joint_but_not_the_max():
    # on joint 1 (never the max over joints: it is the smallest) RBF is below AFNNC
    def value(c, draw, head, j):
        v = _ranked(c, draw, head, j)
        if j == 1 and c == "rbf" and head.startswith("band"):
            return 0.5e-5
        return v * (10 if j > 1 else 1)

    d = _judge(_world(value))["fric_afnnc_smallest"]
    by = {o.alternative["joints"]: o.reading for o in d.decision.outcomes}
    assert by == {"max over joints": C.HOLDS, "every joint": C.FAILS}
    assert d.verdict == C.INCONCLUSIVE
    assert "j1 0/36" in d.evidence[0] and "j2 36/36" in d.evidence[0]


def test_shares_near_the_rule_give_the_rule_s_verdicts():
    # afnnc loses in k draws: 0 of 36 confirms, 36 of 36 rejects, half is inconclusive
    for lose, want in ((0, C.CONFIRMED), (N, C.NOT_CONFIRMED), (N // 2, C.INCONCLUSIVE)):
        def value(c, draw, head, j, lose=lose):
            if c == "afnnc" and draw < lose:
                return 9e-5
            return _ranked(c, draw, head, j)

        assert _judge(_world(value))["load_table3"].verdict == want, lose


def test_a_time_never_reached_counts_as_infinite():
    # RBF never recovers: AFNNC, which does, is faster; both never: not faster (a tie)
    def value(c, draw, head, j, both=False):
        if head.startswith("recovery") and (c == "rbf" or both):
            return None
        return _ranked(c, draw, head, j)

    assert _judge(_world(value))["fric_afnnc_faster_than_rbf"].verdict == C.CONFIRMED
    got = _judge(_world(lambda *a: value(*a, both=True)))["fric_afnnc_faster_than_rbf"]
    assert got.verdict == C.NOT_CONFIRMED
    assert "never" in got.evidence[1]


def test_runs_that_diverged_are_left_out_and_too_few_draws_stay_inconclusive():
    diverged = _world(_ranked, status=lambda c, i: "diverged" if c == "ntsm" and i % 2 else "ok")
    d = _judge(diverged)["fric_afnnc_smallest"]
    assert all(o.n == N // 2 for o in d.decision.outcomes)
    few = _judge(_world(_ranked, n=8), n=8)["fric_afnnc_smallest"]
    assert few.verdict == C.INCONCLUSIVE  # 8 of 8: the share's interval still reaches below 0.9
    assert few.decision.outcomes[0].k == 8


def test_the_basis_names_a_controller_at_the_scenario_s_own_gains():
    got = _judge(_world(_ranked, untuned=("afnnc",)))
    assert "AFNNC at the scenario's own gains" in got["load_table3"].decision.basis
    assert got["load_table3"].decision.basis.startswith(f"{N} draws at tuned gains")


def test_evidence_where_the_verdict_differs_from_planar2_and_none_where_both_confirm():
    planar2 = {"fric_afnnc_smallest": C.CONFIRMED, "load_table3": C.INCONCLUSIVE}
    got = _judge(_world(_ranked), planar2=planar2)
    assert got["fric_afnnc_smallest"].evidence == ()
    assert got["load_table3"].evidence  # confirmed here, not on planar2
    assert got["load_table3"].planar2_verdict == C.INCONCLUSIVE


def test_the_numbers_are_medians_with_ranges_over_the_draws():
    def value(c, draw, head, j):
        return _ranked(c, draw, head, j) * (1 + draw)

    nums = {x.label: x for x in _judge(_world(value))["fric_afnnc_smallest"].decision.numbers}
    x = nums["AFNNC band [rad]"]
    base = 1e-5 * 1.03  # joint 3 is the max over joints
    assert x.n == N
    assert x.ours == pytest.approx(base * (1 + (N - 1) / 2))
    assert x.low < x.ours < x.high
    assert math.isclose(x.high, base * (1 + 0.975 * (N - 1)), rel_tol=1e-9)


def test_count_per_arm_counts_the_paper_s_claims_only():
    arms = {"ur5": type("A", (), {"claims": AC.judge(_world(_ranked), 3, N, {})})()}
    cnt = AC.count(arms)["ur5"]
    assert cnt["n"] == sum(1 for c in C.CLAIMS if c.experiment in ("friction_step", "load_change")
                           and c.kind == C.PAPER)
    assert cnt[C.NOT_JUDGED] == 4
