"""The command line starts light: its name tables match the packages, and building the
parser imports none of the heavy dependencies (armtrack._catalog); it ends light too."""

import json
import os
import subprocess
import sys

from armtrack import _catalog, control, planning, robots

HEAVY = ("numba", "scipy", "matplotlib", "pinocchio", "mpl_toolkits")


def test_catalog_tables_are_the_packages_names():
    assert _catalog.ROBOTS == tuple(robots.names())
    assert _catalog.PLANNERS == planning.METHODS
    assert _catalog.CONTROLLERS == control.names(builtin=True)
    assert set(_catalog.PAPER_CONTROLLERS) <= set(_catalog.CONTROLLERS)


def _modules_after(code: str) -> list[str]:
    """Top-level packages loaded after running ``code`` in a fresh interpreter."""
    probe = code + "\nimport json, sys\nprint(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def test_importing_the_cli_and_building_its_parser_imports_nothing_heavy():
    loaded = _modules_after("import armtrack.cli as c\nc.build_parser()")
    assert "armtrack" in loaded  # the probe saw the import
    assert [m for m in HEAVY if m in loaded] == []


def test_help_of_a_command_imports_nothing_heavy():
    code = "import armtrack.cli as c\ntry:\n    c.main(['simulate', '--help'])\nexcept SystemExit:\n    pass"
    loaded = _modules_after(code)
    assert [m for m in HEAVY if m in loaded] == []
    # and the probe is able to see a heavy import when there is one
    assert "scipy" in _modules_after("import armtrack.planning")


def test_only_the_program_exempts_its_objects_from_the_collector_at_the_end():
    import gc

    from armtrack.cli import main

    before = gc.get_freeze_count()
    assert main(["robots"]) == 0  # called with argv, as a library: nothing frozen
    assert gc.get_freeze_count() == before
    code = "import gc, sys\nimport armtrack.cli as c\nsys.argv = ['armtrack', 'robots']\nc.main()\nprint(gc.get_freeze_count())"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    assert int(out.stdout.splitlines()[-1]) > 10_000  # the program's objects, before its shutdown
