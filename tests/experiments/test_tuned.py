"""The tuned-gains file: the shipped one against its tune files, refusals that name the key,
the seed kept apart from the draws', a changed objective definition flagged, and
``reproduce --retune``'s re-derivation on tiny tunes."""

import json
import math
import re
import tomllib
from types import SimpleNamespace

import pytest

from armtrack.errors import InputError
from armtrack.experiments import reproduce as R
from armtrack.experiments import tuned
from armtrack.experiments.published import PAPER_CONTROLLERS

_FILE = '''
[meta]
armtrack_version = "0.1.0"
command = "armtrack tune ..."
seed = {seed}
[meta.objectives.friction_step]
tune_file = "t.toml"
metric = "band_rad"
aggregate = "p95"
definition_sha256 = "{sha}"
[friction_step.afnnc]
"gains.kd" = 1000.0
"controller.gamma_w" = 1e6
[friction_step.rbf]
"gains.kd" = 300.0
[friction_step.ntsm]
"gains.kd" = 300.0
[friction_step.smc]
"gains.kd" = 300.0
[load_change.afnnc]
"gains.kd" = 1000.0
[load_change.rbf]
"gains.kd" = 300.0
[load_change.ntsm]
"gains.kd" = 300.0
[load_change.smc]
"gains.kd" = 300.0
'''


def test_the_shipped_file_holds_tuned_gains_inside_their_tune_files_boxes():
    optuna = pytest.importorskip("optuna")  # noqa: F841 (the tune files' spec needs the tune extra only to run)
    from armtrack.studies import TuneSpec

    t = tuned.load()
    assert not t.placeholder and t.seed != R.DRAW_SEED
    assert set(t.overrides) == {"friction_step", "load_change"}
    for exp in tuned.EXPERIMENTS:
        spec = TuneSpec.from_toml(tuned.tune_file(exp))
        obj = t.meta["objectives"][exp]
        assert (obj["metric"], obj["aggregate"]) == (spec.metric, spec.aggregate)
        assert obj["definition_sha256"] == tuned.definition_sha256(spec.metric, spec.objective_definition(), spec.aggregate)
        assert obj["tune_file"] == f"examples/{tuned.TUNE_FILES[exp]}.toml"
        # found by this very tune file (its plants, boxes, objective and seed): re-tune when it changes
        assert obj.get("tune_hash") == spec.hash, f"{exp}: tuned_gains.toml was tuned with another tune file"
        assert set(t.overrides[exp]) == set(spec.controllers)
        for c, params in t.overrides[exp].items():
            assert set(params) == set(spec.search[c]), (exp, c)
            for k, v in params.items():
                r = spec.search[c][k]
                assert r.low <= v <= r.high, (exp, c, k, v)


def test_the_shipped_file_records_how_each_study_reached_its_best():
    t = tuned.load()
    for exp in tuned.EXPERIMENTS:
        for c in t.overrides[exp]:
            conv = tuned.convergence(t, exp, c)
            assert conv is not None, f"[meta.studies.{exp}.{c}] is missing: re-tune"
            assert conv.trials == t.meta["objectives"][exp]["trials"] and conv.best_trial < conv.trials
            assert math.isfinite(conv.best_so_far[-1]), (exp, c)


def test_every_controller_of_the_reproduction_runs_its_own_tuned_parameters():
    from armtrack.studies import Sweep

    t = tuned.load(None, PAPER_CONTROLLERS)
    defs = R.study_definitions(R.Settings(quick=True, draws=2), t)
    for exp in tuned.EXPERIMENTS:
        for c in PAPER_CONTROLLERS:
            d = Sweep.from_dict(defs[f"draws_{exp}_{c}"]).spec(c, 0, 0).scenario_dict
            for key, v in t.overrides[exp][c].items():
                head, name = key.split(".", 1)
                got = d["gains" if head == "gains" else "controller"][name]
                got = set(got) if isinstance(got, list) else {got}  # rbf's width: one per node
                assert got == {v}, (exp, c, key)  # e.g. rbf's width and gamma_w on a base of afnnc


def test_the_shipped_objectives_are_defined_as_the_reproduction_measures_them():
    t = tuned.load(None, PAPER_CONTROLLERS)
    chk = R.definition_check(R.study_definitions(R.Settings(quick=False, draws=2), t), t)
    assert chk["friction_step"]["match"] is True and chk["load_change"]["match"] is True


