"""The documents docstrings cite ship with the package, equal to the repository's docs/."""

from pathlib import Path

import pytest

from armtrack import docs
from armtrack.cli import main
from armtrack.errors import InputError

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", docs.NAMES)
def test_the_shipped_documents_are_the_repositorys(name):
    assert docs.text(name) == (ROOT / "docs" / f"{name}.md").read_text(encoding="utf-8")


def test_every_cited_section_exists():
    import re

    cited = set()
    for path in (ROOT / "src" / "armtrack").rglob("*.py"):
        cited |= set(re.findall(r"docs/method\.md §(\d+)", path.read_text(encoding="utf-8")))
    assert cited
    for section in sorted(cited):
        assert docs.text("method", section).startswith(f"## §{section} ")


def test_docs_command_prints_a_section(capsys):
    assert main(["docs", "method", "§6"]) == 0
    assert capsys.readouterr().out.startswith("## §6 Metrics\n")
    with pytest.raises(InputError, match="has no section '12'"):
        docs.text("method", "12")
