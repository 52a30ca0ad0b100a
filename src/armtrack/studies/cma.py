"""CMA-ES for the tuner, its state rebuilt from the study's stored trials (never stored).

Optuna's ``CmaEsSampler`` keeps its optimizer pickled in the trials' system attributes of
the storage and unpickles it to go on, so resuming a tune folder would run whatever a
crafted study file holds. This sampler stores nothing: at the first ask of a batch it
builds a :class:`cmaes.CMA` (the package Optuna's sampler drives) in the unit cube of the
box (log scale for ``log`` ranges), mean at the centre and step 1/6 as Optuna's, tells it
the study's complete trials in trial order, a population at a time (a partial last
population waits for the next batches), and asks the batch from it. ``tell`` draws no
random numbers, and the ``cmaes`` generator is seeded with the batch's seed, so the same
stored trials and seed give the same state and the same asks: a resumed or extended
study is the one an undisturbed tune gives.

Pruned trials are left out (their value is a bound, not a value), as Optuna's sampler
does with ``consider_pruned_trials=False``; an infeasible trial is stored complete with
the tune's penalty, so CMA-ES ranks it last. Unlike Optuna's sampler, a population is the
next complete trials in order, whichever state asked them (the base trial, a trial asked
just before the previous population was told), not only those asked from the current
state: nothing is wasted, and nothing but the trials is needed to rebuild it.
"""

from __future__ import annotations

import math

import numpy as np
import optuna
from optuna.distributions import FloatDistribution
from optuna.trial import TrialState

__all__ = ["RebuiltCmaEs"]


class RebuiltCmaEs(optuna.samplers.BaseSampler):
    """CMA-ES over a box, rebuilt from the study's complete trials at each new sampler.

    Parameters
    ----------
    search : dict
        Parameter name -> range with ``low``, ``high``, ``log`` (a tune file's
        :class:`~armtrack.studies.tunefile.ParamRange`, or an Optuna ``FloatDistribution``).
    seed : int
        Seed of the asks of this sampler (the tuner gives each batch its own).
    """

    def __init__(self, search: dict, seed: int):
        self._dists = {k: FloatDistribution(float(r.low), float(r.high), log=bool(r.log)) for k, r in search.items()}
        self._seed = int(seed)
        self._cma = None

    # ------------------------------------------------------------------ the unit cube
    def _ends(self, d: FloatDistribution) -> tuple[float, float]:
        return (math.log(d.low), math.log(d.high)) if d.log else (d.low, d.high)

    def _to_unit(self, params: dict) -> np.ndarray:
        u = []
        for k, d in self._dists.items():
            lo, hi = self._ends(d)
            v = math.log(params[k]) if d.log else float(params[k])
            u.append((v - lo) / (hi - lo))
        return np.clip(np.array(u, dtype=float), 0.0, 1.0)

    def _from_unit(self, u: np.ndarray) -> dict:
        out = {}
        for x, (k, d) in zip(u, self._dists.items()):
            lo, hi = self._ends(d)
            v = lo + float(np.clip(x, 0.0, 1.0)) * (hi - lo)
            out[k] = min(max(math.exp(v) if d.log else v, d.low), d.high)  # exp(log(high)) may pass high
        return out

    # ------------------------------------------------------------------ the state
    def rebuild(self, trials) -> "cmaes.CMA":  # noqa: F821
        """A CMA told ``trials`` (frozen trials, in trial order), a population at a time.

        Only complete trials with a finite value and every parameter count; the others are
        skipped. The result's ``generation`` is the number of populations told.
        """
        import cmaes

        n = len(self._dists)
        cma = cmaes.CMA(mean=np.full(n, 0.5), sigma=1.0 / 6.0, bounds=np.array([[0.0, 1.0]] * n),
                        seed=self._seed, n_max_resampling=10 * n)
        population = []
        for t in trials:
            if t.state != TrialState.COMPLETE or t.value is None or not math.isfinite(t.value):
                continue
            if any(k not in t.params for k in self._dists):
                continue
            population.append((self._to_unit(t.params), float(t.value)))
            if len(population) == cma.population_size:
                cma.tell(population)
                population = []
        return cma

    # ------------------------------------------------------------------ Optuna's sampler interface
    def infer_relative_search_space(self, study, trial) -> dict:
        return dict(self._dists)

    def sample_relative(self, study, trial, search_space: dict) -> dict:
        if not search_space:
            return {}
        if self._cma is None:  # once per sampler: its asks then follow one generator
            self._cma = self.rebuild(study.get_trials(deepcopy=False, states=(TrialState.COMPLETE,)))
        return self._from_unit(self._cma.ask())

    def sample_independent(self, study, trial, param_name, param_distribution):
        raise RuntimeError(f"RebuiltCmaEs: {param_name!r} is not in its box (a bug in armtrack: every parameter of a "
                           "tune is sampled by CMA-ES)")
