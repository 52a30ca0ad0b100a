"""The typed results: results.json is their serialisation (field order = key order), read
back exactly; the schema text comes from the types; bad documents are refused by path."""

import copy
import dataclasses
import json
import typing

import pytest

from armtrack._json import json_ready

from armtrack.errors import ArmtrackError
from armtrack.experiments import claims as C
from armtrack.experiments import verdicts as V
from armtrack.experiments import reproduce
from armtrack.experiments import results as R
from armtrack.report.reproduction import results_json

from test_claims_known_answers import paper_world  # noqa: E402  (tests/experiments is on sys.path)


def _types():
    """Every dataclass reachable from Results."""
    seen, todo = [], [R.Results]
    while todo:
        cls = todo.pop()
        if cls in seen:
            continue
        seen.append(cls)
        for hint in typing.get_type_hints(cls).values():
            stack = [hint]
            while stack:
                h = stack.pop()
                if dataclasses.is_dataclass(h):
                    todo.append(h)
                stack.extend(typing.get_args(h))
    return seen


def test_the_schema_text_names_every_field_of_every_type():
    text = R.schema_text()
    assert reproduce.RESULTS_SCHEMA_DOC == text and R.SCHEMA in text.splitlines()[0]
    types = _types()
    assert {R.PlannerMetrics, R.DrawRun, V.ClaimResult, V.Outcome, V.Number} <= set(types)
    for cls in types:
        for f in dataclasses.fields(cls):
            assert any(line.strip().startswith(f"{f.name}:") for line in text.splitlines()), (cls.__name__, f.name)
    # the field docs are the types' attribute docstrings
    assert "max over joints of max |jerk| [rad/s³]" in text
    for v in C.VERDICTS:
        assert v in text


def test_a_document_reads_back_to_the_same_bytes():
    doc = paper_world()
    typed = R.load(doc)
    again = R.dump(typed)
    # the world leaves out the optional keys; they come back as null
    assert again["friction_step"]["band_peaks"] is None and again["friction_step"]["runs"]["afnnc"]["csv"] is None
    assert R.load(again) == typed
    assert results_json(R.dump(R.load(again))) == results_json(again)


def test_the_judged_claims_are_typed_and_serialise_with_the_rest():
    typed = R.load(paper_world())
    judged = V.judge(typed)
    full = dataclasses.replace(typed, claims=judged, count=V.count(judged))
    doc = json.loads(results_json(R.dump(full)))
    back = R.load(doc)
    assert back.claims == judged
    assert isinstance(back.claims[0].decision.outcomes[0], V.Outcome)
    assert doc["count"]["n"] == sum(c.kind == C.PAPER for c in C.CLAIMS)


@pytest.mark.parametrize("change,where", [
    (lambda d: d["rectangle"]["methods"]["cubic"].update(max_jerk_maxx=1.0), "rectangle.methods.cubic"),
    (lambda d: d["draws"]["friction_step"]["runs"]["afnnc"][3].update(status=7), "draws.friction_step.runs.afnnc.3.status"),
    (lambda d: d["draws"].update(n="36"), "draws.n"),
    (lambda d: d.pop("tuned"), "tuned"),
])
def test_a_bad_document_is_refused_naming_the_path(change, where):
    d = copy.deepcopy(paper_world())
    change(d)
    with pytest.raises(ArmtrackError, match=f"results: {where}"):
        R.load(d)


def test_a_document_of_another_schema_is_refused():
    d = paper_world()
    d["schema"] = "armtrack.reproduce/3"
    with pytest.raises(ArmtrackError, match="schema 'armtrack.reproduce/3' is not"):
        R.load(d)


def test_the_reports_results_json_is_its_typed_results_serialised(quick_report):
    text = (quick_report / "results.json").read_text(encoding="utf-8")
    typed = R.load(text)
    assert results_json(R.dump(typed)) == text
    # the verdicts follow from the file alone (compared as written: an infinite number is null)
    assert json.loads(results_json(json_ready(V.as_dicts(V.judge(typed))))) == json.loads(text)["claims"]


def test_the_limits_list_does_not_follow_the_order_runs_were_stored_in():
    """Two settings of one study hit a limit in the same draw: whichever was stored first,
    results.json lists them the same way."""
    from types import SimpleNamespace

    def rec(setting):
        return SimpleNamespace(status="limits_exceeded", controller="afnnc", error="limits exceeded",
                               params={"draw": 3, "controller.gamma_w": setting})

    a, b = rec(1e3), rec(2e4)
    one = reproduce._failed_and_limited({"draws_sensitivity": [a, b]})
    two = reproduce._failed_and_limited({"draws_sensitivity": [b, a]})
    assert one == two and [x.params["controller.gamma_w"] for x in one[1]] == [1e3, 2e4]
