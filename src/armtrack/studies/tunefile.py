"""Tune files: which controllers to tune over which box, on which plants, for which
objective. See :mod:`armtrack.studies.tuning` for the file format."""

from __future__ import annotations

import copy
import difflib
import hashlib
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

from pydantic import Field, ValidationError, model_validator

from armtrack import control
from armtrack._schema import StrictModel
from armtrack.scenario import SHARED_GAINS
from armtrack.studies.filecheck import TuneError, check_tune_top, tune_did_you_mean
from armtrack.studies.sweep import Sweep, SweepError, canonical_json

__all__ = ["TuneError", "TuneSpec", "ParamRange", "AGGREGATES", "SAMPLERS"]

AGGREGATES = ("mean", "p95", "worst")
SAMPLERS = ("tpe", "cmaes")




class ParamRange(StrictModel):
    """One searched parameter: ``low`` ≤ x ≤ ``high``, sampled on a log scale if ``log``."""

    low: float
    high: float
    log: bool = False

    @model_validator(mode="after")
    def _check(self):
        if not (math.isfinite(self.low) and math.isfinite(self.high)):
            raise ValueError(f"low and high must be finite, got low = {self.low}, high = {self.high}")
        if not self.high > self.low:
            raise ValueError(f"high must be > low, got low = {self.low}, high = {self.high}")
        if self.log and not self.low > 0:
            raise ValueError(f"log = true needs low > 0, got low = {self.low}")
        return self


class Objective(StrictModel):
    metric: str
    aggregate: Literal["mean", "p95", "worst"] = "mean"


class Budget(StrictModel):
    trials: int = Field(default=40, ge=1)
    batch_size: int | None = Field(default=None, ge=1)
    start_at_base: bool = True


class SamplerModel(StrictModel):
    name: Literal["tpe", "cmaes"] = "tpe"
    penalty: float | None = Field(default=None, gt=0)


def _model(cls, data, where: str):
    if not isinstance(data, dict):
        raise TuneError(f"{where}: must be a table, got {data!r}")
    for key in data:
        if key not in cls.model_fields:
            raise TuneError(f"{where}.{key}: unknown key{tune_did_you_mean(key, cls.model_fields)}")
    try:
        return cls.model_validate(data)
    except ValidationError as exc:
        first = exc.errors()[0]
        loc = ".".join(str(p) for p in first["loc"])
        msg = first["msg"].replace("Input should be", "must be").replace("Value error, ", "")
        msg = msg.replace("greater than or equal to", ">=").replace("greater than", ">")
        got = "" if first["type"] == "value_error" else f", got {first.get('input')!r}"
        return _raise(f"{where}{'.' + loc if loc else ''}: {msg}{got}")


def _raise(msg: str):
    raise TuneError(msg)


