"""The memory estimate of a simulate/compare run is not below what the run really takes."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

SCRIPT = r"""
import json, sys
from pathlib import Path
import numpy as np, tomli_w
from armtrack.cli import main
from armtrack.cli.simulate import run_memory_bytes as _run_memory_bytes
from armtrack.scenario import load_scenario

cmd, duration, tmp = sys.argv[1], float(sys.argv[2]), Path(sys.argv[3])
def scenario(d):
    k = np.arange(int(np.ceil(d / 2)) + 1)
    wp = np.column_stack([0.5 * np.sin(0.7 * k), 0.4 * np.cos(1.3 * k)])
    wp[0] = wp[-1] = 0.0
    return {"name": "mem", "robot": "planar2", "duration_s": d, "controller": {"name": "ctc"}, "events": [],
            "reference": {"method": "bspline5", "segment_s": 2.0, "waypoints": wp.tolist()}}
(tmp / "warm.toml").write_text(tomli_w.dumps(scenario(1.0)))
(tmp / "long.toml").write_text(tomli_w.dumps(scenario(duration)))
extra = ["--controllers", "ctc,pd"] if cmd == "compare" else []
def status_kb(key):
    for line in open("/proc/self/status"):
        if line.startswith(key + ":"):
            return int(line.split()[1]) * 1024

assert main([cmd, str(tmp / "warm.toml"), "--out", str(tmp / "w"), *extra]) == 0  # imports, compiled code
# Reset the peak resident size (a first numba compile may have peaked higher than the run).
with open("/proc/self/clear_refs", "w") as fh:
    fh.write("5")
before = status_kb("VmRSS")
assert main([cmd, str(tmp / "long.toml"), "--out", str(tmp / "l"), *extra]) == 0
after = status_kb("VmHWM")
est = _run_memory_bytes(load_scenario(tmp / "long.toml"), 2 if cmd == "compare" else 1)
print(json.dumps({"used": after - before, "estimate": est}))
"""


@pytest.mark.parametrize("cmd, duration_s", [("simulate", 80.0), ("compare", 40.0)])
def test_estimate_covers_the_measured_peak(tmp_path, cmd, duration_s):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-c", SCRIPT, cmd, str(duration_s), str(tmp_path)], env=env,
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-2000:]
    m = json.loads(proc.stdout.strip().splitlines()[-1])
    # the peak resident memory the long run added (logs, metrics, CSV, figure) ...
    assert m["used"] > 0.25 * m["estimate"], m  # ... is what the estimate is about (not a vacuous bound)
    assert m["used"] <= m["estimate"], m
