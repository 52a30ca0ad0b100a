"""One metric vocabulary: one run measured by ``simulate``, ``compare`` and a sweep gives
the same number under the same name (control-rate metrics with ``log_every`` too)."""

import json
import tomllib
from concurrent.futures import ThreadPoolExecutor

import tomli_w

from armtrack.cli import main
from armtrack.scenario import builtin_scenario_path
from armtrack.scenario.metrics import DEFAULT_METRICS, SCALAR_METRICS
from armtrack.studies import Sweep, load_results
from armtrack.studies import run as run_sweep


def _scenario(tmp_path):
    d = tomllib.loads(builtin_scenario_path("planar2_load_change").read_text())
    d.update(duration_s=1.2, log_every=7)
    d["events"] = [{"time_s": 0.6, "kind": "payload_mass_kg", "value": 3.0}]
    d["metrics"] = {"steady_state_window_s": [0.8, 1.2], "band_window_s": [0.3, 1.2], "jump_span_s": 0.2}
    path = tmp_path / "sc.toml"
    path.write_text(tomli_w.dumps(d))
    return path


def _views(flat: dict, n: int) -> dict:
    """A run record's flat metrics regrouped as run_metrics groups them."""
    out = {}
    for key in DEFAULT_METRICS:
        name = key.partition("@")[0]
        names = [k for k in flat if k.split(".j")[0].partition("@")[0] == name and ".j" not in k]
        for full in names:
            value = flat[full] if name in SCALAR_METRICS else [flat.get(f"{full}.j{j}") for j in range(1, n + 1)]
            if "@" in full:
                out.setdefault(name, {})[full.partition("@")[2][:-1]] = value
            else:
                out[name] = value
    return out


def test_simulate_compare_and_sweep_give_the_same_numbers_under_the_same_names(tmp_path, capsys):
    sc = _scenario(tmp_path)
    assert main(["simulate", str(sc), "--out", str(tmp_path / "sim")]) == 0
    assert main(["compare", str(sc), "--controllers", "afnnc", "--out", str(tmp_path / "cmp")]) == 0
    capsys.readouterr()
    sim = json.loads((tmp_path / "sim" / "metrics.json").read_text())
    cmp = json.loads((tmp_path / "cmp" / "comparison.json").read_text())["runs"][0]
    sweep = Sweep.from_dict({"base": str(sc), "controllers": ["afnnc"]}, base_dir=str(tmp_path))
    with ThreadPoolExecutor(1) as pool:
        run_sweep(sweep, tmp_path / "sw", pool)
    (record,) = list(load_results(tmp_path / "sw"))
    swept = _views(record.metrics, 2)

    shared = [k for k in sim if k in swept]
    assert {"max_abs_error_rad", "band_rad", "saturated_fraction", "jump_error_rad", "control_effort_n2m2s",
            "approximation_error_max_nm"} <= set(shared)
    for key in shared:
        assert swept[key] == sim[key], key
    for key, value in sim.items():
        assert cmp[key] == value, key
    # the settled max |e| is not the whole run's (the start offset is left out)
    assert max(sim["max_abs_error_rad"]) < max(sim["max_abs_error_whole_run_rad"])
