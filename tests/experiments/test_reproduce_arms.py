"""``armtrack reproduce --quick --arms``: the other arms' section end to end (typed in
results.json, the table on the page, figures, linked animations, cells a reviewer re-runs)."""

import json

import pytest

from armtrack import cli
from armtrack.experiments import arm_claims as AC
from armtrack.experiments import arms
from armtrack.experiments import claims as C
from armtrack.experiments import results as R
from armtrack.experiments.reproduce import COMPARED, CONTROLLERS


@pytest.fixture(scope="module")
def doc(quick_report):
    return R.load((quick_report / "results.json").read_text(encoding="utf-8"))


def test_the_section_is_typed_and_holds_every_arm_claim_and_run(doc):
    s = doc.arms
    assert s is not None and s.quick and s.draws == arms.QUICK_DRAWS
    assert list(s.arms) == list(arms.ARMS)
    for arm, a in s.arms.items():
        assert a.n_joints == {"puma560": 6, "ur5": 6, "panda": 7}[arm]
        assert [c.id for c in a.claims] == [c.id for c in AC.ARM_CLAIMS]
        for exp in arms.EXPERIMENTS:
            x = getattr(a, exp)
            assert list(x.nominal) == list(CONTROLLERS) and list(x.draws) == list(COMPARED)
            assert all(len(rs) == s.draws for rs in x.draws.values())
            assert all(sum(st.values()) == s.draws for st in x.status.values())
        # too few draws to confirm or reject: every judged claim is inconclusive, and says so
        assert {c.verdict for c in a.claims} <= {C.INCONCLUSIVE, C.NOT_JUDGED}
    # the UR5's AFNNC had no feasible trial on the load change: it runs at the scenario's gains
    assert "afnnc" in s.arms["ur5"].load_change.untuned
    ids = {c.id: c for c in s.arms["ur5"].claims}
    assert "AFNNC at the scenario's own gains" in ids["load_table3"].decision.basis
    # the paper's count is untouched by the arms
    assert doc.count["n"] == sum(c.kind == C.PAPER for c in C.CLAIMS)
    assert not [f for f in doc.limits_exceeded if f.study.startswith("arms_")]


def test_the_page_has_the_table_figures_and_linked_animations(quick_report, doc):
    page = (quick_report / "index.html").read_text(encoding="utf-8")
    assert page.index('id="load"') < page.index('id="arms"') < page.index('id="gains"')
    assert 'id="arms_claims"' in page and 'id="arms-quick"' in page
    for arm, a in doc.arms.arms.items():
        for stem in (f"arm_{arm}_friction", f"arm_{arm}_load"):
            assert (quick_report / "figures" / f"{stem}.png").stat().st_size > 10_000
            assert f'figures/{stem}.png' in page
        anim = quick_report / a.animation
        assert anim.is_file() and f'href="{a.animation}"' in page
        assert "plotly" in anim.read_text(encoding="utf-8")[:200_000].lower()
    # the main page stays light: the animations are not inlined in it
    assert (quick_report / "index.html").stat().st_size < 12_000_000


def test_a_cell_reruns_from_its_scenario_with_simulate(quick_report, doc, tmp_path):
    run = doc.arms.arms["panda"].load_change.nominal["afnnc"]
    rc = cli.main(["simulate", str(quick_report / run.scenario), "--out", str(tmp_path / "sim")])
    assert rc == 0
    m = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    assert m["steady_state_error_rad"] == pytest.approx(
        [run.metrics[f"steady_state.j{j}"] for j in range(1, 8)], rel=1e-9)
