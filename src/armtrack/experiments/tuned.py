"""Each controller's own gains for the comparisons, read from ``tuned_gains.toml``.

The file (written by the tuner) maps experiment -> controller -> dotted scenario
overrides, with a ``[meta]`` table: the armtrack version and command that produced it,
the tuner's seed, and per experiment the tune file (``tune_file``, ``tune_hash``: its
:attr:`~armtrack.studies.TuneSpec.hash`, of everything but the budget), the objective
(``metric``, ``aggregate``, ``definition_sha256``: the hash of the objective metric's
definition), the budget
(``trials``, ``draws``, ``validation_draws``) and ``on_edge`` (controller -> the keys whose
best lies on the edge of its box; absent when none does). ``meta.placeholder
= true`` marks a file that holds the shipped gains, not tuned ones. ``[meta.studies.
<experiment>.<controller>]`` records how each study got to its best: ``best_trial``
(the Optuna trial number of the best, in ``tune.journal``) and ``best_so_far`` (the best
feasible value of the objective after each finished trial, in trial order; ``inf``
before the first feasible one); :func:`convergence` reads it.

:func:`build` makes the file's contents from finished tunes of the shipped tune files
(:data:`TUNE_FILES`), :func:`write` writes it (``armtrack reproduce --retune``).
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from armtrack.errors import InputError

__all__ = ["TunedGains", "Convergence", "load", "convergence", "definition_sha256", "EXPERIMENTS", "DATA_FILE",
           "TUNE_FILES", "build", "build_arms", "arm_tune_file", "tune_file", "write"]

#: The experiments a tuned-gains file covers.
EXPERIMENTS = ("friction_step", "load_change")
#: Name of the shipped file inside ``armtrack.experiments``.
DATA_FILE = "tuned_gains.toml"
#: The tune file of each experiment (shipped in ``armtrack.scenario``'s examples).
TUNE_FILES = {"friction_step": "tune_friction_step", "load_change": "tune_load_change_robust"}


@dataclass(frozen=True)
class TunedGains:
    """A tuned-gains file, read.

    Attributes
    ----------
    source : where it was read from (a path, or ``package:tuned_gains.toml``)
    placeholder : True for a file holding the shipped gains
    seed : the tuner's seed (the draws of ``reproduce`` must use another)
    meta : the whole ``[meta]`` table
    overrides : ``{experiment: {controller: {dotted key: value}}}``
    arms : ``{arm: {experiment: {controller: {dotted key: value}}}}``, the other arms'
        bests (``[arms.<arm>.<experiment>.<controller>]``; "Beyond the paper"); a
        controller without a feasible trial is absent here and named in
        ``meta.arms.<arm>.objectives.<experiment>.infeasible``
    """

    source: str
    placeholder: bool
    seed: int | None
    meta: dict = field(repr=False)
    overrides: dict = field(repr=False)
    arms: dict = field(default_factory=dict, repr=False)


@dataclass(frozen=True)
class Convergence:
    """How one study reached its best.

    Attributes
    ----------
    best_trial : int
        The Optuna trial number of the best (trial 0 is the base scenario's gains when
        the tune file starts at them).
    best_so_far : tuple of float
        The best feasible value of the objective after each finished (complete or pruned)
        trial, in trial order [the objective's unit]; ``inf`` until the first feasible one.
    """

    best_trial: int
    best_so_far: tuple[float, ...]

    @property
    def trials(self) -> int:
        """Finished trials (the budget)."""
        return len(self.best_so_far)

    @property
    def found_after(self) -> int:
        """Finished trials after which the final best was first reached (1-based): the
        rest of the budget never improved on it."""
        return self.best_so_far.index(self.best_so_far[-1]) + 1


def convergence(tuned: TunedGains, experiment: str, controller: str) -> Convergence | None:
    """The convergence of ``controller``'s study for ``experiment`` recorded in ``tuned``
    (``[meta.studies.<experiment>.<controller>]``), or None when the file does not record
    it (a placeholder, or a file written before it was recorded).

    Raises
    ------
    InputError
        naming the key, when the record is not a trial number and a list of numbers.
    """
    rec = ((tuned.meta.get("studies") or {}).get(experiment) or {}).get(controller)
    if rec is None:
        return None
    where = f"tuned gains: {tuned.source}: [meta.studies.{experiment}.{controller}]"
    if not isinstance(rec, dict):
        raise InputError(f"{where}: must be a table (best_trial, best_so_far), got {rec!r}")
    best, path = rec.get("best_trial"), rec.get("best_so_far")
    if not isinstance(best, int) or isinstance(best, bool) or best < 0:
        raise InputError(f"{where} best_trial: must be a trial number >= 0, got {best!r}")
    if (not isinstance(path, list) or not path
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and not math.isnan(v) for v in path)):
        raise InputError(f"{where} best_so_far: must be a non-empty list of numbers (inf before a feasible trial), "
                         f"got {path!r}")
    if any(b > a for a, b in zip(path, path[1:])):
        raise InputError(f"{where} best_so_far: a best so far never rises, got {path!r}")
    return Convergence(best, tuple(float(v) for v in path))


def load(path=None, controllers=None) -> TunedGains:
    """Read ``path`` (default the file shipped in :mod:`armtrack.experiments`).

    Raises
    ------
    InputError
        naming the key, when an experiment or one of ``controllers`` is missing or an
        override is not a dotted ``section.key``.
    """
    if path is None:
        text = resources.files("armtrack.experiments").joinpath("tuned_gains.toml").read_text(encoding="utf-8")
        source = "package:tuned_gains.toml"
    else:
        p = Path(path)
        if not p.is_file():
            raise InputError(f"tuned gains: file {str(p)!r} does not exist")
        text, source = p.read_text(encoding="utf-8"), str(p)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"tuned gains: {source}: not valid TOML ({exc})") from None
    meta = data.get("meta", {})
    over = {}
    for exp in EXPERIMENTS:
        table = data.get(exp)
        if not isinstance(table, dict):
            raise InputError(f"tuned gains: {source}: no [{exp}.<controller>] table; give each controller's overrides")
        for c in controllers or table:
            if c not in table:
                raise InputError(f"tuned gains: {source}: [{exp}.{c}] is missing")
            _check_overrides(source, f"{exp}.{c}", table[c])
        over[exp] = {c: dict(table[c]) for c in (controllers or table)}
    arms = {}
    for arm, exps in (data.get("arms") or {}).items():
        for exp, table in (exps or {}).items():
            if exp not in EXPERIMENTS or not isinstance(table, dict):
                raise InputError(f"tuned gains: {source}: [arms.{arm}.{exp}] is not one of the experiments "
                                 f"{', '.join(EXPERIMENTS)}")
            for c, o in table.items():
                _check_overrides(source, f"arms.{arm}.{exp}.{c}", o)
            arms.setdefault(arm, {})[exp] = {c: dict(o) for c, o in table.items()}
    seed = meta.get("seed")
    return TunedGains(source, bool(meta.get("placeholder", False)), seed if isinstance(seed, int) else None, meta, over,
                      arms)


def _check_overrides(source: str, where: str, table) -> None:
    if not isinstance(table, dict):
        raise InputError(f"tuned gains: {source}: [{where}] must be a table of dotted overrides, got {table!r}")
    for key in table:
        if key.count(".") < 1 or key.split(".", 1)[0] not in ("gains", "controller", "plant"):
            raise InputError(f"tuned gains: {source}: [{where}] key {key!r} is not a dotted override "
                             "such as \"gains.kd\" or \"controller.gamma_w\"")


def definition_sha256(metric: str, spec: dict, aggregate: str) -> str:
    """The hash of an objective's definition: the metric's name, its spec (kind, window,
    joints...) and the aggregate over draws, as canonical JSON."""
    text = json.dumps({"metric": metric, "spec": spec, "aggregate": aggregate}, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def tune_file(experiment: str) -> Path:
    """The shipped tune file of ``experiment``."""
    from armtrack.scenario import builtin_scenario_path

    return builtin_scenario_path(TUNE_FILES[experiment])


def build(out_dirs: dict, *, command: str) -> dict:
    """The tuned-gains data of finished tunes: ``out_dirs`` = ``{experiment: tune folder}``,
    each tuned with :func:`tune_file` of its experiment.

    Raises
    ------
    InputError
        If a folder was tuned with another tune file, or a controller has no feasible trial.
    """
    from armtrack import __version__

    data: dict = {"meta": {"armtrack_version": __version__, "command": command, "objectives": {}, "studies": {}}}
    for exp, out in out_dirs.items():
        spec, summary = _finished(out, tune_file(exp), TUNE_FILES[exp])
        for c, e in summary["controllers"].items():
            if e.get("best") is None:  # a file without it would silently drop the controller
                raise InputError(f"{out}: {c} has no feasible trial in {summary['budget']} trials; every controller "
                                 "needs a best: extend the tune (--trials) or change its box in the tune file")
        data["meta"]["seed"] = spec.seed
        data["meta"]["objectives"][exp], data[exp], data["meta"]["studies"][exp] = _entries(
            spec, summary, f"examples/{TUNE_FILES[exp]}.toml")
    return data


def arm_tune_file(arm: str, experiment: str) -> Path:
    """The shipped tune file of ``experiment`` on ``arm`` ("Beyond the paper")."""
    from armtrack.scenario import builtin_scenario_path

    return builtin_scenario_path(f"tune_{arm}_{experiment}")


def build_arms(out_dirs: dict, *, command: str) -> dict:
    """The other arms' part of a tuned-gains file: ``out_dirs`` = ``{(arm, experiment):
    tune folder}``, each tuned with :func:`arm_tune_file`; returns ``{"arms": {arm: {exp:
    {controller: overrides}}}, "meta": {"command": …, arm: {"objectives": …, "studies":
    …}}}`` (the file's ``[arms]`` and ``[meta.arms]``). A controller with no feasible trial
    is a finding on that arm, not an error: it is left out of ``arms`` and named with the
    reason in its objective's ``infeasible``.

    Raises
    ------
    InputError
        If a folder was tuned with another tune file than the shipped one.
    """
    arms: dict = {}
    meta: dict = {"command": command}
    for (arm, exp), out in sorted(out_dirs.items()):
        name = f"tune_{arm}_{exp}"
        spec, summary = _finished(out, arm_tune_file(arm, exp), name)
        obj, gains, studies = _entries(spec, summary, f"examples/{name}.toml")
        none = {c: f"no feasible trial in {summary['budget']}" for c, e in summary["controllers"].items()
                if e.get("best") is None}
        if none:
            obj["infeasible"] = none
        arms.setdefault(arm, {})[exp] = gains
        m = meta.setdefault(arm, {"objectives": {}, "studies": {}})
        m["objectives"][exp], m["studies"][exp] = obj, studies
    return {"arms": arms, "meta": meta}


def _finished(out, path: Path, name: str):
    from armtrack.studies import TuneSpec

    spec = TuneSpec.from_toml(path)
    summary = json.loads((Path(out) / "tune_summary.json").read_text(encoding="utf-8"))
    if summary["hash"] != spec.hash:
        raise InputError(f"{out}: tuned with another tune file than the shipped {name}.toml")
    return spec, summary


def _entries(spec, summary: dict, tune_file_name: str) -> tuple[dict, dict, dict]:
    """One tune's objective record, its controllers' bests and their convergence records
    (controllers without a feasible trial left out of the last two)."""
    found = {c: e for c, e in summary["controllers"].items() if e.get("best") is not None}
    obj = {
        "tune_file": tune_file_name, "tune_hash": spec.hash, "metric": spec.metric, "aggregate": spec.aggregate,
        "definition_sha256": definition_sha256(spec.metric, spec.objective_definition(), spec.aggregate),
        "trials": summary["budget"], "draws": spec.draws, "validation_draws": spec.validation_draws,
    }
    edge = {c: e["best"]["on_edge"] for c, e in found.items() if e["best"].get("on_edge")}
    if edge:  # a best there may lie outside its box: said, never widened
        obj["on_edge"] = edge
    gains = {c: {k: float(v) for k, v in e["best"]["params"].items()} for c, e in found.items()}
    # the summary's convergence rows are [finished count, trial number, best so far or None]
    studies = {c: {"best_trial": int(e["best"]["trial"]),
                   "best_so_far": [math.inf if row[2] is None else float(row[2]) for row in e["convergence"]]}
               for c, e in found.items()}
    return obj, gains, studies


def write(path, data: dict) -> Path:
    """Write tuned-gains ``data`` (from :func:`build`) as TOML."""
    import tomli_w

    path = Path(path)
    path.write_text("# Each controller's tuned best per experiment (armtrack.experiments.tuned); regenerate with\n"
                    f"# {data['meta']['command']}\n" + tomli_w.dumps(data), encoding="utf-8")
    return path
