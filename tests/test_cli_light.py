"""The command line's start: building the parser imports none of the heavy dependencies,
so that a mistyped option is refused at once; help may import the registries."""

import json
import os
import subprocess
import sys

import pytest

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
    assert "scipy" in _modules_after("import armtrack.planning\narmtrack.planning.plan")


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


@pytest.mark.parametrize("text, message", [
    ('name = "x"\nrobot = "planar2"\nduraton_s = 1.0\n', "duraton_s: unknown key (did you mean 'duration_s'?)"),
    ('robot = "planar2"\nduration_s = 1.0\n[reference]\nwaypoints = [[0, 0], [1, 1]]\nsegment_s = 1.0\n'
     '[controller]\nname = "afnc"\n', "controller.name: unknown controller 'afnc' (did you mean 'afnnc'?)"),
    ('robot = "planar2"\nduration_s = "long"\n', "duration_s: must be a valid number"),
    ('robot = "planar2"\nduration_s = 1.0\n[reference\n', "scenario"),
])
def test_a_scenario_mistake_is_refused_before_any_heavy_import(tmp_path, text, message):
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    code = ("import sys\nimport armtrack.cli as c\n"
            f"rc = c.main(['simulate', {str(bad)!r}, '--out', {str(tmp_path / 'o')!r}])\nassert rc == 2, rc")
    probe = code + "\nimport json\nprint(json.dumps(sorted({m.split('.')[0] for m in sys.modules})))"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, env=env)
    assert out.returncode == 0, out.stderr
    assert message in out.stderr and out.stderr.count("\n") == 1
    loaded = json.loads(out.stdout.splitlines()[-1])
    assert [m for m in HEAVY if m in loaded and m != "pydantic"] == []  # the schema is pydantic's