@dataclass(frozen=True, eq=False)
class TuneSpec:
    """A validated tune file: build with :meth:`from_toml` or :meth:`from_dict`.

    Attributes
    ----------
    name : str
    controllers : tuple of str
    search : dict, controller -> {dot-path key: ParamRange} (file order)
    metric, aggregate : the objective (lower is better), aggregated over a trial's draws
    status_ok : bool, every draw of a feasible trial ends ``ok``
    caps : dict, metric name -> largest value a draw may have [the metric's unit]
    trials : int, finished (complete or pruned) trials per controller
    batch_size : int or None, trials asked together (None: 2 × workers)
    start_at_base : bool, the first trial is the base scenario's values (where they lie in the box)
    sampler : "tpe" or "cmaes"; penalty : the value CMA-ES is told for an infeasible trial
    seed : int, the samplers' seed
    draws, validation_draws : plants per trial, held-out plants
    validation_seed : int, the held-out draws' Monte Carlo seed (≠ the tuning draws')
    sweep : Sweep, the tuning plants (its base, controllers, draws and metrics)
    validation_mc : dict or None, the held-out ``[monte_carlo]`` table
    data : dict, the normalized tune file (what :attr:`hash` is taken of, trials left out)
    """

    name: str
    controllers: tuple[str, ...]
    search: dict
    metric: str
    aggregate: str
    status_ok: bool
    caps: dict
    trials: int
    batch_size: int | None
    start_at_base: bool
    sampler: str
    penalty: float | None
    seed: int
    draws: int
    validation_draws: int
    validation_seed: int | None
    sweep: Sweep = field(repr=False)
    validation_mc: dict | None = field(repr=False)
    data: dict = field(repr=False)
    source: Path | None = field(default=None, repr=False)

    @classmethod
    def from_toml(cls, path) -> "TuneSpec":
        """Read and validate a tune file (its ``base`` and ``sweep`` paths are relative to it)."""
        from armtrack._files import read_toml

        p = Path(path)
        spec = cls.from_dict(read_toml(p, "tune", TuneError), base_dir=p.parent)
        object.__setattr__(spec, "source", p)
        return spec

    @classmethod
    def from_dict(cls, data: dict, base_dir: Path | None = None) -> "TuneSpec":
        """Validate a tune file given as a dict."""
        name = check_tune_top(data)
        base_dir = Path(base_dir) if base_dir is not None else None
        sweep, draws, vdraws, vseed, vmc = _plants(data, base_dir, name)
        ctrls = sweep.controllers
        names = _metric_names(sweep)
        if "objective" not in data:
            raise TuneError("objective: required table is missing (metric = a metric name, aggregate = mean|p95|worst)")
        obj = _model(Objective, data["objective"], "objective")
        _metric_name(names, "objective.metric", obj.metric)
        status_ok, caps = _constraints(data, names)
        budget, sampler = _budget_and_sampler(data, obj)
        search = _search(data, ctrls, sweep)
        seed = data.get("seed", 0)
        norm = {
            "name": name, "plants": sweep.normalized(), "objective": obj.model_dump(),
            "constraints": {"status_ok": status_ok, **caps},
            "batch_size": budget.batch_size, "start_at_base": budget.start_at_base, "sampler": sampler.model_dump(), "seed": seed, "draws": draws,
            "validation_draws": vdraws, "validation_seed": vseed,
            "search": {c: {k: r.model_dump() for k, r in s.items()} for c, s in search.items()},
        }
        return cls(name, ctrls, search, obj.metric, obj.aggregate, status_ok, caps, budget.trials,
                   budget.batch_size, budget.start_at_base, sampler.name, sampler.penalty, seed, draws, vdraws, vseed, sweep, vmc, norm)

    @property
    def hash(self) -> str:
        """Hash of everything but the budget: more trials extend a study, anything else is another."""
        return hashlib.sha256(canonical_json(self.data).encode()).hexdigest()[:32]

    def base_point(self, controller: str) -> dict | None:
        """The base scenario's values of ``controller``'s searched keys, or None if one is
        not a single number inside its box."""
        from armtrack.studies.sweep import _get

        d = self.sweep.spec_at(controller, {}, 0).scenario_dict
        point = {}
        for key, r in self.search[controller].items():
            v = _get(d, key)
            if isinstance(v, list) and v and all(x == v[0] for x in v):
                v = v[0]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not r.low <= v <= r.high:
                return None
            point[key] = float(v)
        return point

    def objective_definition(self) -> dict:
        """The objective metric's spec as resolved on the base scenario
        (:meth:`MetricSpec.as_dict`: its kind, window, joints...): what
        ``definition_sha256`` in tuned-gains data is the sha256 of (as sorted, compact JSON)."""
        from armtrack.scenario import parse_scenario, resolve
        from armtrack.scenario.metrics import default_metric_specs, resolve_specs

        sc = resolve(parse_scenario(copy.deepcopy(self.sweep.base)), base_dir=self.sweep.base_dir)
        named = self.sweep.metric_specs()
        specs = resolve_specs(named, sc) if named else default_metric_specs(sc)
        head = self.metric.split(".j")[0]
        s = next(s for s in specs if s.name == head)
        return s.as_dict()


