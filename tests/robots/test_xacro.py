"""Robots from xacro (robots/xacro.py): a multi-file xacro of the shipped Panda (macros,
includes through $(find), arguments) expands to the same arm; packages resolve through
package_paths or ROS_PACKAGE_PATH with no ROS installed; mistakes are refused in one line."""

import sys
from pathlib import Path

import numpy as np
import pytest

from armtrack import robots
from armtrack.errors import InputError

PKG_DIR = Path(__file__).resolve().parent / "fixtures" / "xacro_panda" / "panda_test_description"
XACRO = PKG_DIR / "urdf" / "panda.urdf.xacro"
PKG = {"panda_test_description": str(PKG_DIR)}


def test_the_xacro_panda_is_the_shipped_panda():
    ours, shipped = robots.load_any(str(XACRO), package_paths=PKG), robots.load("panda")
    assert ours.joint_names == shipped.joint_names and ours.tool_frame == shipped.tool_frame == "panda_hand_tcp"
    for attr in ("position_lower", "position_upper", "velocity_limit", "effort_limit"):
        assert np.array_equal(getattr(ours, attr), getattr(shipped, attr))
    rng = np.random.default_rng(29)
    for _ in range(20):
        q = rng.uniform(shipped.position_lower, shipped.position_upper)
        assert np.allclose(ours.fk(q), shipped.fk(q), rtol=0, atol=1e-14)
        assert np.allclose(ours.mass_matrix(q), shipped.mass_matrix(q), rtol=0, atol=1e-14)
    assert ours.name == "panda.urdf.xacro" and ours.source.startswith(f"xacro {XACRO} (robot 'panda'; chain")
    assert ours.urdf.base_dir == str(XACRO.parent) and ours.urdf.package_paths == tuple(PKG.items())


def test_xacro_arguments_reach_the_description():
    r = robots.from_xacro(XACRO, package_paths=PKG, xacro_args={"arm_id": "fr3", "hand": "false"})
    assert r.joint_names == tuple(f"fr3_joint{k}" for k in range(1, 8))
    assert r.tool_frame == "fr3_link8"  # no hand: the flange link
    assert "with arm_id=fr3, hand=false" in r.source
    assert robots.from_xacro(XACRO, package_paths=PKG, xacro_args=["arm_id=a"]).joint_names[0] == "a_joint1"


def test_ros_package_path_finds_the_package(monkeypatch):
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(PKG_DIR.parent))
    assert robots.load_any(str(XACRO)).dof == 7


def test_the_ament_stand_in_lives_only_during_the_expansion():
    before = {k: sys.modules.get(k) for k in ("ament_index_python", "ament_index_python.packages")}
    robots.expand_xacro(XACRO, package_paths=PKG)
    assert {k: sys.modules.get(k) for k in before} == before


def test_an_unknown_package_is_refused_in_one_line(monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    with pytest.raises(InputError) as info:
        robots.load_any(str(XACRO))
    msg = str(info.value)
    assert "\n" not in msg and msg.startswith(f"path: cannot expand xacro '{XACRO}': ")
    assert "ROS package 'panda_test_description' not found" in msg and "--package-path panda_test_description=DIR" in msg


def test_bad_inputs_are_refused(tmp_path):
    with pytest.raises(InputError, match=r"package_paths\[0\]: must be PKG=DIR, got 'x'"):
        robots.from_xacro(XACRO, package_paths=["x"])
    with pytest.raises(InputError, match=r"package_paths\['p'\]: folder .*nowhere.* does not exist"):
        robots.from_xacro(XACRO, package_paths={"p": tmp_path / "nowhere"})
    with pytest.raises(InputError, match=r"xacro_args\[0\]: must be NAME=VALUE, got 'hand'"):
        robots.from_xacro(XACRO, package_paths=PKG, xacro_args=["hand"])
    with pytest.raises(InputError, match="path: xacro file .*missing.xacro"):
        robots.from_xacro(tmp_path / "missing.xacro")
    broken = tmp_path / "broken.urdf.xacro"
    broken.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="b"><link name="${undefined_name}"/></robot>')
    with pytest.raises(InputError, match=r"cannot expand xacro .*undefined_name"):
        robots.from_xacro(broken)
    with pytest.raises(InputError, match="xacro_args: apply to a .xacro robot only"):
        robots.load_any(str(robots.panda_urdf_path()), xacro_args={"a": "b"})


def test_the_expansion_goes_through_the_urdf_loader(tmp_path):
    """What the URDF loader refuses in a file it refuses in an expansion, naming the xacro file."""
    p = tmp_path / "still.urdf.xacro"
    p.write_text('<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="still"><link name="a"/></robot>')
    with pytest.raises(InputError, match=rf"path: URDF '{p} \(expanded\)' has no movable joints"):
        robots.from_xacro(p)


def test_a_doctype_is_refused_before_xacro_reads_the_file(tmp_path):
    p = tmp_path / "bomb.urdf.xacro"
    p.write_text('<?xml version="1.0"?><!DOCTYPE robot [<!ENTITY a "aaaaaaaa"><!ENTITY b "&a;&a;&a;&a;">]>'
                 '<robot xmlns:xacro="http://www.ros.org/wiki/xacro" name="b"><link name="&b;"/></robot>')
    with pytest.raises(InputError, match=r"path: xacro file .* has <!DOCTYPE robot> declaring the entities a, b"):
        robots.from_xacro(p)
