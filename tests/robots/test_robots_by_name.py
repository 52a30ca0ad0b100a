"""Robots by name and by reference: ``load("panda")``, ``package://armtrack/...`` (the ``//``
kept), relative paths, and what the command line's ``--robot`` resolves through ``load_any``."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

import armtrack.robots as robots
from armtrack._files import read_toml
from armtrack.errors import InputError

PANDA_PACKAGE = "package://armtrack/robots/data/panda/panda.urdf"
Q7 = np.array([0.1, -0.3, 0.2, -1.5, 0.3, 1.2, 0.4])


def _same_robot(a, b):
    assert a.dof == b.dof and a.joint_names == b.joint_names and a.tool_frame == b.tool_frame
    np.testing.assert_array_equal(a.mass_matrix(Q7), b.mass_matrix(Q7))
    np.testing.assert_array_equal(a.fk(Q7), b.fk(Q7))


def test_load_panda_by_name_is_the_shipped_urdf():
    r = robots.load("panda")
    assert r.name == "panda" and "panda" in robots.names()
    _same_robot(r, robots.from_urdf(robots.panda_urdf_path()))
    assert robots.load(" Panda ").name == "panda"
    assert ("panda", 7) in [(n, d) for n, d, _ in robots.builtin_table()]


def test_package_paths_keep_their_double_slash():
    p = robots.urdf_path(PANDA_PACKAGE)
    assert p == robots.panda_urdf_path() and p.is_file()
    _same_robot(robots.from_urdf(PANDA_PACKAGE), robots.load("panda"))  # what --robot package://... reaches
    with pytest.raises(InputError, match=r"^urdf: only package://armtrack/\.\.\. names a packaged file .* got 'package://ur_description/urdf/ur5.urdf'; give the file's path instead$"):
        robots.urdf_path("package://ur_description/urdf/ur5.urdf")


def test_relative_urdf_paths(tmp_path, monkeypatch):
    (tmp_path / "arms").mkdir()
    target = tmp_path / "arms" / "panda.urdf"
    target.write_bytes(robots.panda_urdf_path().read_bytes())
    assert robots.urdf_path("panda.urdf", tmp_path / "arms") == target
    monkeypatch.chdir(tmp_path)
    assert robots.urdf_path("arms/panda.urdf") == target
    assert robots.load_any("arms/panda.urdf").name == "panda.urdf"
    assert robots.load_any("panda.urdf", base_dir=tmp_path / "arms").dof == 7
    assert robots.load_any(Path("arms") / "panda.urdf").dof == 7


def test_load_any_resolves_what_robot_accepts():
    assert robots.load_any("ur5").joint_names[0] == "shoulder_pan_joint"
    assert robots.load_any("PANDA").name == "panda"
    _same_robot(robots.load_any(PANDA_PACKAGE), robots.load("panda"))
    # URDF options apply to the shipped Panda too
    six = robots.load_any("panda", joints=[f"panda_joint{k}" for k in range(1, 7)], tool_frame="panda_link6")
    assert six.dof == 6 and six.tool_frame == "panda_link6" and six.name == "panda"
    with pytest.raises(InputError, match=r"^tool_frame: applies to URDF robots only \(panda or a \.urdf file\), got 'tool0' with built-in robot 'ur5'$"):
        robots.load_any("ur5", tool_frame="tool0")
    with pytest.raises(InputError, match=r"^robot: unknown robot 'ur10'; valid: panda, planar2, puma560, ur5, a \.urdf or \.xacro file or package://armtrack/\.\.\.$"):
        robots.load_any("ur10")


def test_missing_files_name_the_absolute_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(InputError) as ei:
        robots.from_urdf("nope.urdf")
    assert str(ei.value) == f"path: URDF file 'nope.urdf' does not exist (looked for '{tmp_path / 'nope.urdf'}')"
    # a link whose target is gone: ``ls`` lists it, the error says what it points to
    os.symlink("../gone/scenario.toml", tmp_path / "s.toml")
    with pytest.raises(InputError) as ei:
        read_toml("s.toml", "scenario")
    assert str(ei.value) == (f"scenario: file 's.toml' does not exist (looked for '{tmp_path / 's.toml'}'; "
                             f"it is a link to '../gone/scenario.toml', which does not exist)")
    with pytest.raises(InputError, match=r"^scenario: file '/.*/x\.toml' does not exist$"):  # absolute: as given
        read_toml(tmp_path / "x.toml", "scenario")