def _param(c: str, key: str, v, sweep: Sweep) -> ParamRange:
    from armtrack.scenario import ScenarioError, parse_scenario, resolve

    where = f'search.{c}."{key}"'
    head, _, rest = key.partition(".")
    if head == "gains":
        if rest not in SHARED_GAINS:
            raise TuneError(f"{where}: unknown shared gain{tune_did_you_mean(rest, control.gains_used(c))}")
        if rest == "tau_limit":
            raise TuneError(f"{where}: tau_limit is the drives' limit, not a gain to tune")
        used = control.gains_used(c)
        if rest not in used:
            raise TuneError(f"{where}: {c} does not use gains.{rest} (its law reads {', '.join(used)}); "
                            "tune only the gains it uses")
    elif head == "controller":
        own = [p for p in control.param_fields(c) if p not in SHARED_GAINS]
        if rest in SHARED_GAINS:
            raise TuneError(f"{where}: {rest} is a shared gain; write \"gains.{rest}\"")
        if rest not in own:
            raise TuneError(f"{where}: {c} has no parameter {rest!r}{tune_did_you_mean(rest, own)}")
    r = _model(ParamRange, v, where)
    for end in ("low", "high"):
        d = sweep.spec_at(c, {key: getattr(r, end)}, 0).scenario_dict
        try:
            resolve(parse_scenario(d), base_dir=sweep.base_dir)
        except ScenarioError as exc:
            raise TuneError(f"{where}.{end}: {exc}") from None
    return r



# ------------------------------------------------------------------ TuneSpec.from_dict's steps
def _plants_table(data: dict, base_dir: Path | None) -> dict:
    """The sweep table of the tuning plants: a sweep file's base / Monte Carlo / metrics, or
    the tune file's base, the tune file's own keys winning."""
    from armtrack._files import read_toml

    sw: dict = {}
    if "sweep" in data:
        if "base" in data:
            raise TuneError("sweep: give either base (a scenario) or sweep (a sweep file), not both")
        sp = data["sweep"]
        if not isinstance(sp, str):
            raise TuneError(f"sweep: must be a sweep file path, got {sp!r}")
        path = Path(sp) if Path(sp).is_absolute() or base_dir is None else base_dir / sp
        if not path.is_file():
            from armtrack._files import missing_file

            raise TuneError(f"sweep: sweep {missing_file(path)}")
        sw = read_toml(path, "sweep", TuneError)
        if isinstance(sw.get("base"), str) and not Path(sw["base"]).is_absolute():
            sw["base"] = str((path.parent / sw["base"]).resolve())
        sw = {k: sw[k] for k in ("base", "controllers", "overrides", "monte_carlo", "metrics") if k in sw}
    elif "base" not in data:
        raise TuneError("base: required key is missing (a scenario file path or an inline scenario table; "
                        "or sweep = a sweep file, for its base and Monte Carlo plants)")
    else:
        sw["base"] = data["base"]
        if isinstance(sw["base"], str) and base_dir is not None and not Path(sw["base"]).is_absolute():
            sw["base"] = str((base_dir / sw["base"]).resolve())
    for key in ("controllers", "overrides", "monte_carlo", "metrics"):
        if key in data:
            sw[key] = copy.deepcopy(data[key])
    return sw


def _plants(data: dict, base_dir: Path | None, name: str):
    """The tuning plants as a Sweep and the held-out ones: ``(sweep, draws, validation
    draws, validation seed or None, held-out [monte_carlo] table or None)``."""
    draws = data.get("draws", 16)
    vdraws = data.get("validation_draws", 64)
    sw = _plants_table(data, base_dir)
    mc = sw.get("monte_carlo")
    if mc is not None:
        if not isinstance(mc, dict):
            raise TuneError(f"monte_carlo: must be a table, got {mc!r}")
        mc = dict(mc)
        if "samples" in mc and "monte_carlo" in data and "samples" in data["monte_carlo"]:
            raise TuneError("monte_carlo.samples: a tune file sets its plants with draws (per trial) and "
                            "validation_draws (held out); remove samples")
        mc.pop("samples", None)
        mc_seed = mc.get("seed", 0)
        vseed = data.get("validation_seed", (mc_seed + 1) if isinstance(mc_seed, int) else 1)
        if vseed == mc_seed:
            raise TuneError(f"validation_seed: must differ from monte_carlo.seed ({mc_seed}): the held-out "
                            "plants must not be the tuning plants")
        sw["monte_carlo"] = {**mc, "samples": draws}
        vmc = {**mc, "seed": vseed, "samples": vdraws}
    else:
        vseed, vmc = None, None
        draws = 1
    sw["name"] = name or "tune"
    objective = data.get("objective")
    if isinstance(objective, dict) and isinstance(objective.get("metric"), str):
        # the store ranks its runs by the objective, so that sweep-report shows it
        sw["metrics"] = {**(sw.get("metrics") or {}), "primary": objective["metric"].split(".j")[0]}
    try:
        sweep = Sweep.from_dict(sw, base_dir=base_dir)
    except SweepError as exc:
        msg = str(exc)
        if msg.startswith("metrics.primary:"):
            msg = "objective.metric:" + msg.split(":", 1)[1]
        raise TuneError(msg) from None
    return sweep, draws, vdraws, vseed, vmc


