"""The tuner's sampler seed belongs to the study: two tunes that share their ``seed`` but
differ in their experiment propose different points (issue 26: smc's tuned Λ, K_D and φ
were bit-identical in the friction-step and load-change tunes), and the same tune
has one seed wherever its file lies."""

import shutil

import pytest

optuna = pytest.importorskip("optuna")

from armtrack.studies import TuneSpec, tune  # noqa: E402
from armtrack.studies.tuning import study_storage  # noqa: E402

from conftest import short_base  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)


def _spec(event_s: float) -> dict:
    base = short_base(0.4)
    base["events"] = [{"time_s": event_s, "kind": "payload_mass_kg", "value": 3.0}]
    return {
        "name": "seeded", "base": base, "controllers": ["ctc"], "seed": 0,
        "objective": {"metric": "band_rad", "aggregate": "mean"},
        "budget": {"trials": 2, "batch_size": 2, "start_at_base": False},
        "search": {"ctc": {"gains.kd": {"low": 50.0, "high": 2000.0, "log": True},
                           "gains.lam": {"low": 5.0, "high": 200.0, "log": True}}},
    }


def _proposals(spec: TuneSpec, out) -> list[dict]:
    tune(spec, out, workers=1, validate=False)
    study = optuna.load_study(study_name="ctc", storage=study_storage(out))
    return [t.params for t in sorted(study.get_trials(), key=lambda t: t.number)]


def test_two_tunes_differing_only_in_their_experiment_propose_different_points(tmp_path):
    a, b = TuneSpec.from_dict(_spec(0.2)), TuneSpec.from_dict(_spec(0.3))
    assert a.seed == b.seed and a.search == b.search
    pa, pb = _proposals(a, tmp_path / "a"), _proposals(b, tmp_path / "b")
    assert len(pa) == len(pb) == 2
    for x, y in zip(pa, pb):
        assert all(x[k] != y[k] for k in x), (x, y)  # not one coordinate shared


def test_the_seed_of_a_shipped_tune_does_not_depend_on_where_its_file_lies(tmp_path):
    from armtrack.experiments import tuned

    src = tuned.tune_file("load_change")
    copies = []
    for name in ("one", "two"):
        d = tmp_path / name
        d.mkdir()
        for f in src.parent.glob("*.toml"):  # the tune file and the scenario it names
            shutil.copy(f, d / f.name)
        copies.append(TuneSpec.from_toml(d / src.name))
    # the seed is taken of the hash (the same study proposing the same points in any worker
    # count is test_tune.py's test_the_study_is_the_same_for_any_worker_count)
    assert copies[0].hash == copies[1].hash == TuneSpec.from_toml(src).hash
