"""RebuiltCmaEs: CMA-ES whose state is a function of the study's trials and the seed."""

import math

import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("cmaes")

from armtrack.studies.cma import RebuiltCmaEs  # noqa: E402
from armtrack.studies.tunefile import ParamRange  # noqa: E402

optuna.logging.set_verbosity(optuna.logging.WARNING)
BOX = {"x": ParamRange(low=1.0, high=100.0, log=True), "y": ParamRange(low=-1.0, high=1.0)}


def _objective(p):  # minimum 0 at x = 10, y = 0.25
    return (math.log10(p["x"]) - 1.0) ** 2 + (p["y"] - 0.25) ** 2


def _study(trials: int, batch: int = 3):
    """A study asked in batches, each with a new sampler seeded by the trials so far (as the tuner does)."""
    study = optuna.create_study(direction="minimize")
    dists = RebuiltCmaEs(BOX, 0).infer_relative_search_space(study, None)
    while len(study.trials) < trials:
        study.sampler = RebuiltCmaEs(BOX, seed=1000 + len(study.trials))
        asked = [study.ask(dists) for _ in range(batch)]
        for t in asked:
            study.tell(t, _objective(t.params))
    return study


def test_the_same_trials_and_seed_give_the_same_asks():
    a, b = _study(30), _study(30)
    assert [t.params for t in a.trials] == [t.params for t in b.trials]


def test_it_converges_on_a_smooth_bowl_and_stays_in_the_box():
    study = _study(90)
    assert all(1.0 <= t.params["x"] <= 100.0 and -1.0 <= t.params["y"] <= 1.0 for t in study.trials)
    assert study.best_value < 1e-3
    last = study.trials[-6:]
    assert all(_objective(t.params) < 1e-2 for t in last)  # the population has moved to the minimum


def test_the_state_counts_complete_trials_a_population_at_a_time():
    study = _study(13)
    s = RebuiltCmaEs(BOX, seed=0)
    pop = s.rebuild([]).population_size
    assert pop == 6
    assert s.rebuild(study.trials[:pop - 1]).generation == 0
    assert s.rebuild(study.trials[:2 * pop]).generation == 2
    # a pruned or failed trial is not a member of a population
    pruned = optuna.create_study()
    for t in study.trials[:pop]:
        pruned.add_trial(optuna.trial.create_trial(params=t.params, distributions=t.distributions,
                                                   state=optuna.trial.TrialState.PRUNED))
    assert s.rebuild(pruned.trials).generation == 0
