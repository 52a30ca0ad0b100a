"""Reading the user's input files, independent of the locale (private).

* TOML is UTF-8 by definition: files are read as bytes and decoded as UTF-8 whatever
  the locale says (``LC_ALL=C`` used to make the shipped examples "not a text file"); a
  leading byte-order mark, which some editors write, is dropped.
* CSV number tables (waypoints) are UTF-8 with an optional byte-order mark. One optional
  header row is accepted only if it names the columns; every other cell must be a finite
  number. Blank lines and ``#`` comments are skipped. Errors name the file, the row and
  the column (both 1-based, as an editor shows them) and the cell.
* XML (URDF) is parsed by ``defusedxml`` with no DTD allowed: a file with a DOCTYPE, and
  so with entity declarations, is refused before the parser expands anything (a
  "billion laughs" file grows to gigabytes; Pinocchio's parser does not expand entities,
  so the two would read different names).
"""

from __future__ import annotations

import codecs
import math
import os
import re
import tomllib
from pathlib import Path
from typing import Sequence

import numpy as np

from armtrack.errors import InputError

__all__ = ["missing_file", "read_number_table", "read_toml", "read_utf8", "read_xml"]


def missing_file(path) -> str:
    """``file 'x' does not exist (looked for /abs/x)``: the path as given and where it was
    looked for; a link whose target is missing says so (``ls`` lists the link)."""
    p = Path(path)
    if p.is_dir():
        return f"{str(path)!r} is a folder, not a file"
    where = [] if p.is_absolute() else [f"looked for {str(p.absolute())!r}"]
    if p.is_symlink():
        where.append(f"it is a link to {os.readlink(p)!r}, which does not exist")
    return f"file {str(path)!r} does not exist" + (f" ({'; '.join(where)})" if where else "")


def read_utf8(path, name: str, error: type[InputError] = InputError) -> str:
    """The text of ``path`` decoded as UTF-8, without a leading byte-order mark."""
    p = Path(path)
    if not p.is_file():
        raise error(f"{name}: {missing_file(path)}")
    data = p.read_bytes()
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[: exc.start].count(b"\n") + 1
        raise error(f"{name}: {str(path)!r} line {line}: must be UTF-8 text, got byte 0x{data[exc.start]:02x}") from None


_ENTITY = re.compile(rb"<!ENTITY\s+(?:%\s+)?([^\s>\"']+)")


def read_xml(path, name: str, what: str = "XML file", error: type[InputError] = InputError):
    """The root element of XML file ``path``; refused if it has a DOCTYPE or entity declarations.

    Parsed once, from its bytes, by ``defusedxml.ElementTree`` with ``forbid_dtd=True``:
    the refusal comes at the DOCTYPE, before any entity is declared or expanded.

    Raises
    ------
    InputError (``error``)
        One line naming the DOCTYPE and the entities the file declares.
    xml.etree.ElementTree.ParseError
        If the file is not well-formed XML.
    OSError
        If it cannot be read.
    """
    import defusedxml
    import defusedxml.ElementTree as DET

    data = Path(path).read_bytes()
    try:
        return DET.fromstring(data, forbid_dtd=True)
    except (defusedxml.DTDForbidden, defusedxml.EntitiesForbidden, defusedxml.ExternalReferenceForbidden) as exc:
        names = list(dict.fromkeys(m.decode("utf-8", "replace") for m in _ENTITY.findall(data)))
        doctype = f"<!DOCTYPE {exc.name}>" if isinstance(exc, defusedxml.DTDForbidden) else "a DTD"
        listed = ", ".join(names[:5]) + (f" and {len(names) - 5} more" if len(names) > 5 else "")
        entities = f" declaring the entit{'y' if len(names) == 1 else 'ies'} {listed}" if names else ""
        raise error(f"{name}: {what} {str(path)!r} has {doctype}{entities}; armtrack reads no DTD or entity "
                    "declarations (an entity can grow a small file into gigabytes): remove them") from None


def read_toml(path, name: str, error: type[InputError] = InputError) -> dict:
    """Parse a TOML file read as bytes (UTF-8, optional byte-order mark)."""
    text = read_utf8(path, name, error)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{name}: {str(path)!r} is not valid TOML: {exc}") from None


