"""Sweep files: a base scenario, controllers, a parameter grid, Monte Carlo plant draws
and the metrics to record. See :mod:`armtrack.studies` for the file format; its schema
and the messages of its mistakes are :mod:`armtrack.studies.sweepfile`'s, the draws and
the enumeration of runs (their ids, their scenarios) are here."""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator

import numpy as np
from pydantic import ValidationError
from scipy import stats

from armtrack import control
from armtrack._validate import did_you_mean, unknown_name
from armtrack.errors import ArmtrackError, InputError
from armtrack.scenario import SHARED_GAINS, parse_scenario, resolve
from armtrack.scenario.metrics import MetricSpec, resolve_specs
from armtrack.studies.filecheck import SweepError, check_sweep_top
from armtrack.studies.sweepfile import Distribution, MetricEntry, MonteCarloModel, _fmt

__all__ = ["Sweep", "SweepError", "RunSpec", "SCHEMA_VERSION", "MC_PARAMETERS", "file_digests", "plain"]

#: Version of the sweep semantics and of the run store; a store of another version is refused.
#: 3: the default metrics are named as the one metric vocabulary names them (``band_rad``…).
#: 4: the store keeps the sha256 of the robot files and no run lost with its machine.
SCHEMA_VERSION = 4
#: Why each version's stores cannot be read by the next (quoted when an older store is refused).
SCHEMA_CHANGES = {
    3: "since version 3 the default metrics are named as the one metric vocabulary names them",
    4: "since version 4 a store records the sha256 of the robot files its runs read and keeps no run lost "
       "to a worker, the pool or the scheduler as a failure",
}
#: The metric that ranks runs when a sweep names none (one of the default metrics).
DEFAULT_PRIMARY = "steady_state_error_rad"

#: Monte Carlo parameters, each with its own random stream id (adding one distribution
#: never changes the draws of another) and whether it is drawn per joint/link.
MC_PARAMETERS = {
    "link_mass": 1,
    "com_offset": 2,
    "coulomb_friction": 3,
    "viscous_friction": 4,
    "payload": 5,
    "disturbance_amplitude": 6,
    "initial_error": 7,
    "disturbance_phase": 8,
    "reference_waypoints": 9,
}
_AXES = {"x": 0, "y": 1, "z": 2}


# ------------------------------------------------------------------------------ helpers
def canonical_json(obj) -> str:
    """Sorted, compact JSON: the same value always gives the same bytes (hashes, ids)."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def file_digests(paths) -> dict[str, str]:
    """``{path: sha256 hex digest of its bytes}`` for each path (read now), in path order."""
    out = {}
    for p in sorted(map(str, paths)):
        h = hashlib.sha256()
        with open(p, "rb") as f:
            for block in iter(lambda: f.read(1 << 20), b""):
                h.update(block)
        out[p] = h.hexdigest()
    return out


def _hash(obj, n: int = 24) -> str:
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:n]


def _get(d: dict, path: str):
    cur = d
    for part in path.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None
        cur = cur[part]
    return cur


def _set(d: dict, path: str, value) -> None:
    parts = path.split(".")
    cur = d
    for part in parts[:-1]:
        nxt = cur.get(part)
        if not isinstance(nxt, dict):
            nxt = cur[part] = {}
        cur = nxt
    cur[parts[-1]] = value


def plain(obj):
    """numpy scalars/arrays to JSON values."""
    if isinstance(obj, dict):
        return {k: plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return plain(obj.tolist())
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, float) and math.isinf(obj):
        return "inf"
    return obj


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep.

    Attributes
    ----------
    run_id : hash of the resolved scenario, the controller and the (grid, draw) index
    controller : controller name
    index : ``(grid_index, draw_index)``; the draw index pairs the controllers
    params : the varied values (``grid``, ``draw``, grid keys, drawn ``mc.*`` values)
    scenario_dict : the complete scenario of this run (write it as TOML to re-run it)
    """

    run_id: str
    controller: str
    index: tuple[int, int]
    params: dict = field(repr=False)
    scenario_dict: dict = field(repr=False)

    @property
    def grid_index(self) -> int:
        return self.index[0]

    @property
    def draw_index(self) -> int:
        return self.index[1]


