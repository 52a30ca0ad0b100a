"""After a tune: each controller's best (and its base gains) on the nominal plant, the
tuning plants and the held-out plants, as ordinary sweeps in ``DIR/validation/``, and
the files that re-run them (``best_<c>.toml``, ``best_<c>_validation.toml``)."""

from __future__ import annotations

import os
from pathlib import Path

from armtrack._json import finite_or_none
from armtrack.studies.sweep import Sweep

__all__ = ["evaluate", "metric_table"]


def metric_table(spec) -> dict:
    """The tune's ``[metrics]`` as a sweep file writes it, ranking by the objective."""
    named = spec.sweep.metrics["named"]
    head = spec.metric.split(".j")[0]
    return {"primary": head, **named}


def _write_toml(path: Path, data: dict, header: str) -> Path:
    import tomli_w

    from armtrack.scenario.core import toml_safe

    path.write_text(header + tomli_w.dumps(toml_safe(data)), encoding="utf-8")
    return path


def _scenario(spec, c: str, point: dict, name: str) -> dict:
    norm = spec.sweep.normalized()
    nominal = Sweep.from_normalized({**norm, "monte_carlo": None, "controllers": [c]}, base_dir=spec.sweep.base_dir)
    d = nominal.spec_at(c, point, 0).scenario_dict
    d["name"] = name
    return d


def _stats(spec, folder: Path) -> dict:
    from armtrack.studies import load_results
    from armtrack.studies.tuning import aggregate

    res = load_results(folder)
    recs = sorted(res, key=lambda r: int(r.params.get("draw", 0)))
    values = [r.metrics.get(spec.metric) for r in recs]
    statuses: dict = {}
    for r in recs:
        statuses[r.status] = statuses.get(r.status, 0) + 1
    runs = [{"draw": int(r.params.get("draw", 0)), "status": r.status, "value": r.metrics.get(spec.metric),
             "payload_kg": r.params.get("mc.payload_mass_kg")} for r in recs]
    agg = aggregate(values, spec.aggregate)
    return {"value": finite_or_none(agg), "n": len(recs), "statuses": statuses, "runs": runs}


def evaluate(spec, out: Path, summary: dict, executor, n_workers: int, progress=None, resume: str | None = None,
             worker_timeout_s: float = 60.0) -> None:
    """Fill ``summary["controllers"][c]`` with ``nominal``, ``held_out`` and ``shipped``
    (nominal, in-sample and held-out of the base gains), writing the re-run files.
    ``resume``: the command that resumes the tune, quoted if the machines are lost here."""
    from armtrack.studies.execute import run as run_sweep

    vdir = out / "validation"
    vdir.mkdir(exist_ok=True)
    table = metric_table(spec)
    label = f"{spec.aggregate} of {spec.metric}"

    def sweep_of(name, base_file: Path, mc: dict | None, c: str, where: Path = vdir) -> dict:
        data = {"name": name, "base": os.path.relpath(base_file, where), "controllers": [c], "metrics": table}
        if mc:
            data["monte_carlo"] = mc
        return data

    n_sweeps = len(summary["controllers"]) * (2 if not spec.validation_mc else 5)
    done = [0]

    def run_file(path: Path, folder: Path) -> dict:
        run_sweep(Sweep.from_toml(path), folder, executor, workers=n_workers, resume=resume,
                  worker_timeout_s=worker_timeout_s)
        done[0] += 1
        if progress:
            progress(min(done[0], n_sweeps), n_sweeps, "evaluation sweeps")
        return _stats(spec, folder)

    tuning_mc = dict(spec.sweep.monte_carlo.model_dump(exclude_none=True)) if spec.sweep.monte_carlo else None
    for c, entry in summary["controllers"].items():
        # the base scenario's gains, beside the tuned ones
        sh_file = _write_toml(vdir / f"shipped_{c}.toml", _scenario(spec, c, {}, f"{spec.name}: {c} at the base gains"),
                              f"# {c} at the base scenario's gains, nominal plant.\n")
        shipped = {"nominal": run_file(_write_toml(vdir / f"shipped_{c}_nominal.toml",
                                                   sweep_of(f"{c} base gains, nominal", sh_file, None, c), ""),
                                       vdir / f"shipped_{c}_nominal")}
        if spec.validation_mc:
            shipped["in_sample"] = run_file(_write_toml(vdir / f"shipped_{c}_tuning.toml", sweep_of(
                f"{c} base gains, tuning plants", sh_file, tuning_mc, c), ""), vdir / f"shipped_{c}_tuning")
            shipped["held_out"] = run_file(_write_toml(vdir / f"shipped_{c}_validation.toml", sweep_of(
                f"{c} base gains, held-out plants", sh_file, spec.validation_mc, c), ""), vdir / f"shipped_{c}_held_out")
        entry["shipped"] = {k: _brief(v) for k, v in shipped.items()}
        entry["shipped_runs"] = {k: v["runs"] for k, v in shipped.items()}
        best = entry.get("best")
        if best is None:
            continue
        bfile = _write_toml(out / f"best_{c}.toml", _scenario(spec, c, best["params"], f"{spec.name}: {c} at its tuned best"),
                            f"# {c} at its best of tune {spec.hash[:12]} (trial {best['trial']}), nominal plant.\n"
                            f"# Re-run: armtrack simulate best_{c}.toml --out DIR  ({spec.metric} = nominal below)\n"
                            + "".join(f"# {k} = {v!r}\n" for k, v in best["params"].items()))
        nominal = run_file(_write_toml(vdir / f"best_{c}_nominal.toml", sweep_of(
            f"{c} tuned, nominal", bfile, None, c), ""), vdir / f"best_{c}_nominal")
        best["nominal"] = nominal["value"]
        best["nominal_status"] = nominal["runs"][0]["status"] if nominal["runs"] else None
        (out / f"best_{c}.toml").write_text(
            bfile.read_text(encoding="utf-8").replace("(" + spec.metric + " = nominal below)",
                                                      f"({spec.metric} = {best['nominal']!r})", 1), encoding="utf-8")
        if spec.validation_mc:
            vfile = _write_toml(out / f"best_{c}_validation.toml", sweep_of(
                f"{spec.name}: {c} tuned, held-out plants", bfile, spec.validation_mc, c, out),
                f"# {c}'s tuned best on {spec.validation_draws} held-out plants (seed {spec.validation_seed}).\n"
                f"# Re-run: armtrack sweep best_{c}_validation.toml --out DIR; the {label} is held_out.\n")
            held = run_file(vfile, vdir / f"best_{c}_held_out")
            best["held_out"] = held["value"]
            best["held_out_statuses"] = held["statuses"]
            entry["held_out_runs"] = held["runs"]


def _brief(st: dict) -> dict:
    return {"value": st["value"], "n": st["n"], "statuses": st["statuses"]}