def test_a_tuned_file_is_read_and_refusals_name_the_key(tmp_path):
    p = tmp_path / "tuned.toml"
    p.write_text(_FILE.format(seed=0, sha=""), encoding="utf-8")
    t = tuned.load(p, PAPER_CONTROLLERS)
    assert not t.placeholder and t.overrides["friction_step"]["afnnc"] == {"gains.kd": 1000.0,
                                                                          "controller.gamma_w": 1e6}
    defs = R.study_definitions(R.Settings(quick=True, draws=2), t)
    assert defs["draws_friction_step_afnnc"]["overrides"] == {"gains.kd": 1000.0, "controller.gamma_w": 1e6}
    assert defs["draws_load_change_smc"]["monte_carlo"]["seed"] == R.DRAW_SEED
    p.write_text(_FILE.format(seed=0, sha="").replace("[friction_step.ntsm]\n\"gains.kd\" = 300.0\n", ""))
    with pytest.raises(InputError, match=r"\[friction_step\.ntsm\] is missing"):
        tuned.load(p, PAPER_CONTROLLERS)
    p.write_text(_FILE.format(seed=0, sha="").replace('"gains.kd" = 1000.0\n"controller', '"kd" = 1000.0\n"controller'))
    with pytest.raises(InputError, match=r"key 'kd' is not a dotted override"):
        tuned.load(p, PAPER_CONTROLLERS)
    with pytest.raises(InputError, match="does not exist"):
        tuned.load(tmp_path / "none.toml")


def test_a_tuner_seed_equal_to_the_draws_is_refused_before_any_run(tmp_path):
    p = tmp_path / "tuned.toml"
    p.write_text(_FILE.format(seed=R.DRAW_SEED, sha=""), encoding="utf-8")
    with pytest.raises(InputError, match="the draws' seed"):
        R.run(tmp_path / "studies", R.Settings(quick=True, tuned_gains=str(p)), workers=1)
    assert not (tmp_path / "studies" / "sensitivity").exists()


def test_an_objective_defined_otherwise_is_flagged(tmp_path):
    p = tmp_path / "tuned.toml"
    p.write_text(_FILE.format(seed=0, sha="0" * 64), encoding="utf-8")
    t = tuned.load(p, PAPER_CONTROLLERS)
    defs = R.study_definitions(R.Settings(quick=True, draws=2), t)
    chk = R.definition_check(defs, t)
    assert chk["friction_step"]["match"] is False and chk["load_change"]["match"] is None
    assert chk["friction_step"]["spec"] == defs["friction_step"]["metrics"]["band"]
    p.write_text(_FILE.format(seed=0, sha=chk["friction_step"]["ours_sha256"]), encoding="utf-8")
    assert R.definition_check(defs, tuned.load(p, PAPER_CONTROLLERS))["friction_step"]["match"] is True
    # another window is another definition
    other = R.study_definitions(R.Settings(quick=False, draws=2), t)
    assert R.definition_check(other, tuned.load(p, PAPER_CONTROLLERS))["friction_step"]["match"] is False


def tiny() -> dict:
    from armtrack.scenario import builtin_scenario_path

    base = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    base.update(duration_s=0.4, events=[], metrics={"band_window_s": [0.1, 0.4]})
    return {"name": "tiny", "base": base, "controllers": ["ctc"], "seed": 3, "draws": 2, "validation_draws": 2,
            "monte_carlo": {"seed": 7, "payload": {"low": 1.0, "high": 3.5, "apply": "absolute"}},
            "objective": {"metric": "band_rad", "aggregate": "mean"}, "budget": {"trials": 2, "batch_size": 2},
            "search": {"ctc": {"gains.kd": {"low": 50.0, "high": 2000.0, "log": True}}}}


