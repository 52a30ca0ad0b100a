"""The command line stays a package of small modules, one per command."""

from pathlib import Path

CLI = Path(__file__).resolve().parents[2] / "src" / "armtrack" / "cli"


def test_no_cli_module_is_over_400_lines():
    sizes = {p.name: len(p.read_text(encoding="utf-8").splitlines()) for p in CLI.glob("*.py")}
    assert len(sizes) > 5
    assert {name: n for name, n in sizes.items() if n > 400} == {}