# ------------------------------------------------------------------------------ draws
def _draw_numbers(dist: Distribution, rng: np.random.Generator, size: int) -> np.ndarray:
    """``size`` numbers from ``dist`` by inverse CDF of uniforms (bounds truncate exactly)."""
    u = rng.random(size)
    if dist.dist == "uniform":
        return dist.low + (dist.high - dist.low) * u
    if dist.dist == "normal":
        loc, scale, law = dist.mean, dist.std, stats.norm
        transform = lambda z: z  # noqa: E731
        lo = -np.inf if dist.low is None else dist.low
        hi = np.inf if dist.high is None else dist.high
    else:
        loc, scale, law = dist.mu, dist.sigma, stats.norm
        transform = np.exp
        lo = -np.inf if dist.low is None or dist.low <= 0 else math.log(dist.low)
        hi = np.inf if dist.high is None else math.log(dist.high)
    if scale == 0:
        return transform(np.full(size, float(np.clip(loc, lo, hi))))
    a, b = law.cdf((lo - loc) / scale), law.cdf((hi - loc) / scale)
    return transform(loc + scale * law.ppf(a + (b - a) * u))


def _applied(dist: Distribution, nominal, x):
    if dist.apply == "relative":
        return np.asarray(nominal) * (1.0 + x)
    if dist.apply == "factor":
        return np.asarray(nominal) * x
    return x


