"""The tuned-gains file: the shipped placeholder, refusals that name the key, the seed kept
apart from the draws', and a changed objective definition flagged."""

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


def test_the_shipped_file_is_a_placeholder_with_the_shipped_gains():
    t = tuned.load(None, PAPER_CONTROLLERS)
    assert t.placeholder and t.seed != R.DRAW_SEED
    assert set(t.overrides) == {"friction_step", "load_change"}
    assert all(set(t.overrides[e]) == set(PAPER_CONTROLLERS) for e in t.overrides)
    assert t.overrides["friction_step"]["afnnc"]["gains.kd"] == 200.0  # the shipped shared K_D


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
