"""ROS package folders without ROS: ``$(find PKG)`` and ``package://PKG/`` (docs/method.md §1).

A package resolves, in order, through the ``package_paths`` given (``PKG -> folder``,
the command line's ``--package-path PKG=DIR``), then through the folders of the
``ROS_PACKAGE_PATH`` environment variable, searched by ``rospkg`` as ROS 1 does (a folder
holding a ``package.xml`` whose ``<name>`` is PKG, at any depth). ``package://armtrack/``
always names the installed armtrack package (:data:`armtrack.robots.PACKAGE_PREFIX`).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from armtrack.errors import InputError, InputTypeError

__all__ = ["package_table", "find_package", "resolve_uri", "PACKAGE_URI"]

#: ``package://PKG/rest`` in a URDF attribute.
PACKAGE_URI = re.compile(r"package://([^/\s\"']+)/")


def package_table(package_paths, name: str = "package_paths") -> tuple[tuple[str, str], ...]:
    """``package_paths`` checked and made absolute, as sorted ``(package, folder)`` pairs.

    Parameters
    ----------
    package_paths : dict or sequence of "PKG=DIR" or None
        Package name -> existing folder.
    name : str
        Argument name used in messages (``--package-path`` on the command line).

    Raises
    ------
    InputError
        An entry that is not ``PKG=DIR``, an empty name, a folder that does not exist,
        or a package given twice with different folders.
    """
    if package_paths is None:
        return ()
    if isinstance(package_paths, dict):
        items = list(package_paths.items())
    elif isinstance(package_paths, (list, tuple)):
        items = []
        for k, entry in enumerate(package_paths):
            if not isinstance(entry, str) or "=" not in entry:
                raise InputError(f"{name}[{k}]: must be PKG=DIR, got {entry!r}")
            items.append(tuple(entry.split("=", 1)))
    else:
        raise InputTypeError(f"{name}: must be a table package -> folder, got {type(package_paths).__name__}")
    table: dict[str, str] = {}
    for pkg, folder in items:
        if not isinstance(pkg, str) or not re.fullmatch(r"[A-Za-z0-9_.\-]+", pkg):
            raise InputError(f"{name}: package name must be letters, digits, '_', '-' or '.', got {pkg!r}")
        if not isinstance(folder, (str, os.PathLike)):
            raise InputTypeError(f"{name}[{pkg!r}]: must be a folder path, got {type(folder).__name__}")
        d = Path(folder).expanduser().resolve()
        if not d.is_dir():
            raise InputError(f"{name}[{pkg!r}]: folder {str(folder)!r} does not exist")
        if table.get(pkg, str(d)) != str(d):
            raise InputError(f"{name}: package {pkg!r} given twice, {table[pkg]!r} and {str(d)!r}")
        table[pkg] = str(d)
    return tuple(sorted(table.items()))


def find_package(pkg: str, package_paths=()) -> str:
    """The folder of ROS package ``pkg`` (module doc: the table first, then ``ROS_PACKAGE_PATH``).

    Raises
    ------
    InputError
        If the package is in neither, naming both ways to give it.
    """
    table = dict(package_paths)
    if pkg in table:
        return table[pkg]
    ros_path = os.environ.get("ROS_PACKAGE_PATH", "")
    if ros_path.strip():
        import rospkg

        roots = [p for p in ros_path.split(os.pathsep) if p]
        try:
            return str(Path(rospkg.RosPack(ros_paths=roots).get_path(pkg)).resolve())
        except rospkg.ResourceNotFound:
            pass
    where = f"ROS_PACKAGE_PATH={ros_path!r}" if ros_path.strip() else "ROS_PACKAGE_PATH is not set"
    raise InputError(f"package_path: ROS package {pkg!r} not found ({where}); give its folder with "
                     f"--package-path {pkg}=DIR (package_paths={{{pkg!r}: DIR}}) or put its parent folder on ROS_PACKAGE_PATH")


def resolve_uri(uri: str, base_dir, package_paths=()) -> Path:
    """The file a URDF ``filename`` names: ``package://PKG/rest`` through :func:`find_package`
    (``package://armtrack/`` is the installed armtrack package), ``file://`` or a plain path,
    relative ones against ``base_dir``."""
    from importlib.resources import files

    m = PACKAGE_URI.match(uri)
    if m:
        pkg = m.group(1)
        base = str(files("armtrack")) if pkg == "armtrack" else find_package(pkg, package_paths)
        return Path(base) / uri[m.end():]
    path = Path(uri.removeprefix("file://")).expanduser()
    return path if path.is_absolute() else Path(base_dir) / path
