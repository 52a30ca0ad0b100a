"""One closed-loop run described, validated, resolved and run.

The scenario sits below ``studies`` and ``experiments`` (both run scenarios) and above
``planning``, ``sim`` and ``control``. The file format is documented in
:mod:`armtrack.scenario.core`; the shipped example files live in ``examples/``.
"""

from importlib import resources
from pathlib import Path

from armtrack._lazy import attach
from armtrack.scenario.schema import SHARED_GAINS, ScenarioError, parse_scenario, read_scenario

# Resolving a scenario needs the planners, controllers and robots (scipy, numba,
# Pinocchio); validating one does not: those names are imported on first use.
__getattr__, __dir__ = attach(__name__, {
    "Scenario": "core", "load_scenario": "core", "resolve": "core", "toml_safe": "core",
    "default_plant": "plants", "plant_defaults": "plants",
})

__all__ = [
    "SHARED_GAINS",
    "Scenario",
    "ScenarioError",
    "builtin_scenario_path",
    "default_plant",
    "load_scenario",
    "parse_scenario",
    "plant_defaults",
    "read_scenario",
    "resolve",
    "toml_safe",
]


def builtin_scenario_path(name: str) -> Path:
    """Path of a shipped scenario file, e.g. ``"planar2_load_change"``."""
    return Path(str(resources.files("armtrack.scenario") / "examples" / f"{name}.toml"))
