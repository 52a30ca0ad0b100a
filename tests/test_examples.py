"""``examples/`` holds real files (a copy of the folder works anywhere), each scenario
byte-identical to the one shipped in the package (``armtrack.scenario.builtin_scenario_path``)."""

import shutil
from pathlib import Path

from armtrack.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
PACKAGED = ROOT / "src" / "armtrack" / "scenario" / "examples"


def test_example_scenarios_are_files_identical_to_the_packaged_ones():
    mine = sorted(p.name for p in EXAMPLES.glob("*.toml"))
    assert mine == sorted(p.name for p in PACKAGED.glob("*.toml")) and mine
    for name in mine:
        p = EXAMPLES / name
        assert not p.is_symlink(), f"examples/{name} is a link: copy the packaged file instead"
        assert p.read_bytes() == (PACKAGED / name).read_bytes(), f"examples/{name} differs from the packaged copy"
    assert not [p.name for p in EXAMPLES.iterdir() if p.is_symlink()]


def test_a_copy_of_examples_loads_outside_the_repository(tmp_path):
    shutil.copytree(EXAMPLES, tmp_path / "examples")
    assert load_scenario(tmp_path / "examples" / "planar2_friction_step.toml").robot.name == "planar2"