def test_retune_re_derives_the_data_from_the_tune_files(tmp_path, monkeypatch):
    pytest.importorskip("optuna")
    import tomli_w

    from armtrack.cli.reproduce import _retune
    from armtrack.scenario.core import toml_safe

    f = tmp_path / "tiny.toml"
    f.write_text(tomli_w.dumps(toml_safe(tiny())))
    monkeypatch.setattr(tuned, "tune_file", lambda exp: f)
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(1) as pool:
        path = _retune(tmp_path / "studies", pool, SimpleNamespace(workers=1), lambda *a, **k: None)
    data = tomllib.loads(path.read_text())
    assert data["meta"]["command"] == "armtrack reproduce --retune" and data["meta"]["seed"] == 3
    t = tuned.load(path)
    for exp in tuned.TUNE_FILES:
        s = json.loads((tmp_path / "studies" / f"tune_{exp}" / "tune_summary.json").read_text())
        assert data[exp]["ctc"] == s["controllers"]["ctc"]["best"]["params"]
        assert data["meta"]["objectives"][exp]["metric"] == "band_rad"
        assert data["meta"]["objectives"][exp]["tune_hash"] == s["hash"]
        conv = tuned.convergence(t, exp, "ctc")  # the best's trial number and the best after each trial
        assert conv.best_trial == s["controllers"]["ctc"]["best"]["trial"] and conv.trials == 2
        assert conv.best_so_far == tuple(row[2] for row in s["controllers"]["ctc"]["convergence"])
        assert conv.best_so_far[-1] == s["controllers"]["ctc"]["best"]["in_sample"]


def test_the_report_of_reproduce_retune_counts_its_verdicts_at_the_re_derived_gains(tmp_path, monkeypatch):
    """``--retune`` writes ``studies/tuned_gains.toml``; the report must be computed with
    those gains (not the package's) and say where they came from."""
    from importlib import resources

    from armtrack.cli import reproduce as cli_reproduce

    text = resources.files("armtrack.experiments").joinpath(tuned.DATA_FILE).read_text(encoding="utf-8")
    retuned = tmp_path / "made" / tuned.DATA_FILE
    retuned.parent.mkdir()
    made, n = re.subn(r'(\[friction_step\.smc\]\n"gains\.kd" = )[^\n]+', r"\g<1>123.25", text)
    assert n == 1
    retuned.write_text(made)
    monkeypatch.setattr(cli_reproduce, "_retune", lambda studies, pool, args, bar: retuned)
    seen = {}

    def fake_run(studies_dir, settings, *, tuned=None, **kw):
        seen["settings"], seen["tuned"] = settings, tuned
        raise KeyboardInterrupt  # enough: what the report would be computed with is known

    monkeypatch.setattr(R, "run", fake_run)
    args = SimpleNamespace(quick=True, tuned_gains=None, arms=False, workers=1, retune=True)
    with pytest.raises(KeyboardInterrupt):
        cli_reproduce._run_pipeline(R, tmp_path / "stage", args, lambda *a, **k: None)
    got = seen["tuned"]
    assert got is not None and got.overrides["friction_step"]["smc"]["gains.kd"] == 123.25
    assert got.source == seen["settings"].tuned_gains == "studies/tuned_gains.toml"