def _metric_names(sweep: Sweep) -> set:
    """The metrics the objective and the caps may name (``name`` and ``name.jK``)."""
    from armtrack.scenario import parse_scenario, resolve
    from armtrack.scenario.metrics import SCALAR_KINDS, SCALAR_METRICS, default_metric_specs

    base_sc = resolve(parse_scenario(copy.deepcopy(sweep.base)), base_dir=sweep.base_dir)
    specs = sweep.metric_specs() or default_metric_specs(base_sc)
    n = base_sc.robot.dof
    names = set()
    for s in specs:
        names.add(s.name)
        if s.kind not in SCALAR_KINDS and s.name not in SCALAR_METRICS:
            names.update(f"{s.name}.j{j}" for j in range(1, n + 1))
    return names


def _metric_name(names: set, where: str, m: str) -> str:
    if m not in names:
        top = sorted(x for x in names if ".j" not in x)
        hint = difflib.get_close_matches(m, top, n=1)
        raise TuneError(f"{where}: {m!r} is not a metric of this tune"
                        + (f" (did you mean '{hint[0]}'?)" if hint else "") + f"; valid: {', '.join(top)}")
    return m


def _constraints(data: dict, names: set):
    """``[constraints]``: ``(status_ok, {metric: cap})``."""
    cons = data.get("constraints", {})
    if not isinstance(cons, dict):
        raise TuneError(f"constraints: must be a table, got {cons!r}")
    status_ok = cons.get("status_ok", True)
    if not isinstance(status_ok, bool):
        raise TuneError(f"constraints.status_ok: must be true or false, got {status_ok!r}")
    caps = {}
    for key, v in cons.items():
        if key == "status_ok":
            continue
        if key not in names:
            raise TuneError(f"constraints.{key}: unknown key; a cap is a metric name"
                            + tune_did_you_mean(key, ["status_ok", *(x for x in names if '.j' not in x)]))
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise TuneError(f"constraints.{key}: a cap must be a finite number >= 0, got {v!r}")
        caps[key] = float(v)
    return status_ok, caps


def _budget_and_sampler(data: dict, obj):
    """``[budget]`` and ``[sampler]`` (a penalty for CMA-ES, none for TPE)."""
    budget = _model(Budget, data.get("budget", {}), "budget")
    sampler = _model(SamplerModel, data.get("sampler", {}), "sampler")
    if sampler.name == "cmaes" and sampler.penalty is None:
        raise TuneError("sampler.penalty: CMA-ES has no constraints; an infeasible trial is told to it as this "
                        f"value of {obj.metric}, which must be worse than any feasible one (e.g. 1.0 for an "
                        "error in rad)")
    if sampler.name == "tpe" and sampler.penalty is not None:
        raise TuneError("sampler.penalty: only for name = \"cmaes\" (TPE ranks an infeasible trial below every "
                        "feasible one: it is pruned)")
    return budget, sampler


def _search(data: dict, ctrls, sweep: Sweep) -> dict:
    """``[search.<controller>]``: one table of dot-path keys per controller of the sweep."""
    raw = data.get("search")
    if not isinstance(raw, dict) or not raw:
        raise TuneError("search: required; one table per controller, e.g. [search.afnnc] "
                        "\"gains.kd\" = { low = 100.0, high = 2000.0, log = true }")
    for c in raw:
        if c not in ctrls:
            raise TuneError(f"search.{c}: {c!r} is not one of the controllers {list(ctrls)}")
    search = {}
    for c in ctrls:
        if c not in raw:
            raise TuneError(f"search.{c}: missing; give the parameters to tune for {c} "
                            f"(its gains: {', '.join('gains.' + g for g in control.gains_used(c))})")
        table = raw[c]
        if not isinstance(table, dict) or not table:
            raise TuneError(f"search.{c}: must be a non-empty table of dot-path keys")
        search[c] = {key: _param(c, key, v, sweep) for key, v in table.items()}
    return search
