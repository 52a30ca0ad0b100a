"""The command line's start: building the parser imports none of the heavy dependencies,
so that a mistyped option is refused at once; help may import the registries."""

import json
import os
import subprocess
import sys

HEAVY = ("numba", "pinocchio", "scipy", "matplotlib", "pydantic", "plotly")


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
    # and the probe is able to see a heavy import when there is one
    assert "scipy" in _modules_after("import armtrack.planning")


def test_a_mistyped_option_is_refused_before_any_heavy_import():
    code = "import armtrack.cli as c\nprint(c.main(['simulate', 'x.toml', '--outt', 'd']))"
    loaded = _modules_after(code)
    assert [m for m in HEAVY if m in loaded] == []


def test_help_lists_the_registered_names(capsys):
    from armtrack import control
    from armtrack.cli import main

    try:
        main(["compare", "--help"])
    except SystemExit:
        pass
    out = capsys.readouterr().out
    assert all(name in out for name in control.names())
