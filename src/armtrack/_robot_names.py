"""The names of the robots :func:`armtrack.robots.load` builds, without importing Pinocchio
(private): the command line refuses a misspelt ``--robot`` before the robot package is
imported. ``tests/cli/test_cli_first_mistake.py`` checks them against :mod:`armtrack.robots`."""

from __future__ import annotations

import os
from pathlib import Path

#: :data:`armtrack.robots.builtin.BUILTINS`' names, then :data:`armtrack.robots.SHIPPED_URDF`'s.
BUILTIN = ("planar2", "puma560", "ur5")
SHIPPED_URDF = ("panda",)
#: :data:`armtrack.robots.urdf.PACKAGE_PREFIX`
PACKAGE_PREFIX = "package://armtrack/"


def names() -> list[str]:
    """As :func:`armtrack.robots.names`: sorted."""
    return sorted(BUILTIN + SHIPPED_URDF)


def looks_like_file(text: str) -> bool:
    """The rule of :func:`armtrack.robots.load_any` for a URDF or xacro reference, not a name."""
    low = text.lower()
    return (text.startswith("package://") or low.endswith((".urdf", ".xacro")) or "/" in text or os.sep in text
            or Path(text).is_file())


def check_name(text: str, name: str = "--robot") -> None:
    """Refuse ``text`` if it is neither a robot's name nor a file reference, in the words of
    :func:`armtrack.robots.load_any` (the unknown name, the close one, the valid ones), or
    if it names a file that does not exist."""
    from armtrack._validate import unknown_name
    from armtrack.errors import InputError

    if text.strip().lower() in names():
        return
    if not looks_like_file(text):
        raise InputError(unknown_name(name, "robot", text, names()) + f", a .urdf or .xacro file or {PACKAGE_PREFIX}...")
    if not text.startswith("package://") and not Path(text).expanduser().exists():
        from armtrack._files import missing_file

        raise InputError(f"{name}: {missing_file(text)}")