# ------------------------------------------------------------------------------ sweep
@dataclass(frozen=True, eq=False)
class Sweep:
    """A validated sweep: build with :meth:`from_toml` or :meth:`from_dict`.

    Attributes
    ----------
    name : str
    controllers : tuple of str
    base : dict, the resolved base scenario (every default filled in, overrides applied)
    grid : dict, grid key -> tuple of values (file order)
    grid_mode : "product" or "zip"
    monte_carlo : MonteCarloModel or None
    metrics : dict, the ``[metrics]`` table as given (see :mod:`armtrack.studies`)
    series : bool, also store each run's time series as ``series/<run_id>.npz``
    base_dir : folder relative paths in the base scenario are read from
    """

    name: str
    controllers: tuple[str, ...]
    base: dict = field(repr=False)
    grid: dict = field(repr=False)
    grid_mode: str
    monte_carlo: MonteCarloModel | None = field(repr=False)
    metrics: dict = field(repr=False)
    series: bool = False
    base_dir: Path | None = field(default=None, repr=False)
    _per_controller: dict = field(default=None, repr=False, compare=False)  # type: ignore[assignment]
    _nominal: dict = field(default=None, repr=False, compare=False)  # type: ignore[assignment]
    _files: tuple = field(default=(), repr=False, compare=False)

    # -------------------------------------------------------------- construction
    @classmethod
    def from_toml(cls, path) -> "Sweep":
        """Read and validate a sweep file (its ``base`` path is relative to the file)."""
        from armtrack._files import read_toml

        p = Path(path)
        data = read_toml(p, "sweep", SweepError)  # UTF-8 in any locale, BOM allowed
        return cls.from_dict(data, base_dir=p.parent)

    @classmethod
    def from_dict(cls, data: dict, base_dir: Path | None = None) -> "Sweep":
        """Validate a sweep given as a dict (the contents of a sweep TOML file)."""
        from armtrack.scenario import ScenarioError

        check_sweep_top(data)
        base_dir = Path(base_dir) if base_dir is not None else None
        name = data.get("name", "")
        series = data.get("series", False)
        if not isinstance(series, bool):
            raise SweepError(f"series: must be true or false, got {series!r}")

        # -- base scenario
        if "base" not in data:
            raise SweepError("base: required key is missing (a scenario file path or an inline scenario table)")
        raw_base = data["base"]
        scen_dir = base_dir
        if isinstance(raw_base, str):
            bp = Path(raw_base)
            if not bp.is_absolute() and base_dir is not None:
                bp = base_dir / bp
            if not bp.is_file():
                from armtrack._files import missing_file

                raise SweepError(f"base: scenario {missing_file(bp)}")
            from armtrack._files import read_toml

            base_data = read_toml(bp, "base", SweepError)
            scen_dir = bp.parent.resolve()
        elif isinstance(raw_base, dict):
            base_data = copy.deepcopy(raw_base)
        else:
            raise SweepError(f"base: must be a scenario file path or an inline table, got {raw_base!r}")

        overrides = data.get("overrides", {})
        if not isinstance(overrides, dict):
            raise SweepError(f"overrides: must be a table of dot-path keys, got {overrides!r}")
        # [metrics] keys that are scenario [metrics] windows override the base's
        metrics = data.get("metrics", {})
        if not isinstance(metrics, dict):
            raise SweepError(f"metrics: must be a table, got {metrics!r}")
        scen_metric_keys = {"jump_span_s", "steady_state_window_s", "band_window_s",
                            "convergence_threshold_rad", "approximation_band_nm"}
        for key, value in metrics.items():
            if key in scen_metric_keys:
                base_data.setdefault("metrics", {})[key] = value
        for key, value in overrides.items():
            _set(base_data, key, value)
        try:
            base_sc = resolve(parse_scenario(base_data), base_dir=scen_dir)
        except ScenarioError as exc:
            raise SweepError(f"base: {exc}") from None
        base = plain(base_sc.resolved_dict())

        # -- controllers
        ctrls = data.get("controllers", [base_sc.controller.name])
        if not isinstance(ctrls, list) or not ctrls or not all(isinstance(c, str) for c in ctrls):
            raise SweepError(f"controllers: must be a non-empty list of controller names, got {ctrls!r}")
        for i, c in enumerate(ctrls):
            if c not in control.names():
                raise SweepError(unknown_name(f"controllers[{i}]", "controller", c, control.names()))
        if len(set(ctrls)) != len(ctrls):
            dup = next(c for c in ctrls if ctrls.count(c) > 1)
            raise SweepError(f"controllers: {dup!r} is listed twice")

        # -- grid
        grid_raw = dict(data.get("grid", {}))
        mode = grid_raw.pop("mode", "product")
        if mode not in ("product", "zip"):
            raise SweepError(f"grid.mode: must be 'product' or 'zip', got {mode!r}")
        if "grid" in data and not grid_raw:
            raise SweepError("grid: empty; give at least one dot-path key with a list of values, or drop [grid]")
        grid = {}
        for key, values in grid_raw.items():
            where = f'grid."{key}"'
            if not isinstance(values, list) or not values:
                raise SweepError(f"{where}: must be a non-empty list of values, got {values!r}")
            head = key.split(".", 1)[0]
            if head in ("controller", "gains"):
                pname = key.split(".", 1)[1] if "." in key else ""
                if head == "controller" and pname in SHARED_GAINS:
                    raise SweepError(f"{where}: {pname} is a shared gain; write \"gains.{pname}\"")
                if head == "gains" and pname not in SHARED_GAINS:
                    raise SweepError(unknown_name(where, "shared gain", pname, SHARED_GAINS))
                if head == "controller" and pname == "name":
                    raise SweepError(f"{where}: list the controllers in 'controllers', not in the grid")
                if not any(pname in control.param_fields(c) for c in ctrls):
                    known = sorted({f"controller.{p}" for c in ctrls for p in control.param_fields(c)} - {
                        f"controller.{g}" for g in SHARED_GAINS})
                    raise SweepError(f"{where}: no controller of {ctrls} has a parameter {pname!r}"
                                     + did_you_mean(key, known))
            grid[key] = tuple(values)
        if mode == "zip" and grid:
            lengths = {k: len(v) for k, v in grid.items()}
            if len(set(lengths.values())) > 1:
                raise SweepError(f"grid: mode = \"zip\" needs lists of one length, got {lengths}")

        # -- Monte Carlo
        mc = None
        if "monte_carlo" in data:
            try:
                mc = MonteCarloModel.model_validate(data["monte_carlo"])
            except ValidationError as exc:
                raise SweepError(_fmt("monte_carlo", exc, MonteCarloModel)) from None
            n = base_sc.robot.dof
            for pname in MC_PARAMETERS:
                dist = getattr(mc, pname)
                if dist is None:
                    continue
                where = f"monte_carlo.{pname}"
                if dist.joints is not None:
                    if pname == "payload":
                        raise SweepError(f"{where}.joints: the payload is one value, not per joint")
                    bad = [j for j in dist.joints if not 1 <= j <= n]
                    if bad:
                        raise SweepError(f"{where}.joints: joint {bad[0]} does not exist (the robot has {n} joints, from 1)")
                if dist.axes is not None and pname != "com_offset":
                    raise SweepError(f"{where}.axes: only com_offset has axes")
                if pname == "com_offset" and dist.apply != "absolute":
                    raise SweepError(f"{where}.apply: a centre-of-mass offset is absolute [m], got {dist.apply!r}")
                if pname == "reference_waypoints" and len((base.get("reference") or {}).get("waypoints") or []) < 3:
                    raise SweepError(f"{where}: the base reference has no interior waypoint to perturb")
                if pname in ("disturbance_phase", "reference_waypoints") and dist.apply != "absolute":
                    raise SweepError(f"{where}.apply: {pname} is an offset [rad], give apply = \"absolute\", "
                                     f"got {dist.apply!r}")
                nonneg = pname in ("link_mass", "coulomb_friction", "viscous_friction", "payload")
                if nonneg and dist.apply == "relative" and dist.low is not None and dist.low < -1:
                    raise SweepError(f"{where}.low: a relative draw below -1 gives a negative value, got {dist.low}")
                if nonneg and dist.apply != "relative" and dist.low is not None and dist.low < 0:
                    raise SweepError(f"{where}.low: must be >= 0 for apply = {dist.apply!r}, got {dist.low}")

        # -- metrics
        specs = _metric_specs(metrics, scen_metric_keys)
        metrics_norm = {"primary": metrics.get("primary", DEFAULT_PRIMARY), "named": {s.name: s.as_dict() for s in specs}}
        if metrics_norm["primary"] not in metrics_norm["named"] and specs:
            if metrics_norm["primary"] != DEFAULT_PRIMARY:
                raise SweepError(f"metrics.primary: {metrics_norm['primary']!r} is not one of the named metrics "
                                 f"({', '.join(metrics_norm['named'])})")
            metrics_norm["named"][DEFAULT_PRIMARY] = {"kind": "steady_state"}

        try:  # windows and events inside the base's run (each grid value's: in _prepare)
            resolve_specs(specs, base_sc)
        except ArmtrackError as exc:
            raise SweepError(str(exc)) from None
        sweep = cls(name, tuple(ctrls), base, grid, mode, mc, metrics_norm, series, scen_dir)
        sweep._prepare(base_sc)
        return sweep

    def _prepare(self, base_sc) -> None:
        """Per-controller base dicts and nominal values (cached: runs() is called often)."""
        from armtrack.scenario import ScenarioError

        per = {}
        for c in self.controllers:
            try:
                sc = base_sc.with_controller(c)
            except ScenarioError as exc:
                raise SweepError(f"controllers: {c}: {exc}") from None
            # kept as JSON: json.loads copies a scenario much faster than deepcopy, and
            # the hash of these bytes stands for the base in every run_id
            text = canonical_json(plain(sc.resolved_dict()))
            per[c] = (text, hashlib.sha256(text.encode()).hexdigest())
        object.__setattr__(self, "_per_controller", per)
        robot = base_sc.robot
        nominal = {
            "link_mass_kg": [float(robot.base_model.inertias[i + 1].mass) for i in range(robot.dof)],
            "q_ref0": base_sc.reference(0.0).tolist(),
            "n": robot.dof,
            "n_waypoints": len((self.base.get("reference") or {}).get("waypoints") or []),
        }
        object.__setattr__(self, "_nominal", nominal)
        files = set(base_sc.files_read)
        # every grid value, alone on the base of a controller that has it, must resolve
        for key, values in self.grid.items():
            c = next(c for c in self.controllers if self._applies(key, c))
            for i, v in enumerate(values):
                d = json.loads(per[c][0])
                _set(d, key, v)
                try:
                    point = resolve(parse_scenario(d), base_dir=self.base_dir)
                    resolve_specs(self.metric_specs(), point)  # e.g. a window after this duration_s
                    files.update(point.files_read)
                except ArmtrackError as exc:
                    raise SweepError(f'grid."{key}"[{i}]: {exc}') from None
        object.__setattr__(self, "_files", tuple(sorted(map(str, files))))

    # -------------------------------------------------------------- queries
    def _applies(self, key: str, controller: str) -> bool:
        head, _, rest = key.partition(".")
        if head in ("controller", "gains"):
            return rest in control.param_fields(controller)
        return True

    def grid_points(self, controller: str) -> list[dict]:
        """The grid combinations this controller runs (keys it lacks are left out, so it
        runs once per combination of the other keys)."""
        keys = [k for k in self.grid if self._applies(k, controller)]
        if not self.grid:
            return [{}]
        if self.grid_mode == "product":
            return [dict(zip(keys, vals)) for vals in itertools.product(*(self.grid[k] for k in keys))]
        seen, out = set(), []
        for vals in zip(*self.grid.values()):
            point = {k: v for k, v in zip(self.grid, vals) if k in keys}
            tag = canonical_json(point)
            if tag not in seen:
                seen.add(tag)
                out.append(point)
        return out

    @property
    def files(self) -> tuple[str, ...]:
        """Absolute paths of the files the runs read (URDFs; meshes are never read), sorted:
        a run store keeps their hashes and refuses a changed file."""
        return self._files

    @property
    def n_draws(self) -> int:
        return self.monte_carlo.samples if self.monte_carlo else 1

    def __len__(self) -> int:
        return self.n_draws * sum(len(self.grid_points(c)) for c in self.controllers)

    @property
    def run_cost(self) -> float:
        """A run's work, for progress and its ETA: the base's simulated steps (duration over
        the control step, times the substeps) times its joints (the dynamics' cost per
        step grows about linearly with them). A unit, not seconds."""
        b = self.base
        return b["duration_s"] / b["control_dt_s"] * b["substeps"] * self._nominal["n"]

    @property
    def primary(self) -> str:
        """Name of the metric that ranks runs (lower is better)."""
        return self.metrics["primary"]

    def metric_specs(self) -> tuple[MetricSpec, ...]:
        """The named metrics (unresolved: windows come from each run's scenario); empty
        means the default set (:func:`armtrack.scenario.metrics.default_metric_specs`)."""
        return tuple(_spec(name, entry) for name, entry in self.metrics["named"].items())

    def normalized(self) -> dict:
        """The sweep with its base inlined and resolved: what :attr:`hash` is taken of,
        and what the run store keeps so that a report can rebuild any run."""
        return {
            "schema": SCHEMA_VERSION,
            "name": self.name,
            "base": self.base,
            "controllers": list(self.controllers),
            "grid": {k: list(v) for k, v in self.grid.items()},
            "grid_mode": self.grid_mode,
            "monte_carlo": self.monte_carlo.model_dump(exclude_none=True) if self.monte_carlo else None,
            "metrics": self.metrics,
            "series": self.series,
        }

    @property
    def hash(self) -> str:
        return _hash(self.normalized(), 32)

    @classmethod
    def from_normalized(cls, data: dict, base_dir: Path | None = None) -> "Sweep":
        """Rebuild a sweep from :meth:`normalized` (as a run store keeps it)."""
        raw = {
            "name": data["name"], "base": data["base"], "controllers": data["controllers"],
            "series": data["series"],
        }
        if data["grid"]:
            raw["grid"] = {"mode": data["grid_mode"], **data["grid"]}
        if data["monte_carlo"]:
            raw["monte_carlo"] = data["monte_carlo"]
        m = data["metrics"]
        raw["metrics"] = {"primary": m["primary"], **m["named"]}
        return cls.from_dict(raw, base_dir=base_dir)

    # -------------------------------------------------------------- runs
    def draw(self, draw_index: int) -> dict:
        """The Monte Carlo draw ``draw_index``: ``{parameter: values}`` (raw numbers x of
        each distribution, before they are applied). Depends only on (seed, index)."""
        out = {}
        mc = self.monte_carlo
        if mc is None:
            return out
        n = self._nominal["n"]
        for pname, stream in MC_PARAMETERS.items():
            dist = getattr(mc, pname)
            if dist is None:
                continue
            rng = np.random.default_rng([mc.seed, draw_index, stream])
            size = 1 if pname == "payload" else (3 * n if pname == "com_offset" else n)
            if pname == "reference_waypoints":
                size = n * self._nominal["n_waypoints"]
            out[pname] = _draw_numbers(dist, rng, size)
        return out

    def spec(self, controller: str, grid_index: int, draw_index: int) -> RunSpec:
        """The run of ``controller`` at grid point ``grid_index`` and draw ``draw_index``."""
        points = self.grid_points(controller)
        if controller not in self.controllers:
            raise InputError(f"controller: {controller!r} is not in this sweep's controllers {list(self.controllers)}")
        if not 0 <= grid_index < len(points) or not 0 <= draw_index < self.n_draws:
            raise InputError(f"index: ({grid_index}, {draw_index}) outside the sweep ({len(points)} grid points, {self.n_draws} draws)")
        return self._spec(controller, grid_index, points[grid_index], draw_index, self.draw(draw_index))

    def spec_at(self, controller: str, point: dict, draw_index: int, grid_index: int = 0) -> RunSpec:
        """The run of ``controller`` with dot-path values ``point`` set on its base (as a
        grid point is) at draw ``draw_index``: how a tuner names a trial's runs. Its
        ``run_id`` depends on the values, not on ``grid_index``'s meaning, so the same
        values at the same draw are the same run."""
        if controller not in self.controllers:
            raise InputError(f"controller: {controller!r} is not in this sweep's controllers {list(self.controllers)}")
        if not 0 <= draw_index < self.n_draws:
            raise InputError(f"draw_index: {draw_index} outside the sweep's {self.n_draws} draws")
        return self._spec(controller, grid_index, dict(point), draw_index, self.draw(draw_index))

    def _spec(self, controller, gi, point, di, drawn) -> RunSpec:
        text, base_hash = self._per_controller[controller]
        d = json.loads(text)
        for key, value in point.items():
            _set(d, key, value)
        params: dict[str, Any] = {"grid": gi, "draw": di, **point}
        if drawn:
            params.update(self._apply_draw(d, drawn))
        params = plain(params)
        d["name"] = (d.get("name") or "run") + f" [{controller} grid {gi} draw {di}]"
        # The run's scenario is the controller's base with exactly ``params`` applied (grid
        # values, drawn values) and renamed by its indices: hashing the base's hash with
        # them identifies the resolved scenario, without serialising all of it per run.
        run_id = _hash({"base": base_hash, "controller": controller, "params": params})
        return RunSpec(run_id, controller, (gi, di), params, d)

    def runs(self) -> Iterator[RunSpec]:
        """Every run, lazily: draw-major, then grid point, then controller (so that a
        partial sweep holds complete paired comparisons)."""
        points = {c: self.grid_points(c) for c in self.controllers}
        n_points = max(len(p) for p in points.values())
        for di in range(self.n_draws):
            drawn = self.draw(di)
            for gi in range(n_points):
                for c in self.controllers:
                    if gi < len(points[c]):
                        yield self._spec(c, gi, points[c][gi], di, drawn)

    def _apply_draw(self, d: dict, drawn: dict) -> dict:
        """Write the drawn plant into scenario dict ``d``; returns the applied values."""
        mc = self.monte_carlo
        n = self._nominal["n"]
        plant = d["plant"]
        applied = {}

        def sel(pname, new, old):
            joints = getattr(mc, pname).joints
            if joints is None:
                return list(map(float, new))
            out = list(map(float, old))
            for j in joints:
                out[j - 1] = float(new[j - 1])
            return out

        me = plant.get("model_error") or {}
        if "link_mass" in drawn:
            dist, x = mc.link_mass, drawn["link_mass"]
            cur = np.asarray(me.get("link_mass_scale", [1.0] * n), dtype=float)
            if dist.apply == "absolute":
                new = x / np.asarray(self._nominal["link_mass_kg"])
            else:
                new = cur * _applied(dist, 1.0, x)
            me["link_mass_scale"] = sel("link_mass", new, cur)
            applied["mc.link_mass_scale"] = me["link_mass_scale"]
        if "com_offset" in drawn:
            dist, x = mc.com_offset, drawn["com_offset"].reshape(n, 3)
            cur = np.asarray(me.get("com_offset_m", [[0.0] * 3] * n), dtype=float)
            axes = [_AXES[a] for a in (dist.axes or ("x", "y", "z"))]
            joints = dist.joints or range(1, n + 1)
            new = cur.copy()
            for j in joints:
                for a in axes:
                    new[j - 1, a] += x[j - 1, a]
            me["com_offset_m"] = new.tolist()
            applied["mc.com_offset_m"] = me["com_offset_m"]
        if me:
            me.setdefault("link_mass_scale", [1.0] * n)
            me.setdefault("com_offset_m", [[0.0] * 3] * n)
            plant["model_error"] = me
        for pname, key in (("coulomb_friction", "coulomb_nm"), ("viscous_friction", "viscous_nms"),
                           ("disturbance_amplitude", "disturbance_amplitude_nm")):
            if pname in drawn:
                dist = getattr(mc, pname)
                old = plant[key]
                plant[key] = sel(pname, _applied(dist, old, drawn[pname]), old)
                applied[f"mc.{key}"] = plant[key]
        if "payload" in drawn:
            dist, x = mc.payload, float(drawn["payload"][0])
            p0 = float(plant["payload_mass_kg"])
            p = float(_applied(dist, p0, x))
            plant["payload_mass_kg"] = p
            scale = p / p0 if p0 > 0 else None
            for ev in d["events"]:
                if ev["kind"] == "payload_mass_kg":
                    # a base without payload gives no ratio: its payload events move by p
                    ev["value"] = float(ev["value"] * scale) if scale is not None else float(ev["value"] + p)
            applied["mc.payload_mass_kg"] = p
        if "initial_error" in drawn:
            dist = mc.initial_error
            qref = np.asarray(self._nominal["q_ref0"])
            e0 = np.asarray(d["initial"]["q"], dtype=float) - qref
            new = _applied(dist, e0, drawn["initial_error"])
            e = sel("initial_error", new, e0)
            d["initial"]["q"] = (qref + np.asarray(e)).tolist()
            applied["mc.initial_error_rad"] = e
        if "disturbance_phase" in drawn:
            old = plant["disturbance_phase_rad"]
            plant["disturbance_phase_rad"] = sel("disturbance_phase", np.asarray(old) + drawn["disturbance_phase"], old)
            applied["mc.disturbance_phase_rad"] = plant["disturbance_phase_rad"]
        if "reference_waypoints" in drawn:
            joints = mc.reference_waypoints.joints or range(1, n + 1)
            w = np.asarray(d["reference"]["waypoints"], dtype=float)
            dx = drawn["reference_waypoints"].reshape(w.shape)
            for j in joints:
                w[1:-1, j - 1] += dx[1:-1, j - 1]
            d["reference"]["waypoints"] = w.tolist()
            applied["mc.reference_waypoints_rad"] = d["reference"]["waypoints"]
        return applied


def _spec(name: str, entry: dict) -> MetricSpec:
    kw = dict(entry)
    kind = kw.pop("kind")
    for key in ("window_s", "joints"):
        if kw.get(key) is not None:
            kw[key] = tuple(kw[key])
    return MetricSpec(name, kind, **kw)


def _metric_specs(metrics: dict, scen_metric_keys) -> list[MetricSpec]:
    out = []
    for name, entry in metrics.items():
        if name in scen_metric_keys or name == "primary":
            continue
        if not isinstance(entry, dict):
            raise SweepError(
                f"metrics.{name}: unknown key; a named metric is a table with a kind "
                f"(e.g. [metrics.{name}] kind = \"steady_state\"), or use one of: primary, {', '.join(sorted(scen_metric_keys))}"
            )
        if "." in name or not name:
            raise SweepError(f"metrics.{name}: a metric name must not be empty or contain '.'")
        try:
            m = MetricEntry.model_validate(entry)
        except ValidationError as exc:
            raise SweepError(_fmt(f"metrics.{name}", exc, MetricEntry)) from None
        out.append(_spec(name, m.model_dump(exclude_unset=True) | {"kind": m.kind}))
    return out
