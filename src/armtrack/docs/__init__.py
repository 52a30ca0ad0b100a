"""The documents docstrings cite, shipped with the package: ``method`` (the
specification: models, planners, controllers, metrics, experiments, rules),
``time_optimal`` (the minimum-time planner) and ``architecture`` (the layers).

``armtrack docs method §6`` prints one section; :func:`text` returns a document or a
section. The repository's ``docs/`` folder holds the same files (a test keeps them equal).
"""

from __future__ import annotations

import re
from importlib import resources

from armtrack.errors import InputError

__all__ = ["NAMES", "text"]

#: The shipped documents.
NAMES = ("method", "time_optimal", "architecture")


def text(name: str, section: str | None = None) -> str:
    """Document ``name`` (one of :data:`NAMES`), or its section ``section`` (``"6"`` or
    ``"§6"``: the heading ``## §6 …`` up to the next ``## ``)."""
    if name not in NAMES:
        raise InputError(f"document: unknown {name!r}; valid: {', '.join(NAMES)}")
    doc = resources.files(__name__).joinpath(f"{name}.md").read_text(encoding="utf-8")
    if section is None:
        return doc
    key = section.lstrip("§").strip()
    heads = [m for m in re.finditer(r"^## (.*)$", doc, flags=re.M)]
    for i, m in enumerate(heads):
        title = m.group(1)
        if title.lstrip("§").split()[0] == key or title.lower() == key.lower():
            end = heads[i + 1].start() if i + 1 < len(heads) else len(doc)
            return doc[m.start():end].rstrip() + "\n"
    valid = ", ".join(h.group(1).split()[0] for h in heads)
    raise InputError(f"section: {name} has no section {section!r}; its sections: {valid}")
