"""One XML reading: a URDF with a DOCTYPE or entity declarations is refused in one line
naming them, before any parser expands anything (armtrack's reader and Pinocchio's would
otherwise read different names), wherever armtrack reads a URDF."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from armtrack import robots
from armtrack.errors import InputError
from armtrack.report.animation import urdf_visuals

PANDA = robots.panda_urdf_path()
SRC = Path(__file__).resolve().parents[2] / "src"


def _bomb(levels: int = 10) -> str:
    """A "billion laughs" URDF: 10 ** (levels - 1) laughs in one link name."""
    lines = ['<?xml version="1.0"?>', "<!DOCTYPE robot [", '  <!ENTITY lol "lol">']
    prev = "lol"
    for i in range(1, levels):
        lines.append(f'  <!ENTITY lol{i} "' + f"&{prev};" * 10 + '">')
        prev = f"lol{i}"
    lines += ["]>", f'<robot name="bomb"><link name="&{prev};"/></robot>']
    return "\n".join(lines) + "\n"


def _panda_with(tmp_path, doctype: str, old: str = "", new: str = "") -> Path:
    text = PANDA.read_text()
    head, body = text.split("<robot", 1)
    p = tmp_path / "panda_dtd.urdf"
    p.write_text(head + doctype + "\n<robot" + body.replace(old, new))
    return p


def test_a_billion_laughs_urdf_is_refused_at_once_in_one_cli_line(tmp_path):
    p = tmp_path / "bomb.urdf"
    p.write_text(_bomb())
    env = {**os.environ, "PYTHONPATH": str(SRC)}
    r = subprocess.run([sys.executable, "-m", "armtrack.cli", "robots", "--robot", str(p)], env=env,
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and r.stdout == ""
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    assert r.stderr.startswith(f"armtrack: error: path: URDF {str(p)!r} has <!DOCTYPE robot> declaring the entities "
                               "lol, lol1, lol2, lol3, lol4 and 5 more; armtrack reads no DTD or entity declarations")


def test_a_link_name_holding_an_internal_entity_is_refused_not_misread(tmp_path):
    p = _panda_with(tmp_path, '<!DOCTYPE robot [ <!ENTITY hand "panda_hand"> ]>',
                    '<link name="panda_hand">', '<link name="&hand;">')
    with pytest.raises(InputError, match=r"^path: URDF '.*panda_dtd.urdf' has <!DOCTYPE robot> declaring the entity "
                       r"hand; armtrack reads no DTD"):
        robots.from_urdf(p)
    panda = robots.from_urdf(PANDA)
    with pytest.raises(InputError, match=r"^urdf: URDF '.*panda_dtd.urdf' has <!DOCTYPE robot> declaring the entity hand;"):
        urdf_visuals(panda, p)


@pytest.mark.parametrize("doctype, named", [
    ('<!DOCTYPE robot SYSTEM "urdf.dtd">', "has <!DOCTYPE robot>; armtrack"),
    ('<!DOCTYPE robot [ <!ENTITY % p "x"> <!ENTITY ext SYSTEM "file:///etc/passwd"> ]>',
     "has <!DOCTYPE robot> declaring the entities p, ext;"),
])
def test_any_doctype_or_entity_is_refused_naming_them(tmp_path, doctype, named):
    p = _panda_with(tmp_path, doctype)
    with pytest.raises(InputError) as e:
        robots.from_urdf(p)
    assert named in str(e.value) and "\n" not in str(e.value)


def test_a_plain_urdf_reads_as_before(tmp_path):
    p = _panda_with(tmp_path, "<!-- no DOCTYPE here, only a comment naming <!ENTITY x> -->")
    assert robots.from_urdf(p).dof == robots.from_urdf(PANDA).dof == 7