def _number(cell: str) -> float | None:
    try:
        return float(cell)
    except ValueError:
        return None


def _number_rows(text: str):
    """``(line number, line, cells, numbers or None)`` of each non-empty line of a CSV
    text (``#`` starts a comment; the line without it)."""
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if line:
            cells = [c.strip() for c in line.split(",")]
            yield lineno, line, cells, [_number(c) for c in cells]


def check_number_table(path, name: str) -> None:
    """Check a CSV file of numbers before its columns are known (the robot that names them
    is built later): readable UTF-8, every cell after an optional header row a finite
    number, at least one row. The messages are those of :func:`read_number_table`, which
    then reads it with its columns (their number and the header's names)."""
    text = read_utf8(path, name)
    rows = 0
    for lineno, line, cells, values in _number_rows(text):
        at = f"{name}: {str(path)!r} row {lineno}"
        if not rows and all(v is None for v in values):
            rows = -1  # a header: its names are checked against the robot's, later
            continue
        rows = max(rows, 0) + 1
        for c, (cell, v) in enumerate(zip(cells, values), start=1):
            if v is None:
                raise InputError(f"{at}, column {c}: must be a number, got {cell!r}")
            if not math.isfinite(v):
                raise InputError(f"{at}, column {c}: must be finite, got {cell!r}")
    if rows <= 0:
        raise InputError(f"{name}: {str(path)!r} holds no rows of numbers")


def read_number_table(path, name: str, columns: Sequence[Sequence[str]], what: str, *,
                      with_lines: bool = False):
    """A CSV file of finite numbers, one row per line, as an array ``(rows, len(columns))``.

    Parameters
    ----------
    path : path-like
        The CSV file (UTF-8, optional byte-order mark; ``#`` starts a comment).
    name : str
        The argument that named the file (``--waypoints``), first in every message.
    columns : sequence of sequences of str
        For each column, the names a header row may give it (for example
        ``("shoulder_pan_joint", "q1")``), compared without case. A header must name
        every column once; its columns may come in any order and are put back in this one.
    what : str
        What one row holds, for messages (``"one value per joint of robot ur5"``).

    with_lines : bool
        Also return the 1-based line number of each row, for later messages.

    Returns
    -------
    ndarray, shape (rows, len(columns))
        And, with ``with_lines``, a list of the rows' line numbers.
    """
    text = read_utf8(path, name)
    n = len(columns)
    lookup = {alias.strip().lower(): j for j, aliases in enumerate(columns) for alias in aliases}
    order = None  # file column -> our column, from the header
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, line, cells, values in _number_rows(text):
        at = f"{name}: {str(path)!r} row {lineno}"
        if not rows and order is None and any(v is None for v in values):
            keys = [c.lower() for c in cells]
            if len(cells) == n and all(k in lookup for k in keys) and len({lookup[k] for k in keys}) == n:
                order = [lookup[k] for k in keys]
                continue
            if all(v is None for v in values):
                schemes = []
                for k in range(max(len(a) for a in columns)):
                    scheme = ", ".join(a[min(k, len(a) - 1)] for a in columns)
                    if scheme not in schemes:
                        schemes.append(scheme)
                raise InputError(
                    f"{at}: must be numbers or a header naming the {n} columns "
                    f"({' or '.join(reversed(schemes))}; any order), got {line!r}"
                )
        if len(cells) != n:
            raise InputError(f"{at}: must have {n} columns ({what}), got {len(cells)}")
        for c, (cell, v) in enumerate(zip(cells, values), start=1):
            if v is None:
                raise InputError(f"{at}, column {c}: must be a number, got {cell!r}")
            if not math.isfinite(v):
                raise InputError(f"{at}, column {c}: must be finite, got {cell!r}")
        rows.append(values)
        lines.append(lineno)
    if not rows:
        raise InputError(f"{name}: {str(path)!r} holds no rows of numbers")
    data = np.array(rows, dtype=float)
    if order is not None:
        out = np.empty_like(data)
        out[:, order] = data
        data = out
    return (data, lines) if with_lines else data