def test_retune_and_tuned_gains_together_are_refused_in_one_line(tmp_path, capsys):
    from armtrack.cli import main

    assert main(["reproduce", "--quick", "--retune", "--tuned-gains", str(tmp_path / "t.toml"),
                 "--out", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--retune" in err and "--tuned-gains" in err
    assert not (tmp_path / "r").exists()


def test_a_best_on_the_edge_of_its_box_is_recorded_with_the_budget(tmp_path):
    pytest.importorskip("optuna")
    from armtrack.studies import TuneSpec

    dirs = {}
    for exp in tuned.TUNE_FILES:
        spec = TuneSpec.from_toml(tuned.tune_file(exp))
        best = {c: {"params": {"gains.kd": 100.0}, "on_edge": ["gains.kd"] if c == "smc" else [], "trial": 2}
                for c in spec.controllers}
        conv = [[1, 0, None], [2, 1, 0.5], [3, 2, 0.25]]
        dirs[exp] = tmp_path / exp
        dirs[exp].mkdir()
        (dirs[exp] / "tune_summary.json").write_text(json.dumps(
            {"hash": spec.hash, "budget": 7, "controllers": {c: {"best": b, "convergence": conv}
                                                             for c, b in best.items()}}))
    data = tuned.build(dirs, command="test")
    for exp in tuned.TUNE_FILES:
        o = data["meta"]["objectives"][exp]
        assert o["on_edge"] == {"smc": ["gains.kd"]} and o["trials"] == 7 and o["draws"] == 16
    tuned.write(tmp_path / "t.toml", data)
    assert tuned.load(tmp_path / "t.toml").meta["objectives"]["load_change"]["on_edge"] == {"smc": ["gains.kd"]}
    summary = json.loads((dirs["load_change"] / "tune_summary.json").read_text())
    summary["controllers"]["rbf"]["best"] = None  # no feasible trial: refused, not left out
    (dirs["load_change"] / "tune_summary.json").write_text(json.dumps(summary))
    with pytest.raises(InputError, match="rbf has no feasible trial in 7 trials"):
        tuned.build(dirs, command="test")


def _with_studies(tmp_path, record: str):
    p = tmp_path / "tuned.toml"
    p.write_text(_FILE.format(seed=0, sha="") + "[meta.studies.friction_step.smc]\n" + record, encoding="utf-8")
    return tuned.load(p, PAPER_CONTROLLERS)


def test_convergence_gives_the_best_trial_and_when_the_best_was_found(tmp_path):
    t = _with_studies(tmp_path, "best_trial = 4\nbest_so_far = [inf, inf, 0.5, 0.3, 0.3, 0.3]\n")
    c = tuned.convergence(t, "friction_step", "smc")
    assert c == tuned.Convergence(4, (float("inf"), float("inf"), 0.5, 0.3, 0.3, 0.3))
    assert c.trials == 6 and c.found_after == 4  # the last two trials never improved on it
    assert tuned.convergence(t, "friction_step", "afnnc") is None  # not recorded
    assert tuned.convergence(t, "load_change", "smc") is None
    assert tuned.convergence(tuned.load(tmp_path / "tuned.toml"), "friction_step", "smc").best_trial == 4


@pytest.mark.parametrize("record, message", [
    ("best_trial = -1\nbest_so_far = [0.5]\n", r"smc\] best_trial: must be a trial number >= 0, got -1"),
    ("best_trial = 0\nbest_so_far = []\n", r"best_so_far: must be a non-empty list of numbers"),
    ("best_trial = 0\nbest_so_far = [0.5, nan]\n", r"best_so_far: must be a non-empty list of numbers"),
    ("best_trial = 1\nbest_so_far = [0.3, 0.5]\n", r"best_so_far: a best so far never rises"),
])
def test_a_convergence_record_that_is_not_one_is_refused_naming_the_key(tmp_path, record, message):
    with pytest.raises(InputError, match=message):
        tuned.convergence(_with_studies(tmp_path, record), "friction_step", "smc")


def _shipped_tune_files():
    from armtrack.scenario import builtin_scenario_path

    return sorted(builtin_scenario_path("planar2_load_change").parent.glob("tune_*.toml"))


@pytest.mark.parametrize("path", _shipped_tune_files(), ids=lambda p: p.name)
def test_every_controller_is_searched_over_every_shared_gain_its_law_reads(path):
    pytest.importorskip("optuna")
    from armtrack import control
    from armtrack.studies import TuneSpec

    spec = TuneSpec.from_toml(path)
    for c in spec.controllers:
        searched = {k.split(".", 1)[1] for k in spec.search[c] if k.startswith("gains.")}
        assert searched == set(control.gains_used(c)), (path.name, c)  # φ too, for all that read it


@pytest.mark.parametrize("exp", tuned.EXPERIMENTS)
def test_the_tuners_plants_vary_everything_the_reports_draws_vary_over_at_least_their_range(exp):
    """A best must have met what the report varies: each of the report's laws is drawn by
    the tuner too, uniform over an interval that holds the report's (the start offset, the
    disturbance phase and the waypoints exactly as the report's)."""
    pytest.importorskip("optuna")
    from armtrack.studies import TuneSpec

    spec = TuneSpec.from_toml(tuned.tune_file(exp))
    mc = spec.sweep.monte_carlo.model_dump(exclude_none=True)
    payload_kg = spec.sweep.spec_at(spec.controllers[0], {}, 0).scenario_dict["plant"]["payload_mass_kg"]

    def interval(law: dict, name: str):
        lo, hi, apply = law["low"], law["high"], law.get("apply", "relative")
        if name == "payload" and apply == "relative":  # compared in kg
            return payload_kg * (1 + lo), payload_kg * (1 + hi), "absolute"
        return lo, hi, apply

    for name, law in R.DRAW_MODEL.items():
        assert name in mc, f"{exp}: the tuner's plants never vary {name}"
        ours = mc[name]
        assert ours.get("dist", "uniform") == law.get("dist", "uniform") == "uniform", (exp, name)
        lo, hi, apply = interval(law, name)
        tlo, thi, tapply = interval(ours, name)
        assert tapply == apply, (exp, name)
        if name in ("initial_error", "disturbance_phase", "reference_waypoints"):
            assert (tlo, thi) == (lo, hi), (exp, name)
        else:
            assert tlo <= lo and hi <= thi, (exp, name, (tlo, thi), (lo, hi))


def test_the_arms_bests_name_a_controller_without_a_feasible_trial_instead_of_dropping_it(tmp_path):
    pytest.importorskip("optuna")
    from armtrack.studies import TuneSpec

    dirs = {}
    for arm, exp in (("ur5", "load_change"), ("panda", "friction_step")):
        spec = TuneSpec.from_toml(tuned.arm_tune_file(arm, exp))
        conv = [[1, 0, None], [2, 1, 0.5]]
        ctrl = {c: {"best": None if (arm, c) == ("ur5", "afnnc") else
                    {"params": {"gains.kd": 10.0 + i}, "on_edge": [], "trial": 1}, "convergence": conv}
                for i, c in enumerate(spec.controllers)}
        dirs[(arm, exp)] = tmp_path / f"{arm}-{exp}"
        dirs[(arm, exp)].mkdir()
        (dirs[(arm, exp)] / "tune_summary.json").write_text(json.dumps({"hash": spec.hash, "budget": 2,
                                                                        "controllers": ctrl}))
    part = tuned.build_arms(dirs, command="test")
    assert "afnnc" not in part["arms"]["ur5"]["load_change"]
    assert part["meta"]["ur5"]["objectives"]["load_change"]["infeasible"] == {"afnnc": "no feasible trial in 2"}
    assert "infeasible" not in part["meta"]["panda"]["objectives"]["friction_step"]
    assert part["arms"]["panda"]["friction_step"]["afnnc"] == {"gains.kd": 10.0}
    # written beside the paper's tables and read back
    data = tomllib.loads(resources_text())
    data["arms"], data["meta"]["arms"] = part["arms"], part["meta"]
    t = tuned.load(tuned.write(tmp_path / "t.toml", data))
    assert t.arms["ur5"]["load_change"]["rbf"] == part["arms"]["ur5"]["load_change"]["rbf"]
    from armtrack.experiments import arms

    assert set(arms.untuned(t, "ur5", "load_change")) == {"afnnc"}
    assert "no feasible trial in 2" in arms.untuned(t, "ur5", "load_change")["afnnc"]
    # a folder tuned with another tune file is refused, naming the shipped one
    other = json.loads((dirs[("ur5", "load_change")] / "tune_summary.json").read_text())
    other["hash"] = "0" * 32
    (dirs[("ur5", "load_change")] / "tune_summary.json").write_text(json.dumps(other))
    with pytest.raises(InputError, match="tune_ur5_load_change.toml"):
        tuned.build_arms(dirs, command="test")


def resources_text() -> str:
    from importlib import resources

    return resources.files("armtrack.experiments").joinpath(tuned.DATA_FILE).read_text(encoding="utf-8")


def test_the_shipped_file_holds_every_arm_s_tuned_bests_with_their_budget():
    from armtrack.experiments import arms
    from armtrack.experiments.reproduce import CONTROLLERS

    t = tuned.load()
    for arm in arms.ARMS:
        for exp in arms.EXPERIMENTS:
            obj = t.meta["arms"][arm]["objectives"][exp]
            assert obj["tune_file"] == f"examples/tune_{arm}_{exp}.toml" and obj["trials"] == 24
            assert obj["validation_draws"] == 36
            have = set(t.arms[arm][exp])
            assert have | set(obj.get("infeasible", {})) == set(CONTROLLERS), (arm, exp)


@pytest.mark.parametrize("bad, match", [
    ('[arms.ur5.friction_step.afnnc]\nkd = 3.0\n', "arms.ur5.friction_step.afnnc.*key 'kd'"),
    ('[arms.ur5.spin.afnnc]\n"gains.kd" = 3.0\n', r"\[arms.ur5.spin\] is not one of the experiments"),
])
def test_a_bad_arms_table_is_refused_naming_it(tmp_path, bad, match):
    p = tmp_path / "t.toml"
    p.write_text(_FILE.format(seed=0, sha="") + bad, encoding="utf-8")
    with pytest.raises(InputError, match=match):
        tuned.load(p, PAPER_CONTROLLERS)
