"""Physically impossible URDF inertials and degenerate joint axes are refused when the URDF is
loaded, in one line naming the file, the link or joint, the element and the value; real
URDFs' massless dummy links (a fixed tool frame, ``world``) and tiny inertias still load."""

from pathlib import Path

import numpy as np
import pytest

import armtrack.robots as robots
from armtrack.errors import InputError

FIX = Path(__file__).parent / "fixtures"
UNIT = 'ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"'


def _one(tmp_path, mass="1", inertia=UNIT, axis="0 0 1", tool="", name="one.urdf"):
    """base -> shoulder (revolute) -> arm [-> fixed tool0 with ``tool`` inside its link]."""
    body = (
        '<link name="base"/>'
        f'<link name="arm"><inertial><origin xyz="0 0 0.1"/><mass value="{mass}"/><inertia {inertia}/></inertial></link>'
        f'<joint name="shoulder" type="revolute"><parent link="base"/><child link="arm"/><axis xyz="{axis}"/>'
        '<limit lower="-2" upper="2" effort="40" velocity="2"/></joint>'
    )
    if tool is not None:
        body += (f'<link name="tool0">{tool}</link><joint name="tool_joint" type="fixed"><parent link="arm"/>'
                 '<child link="tool0"/><origin xyz="0 0 0.2"/></joint>')
    p = tmp_path / name
    p.write_text(f'<?xml version="1.0"?>\n<robot name="one">{body}</robot>\n')
    return p


def _refused(p, **options) -> str:
    with pytest.raises(InputError) as ei:
        robots.from_urdf(p, **options)
    msg = str(ei.value)
    assert "\n" not in msg and f"URDF '{p}'" in msg, msg
    return msg


# --------------------------------------------------------------------------------- mass
def test_negative_mass_is_refused_naming_the_link_and_value(tmp_path):
    p = _one(tmp_path, mass="-1")
    msg = _refused(p)
    assert msg.startswith("path: link 'arm': <mass> value='-1' must be >= 0 kg"), msg


@pytest.mark.parametrize("bad", ["nan", "inf", "-inf", "1e400", "heavy"])
def test_non_finite_mass_is_refused_as_must_be_finite(tmp_path, bad):
    # urdfdom only prints a warning for these and Pinocchio loads the link as massless
    msg = _refused(_one(tmp_path, mass=bad))
    assert msg.startswith(f"path: link 'arm': <mass> value={bad!r} must be a finite number"), msg


def test_a_moving_link_without_mass_is_refused(tmp_path):
    msg = _refused(_one(tmp_path, mass="0", inertia='ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'))
    assert msg.startswith("path: link 'arm' (moved by joint 'shoulder'): mass must be > 0 kg, got 0"), msg


def test_a_massless_link_between_two_joints_loads_when_the_joints_beyond_move_mass(tmp_path):
    """A gimbal's middle link: the first joint moves the mass of the second's link."""
    body = (
        '<link name="base"/><link name="mid"/>'
        f'<link name="arm"><inertial><origin xyz="0 0 0.1"/><mass value="1"/><inertia {UNIT}/></inertial></link>'
        '<joint name="yaw" type="revolute"><parent link="base"/><child link="mid"/><axis xyz="0 0 1"/>'
        '<limit lower="-2" upper="2" effort="40" velocity="2"/></joint>'
        '<joint name="pitch" type="revolute"><parent link="mid"/><child link="arm"/><axis xyz="0 1 0"/>'
        '<limit lower="-2" upper="2" effort="40" velocity="2"/></joint>'
    )
    p = tmp_path / "gimbal.urdf"
    p.write_text(f'<?xml version="1.0"?>\n<robot name="gimbal">{body}</robot>\n')
    r = robots.from_urdf(p)
    assert r.dof == 2 and np.all(np.linalg.eigvalsh(r.mass_matrix(np.array([0.0, 0.5]))) > 0)


def test_massless_fixed_links_and_tiny_inertias_load(tmp_path):
    zero = '<inertial><mass value="0"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
    r = robots.from_urdf(_one(tmp_path, tool=zero))  # a massless fixed tool frame, as UR's tool0
    assert r.tool_frame == "tool0"
    # the moving link massless, its mass on the link fixed to it: the joint moves that mass
    heavy = f'<inertial><mass value="2"/><inertia {UNIT}/></inertial>'
    r = robots.from_urdf(_one(tmp_path, mass="0", inertia='ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"', tool=heavy))
    assert r.base_model.inertias[1].mass == pytest.approx(2.0)
    # tiny masses and inertias (dummy links), a point mass and a thin rod (ixx = iyy + izz) load
    for mass, inertia in (("1e-9", 'ixx="1e-12" ixy="0" ixz="0" iyy="1e-12" iyz="0" izz="1e-12"'),
                          ("0.5", 'ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"'),
                          ("4", 'ixx="0.3" ixy="0" ixz="0" iyy="0" iyz="0" izz="0.3"')):
        assert robots.from_urdf(_one(tmp_path, mass=mass, inertia=inertia)).dof == 1


# ------------------------------------------------------------------------------ inertia
@pytest.mark.parametrize("inertia, moments", [
    ('ixx="-0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"', "-0.01, 0.01, 0.01"),  # negative moment
    ('ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.05"', "0.01, 0.01, 0.05"),  # ixx + iyy < izz
    ('ixx="0.01" ixy="0.02" ixz="0" iyy="0.01" iyz="0" izz="0.01"', "-0.01, 0.01, 0.03"),  # not positive semi-definite
], ids=["negative-ixx", "triangle", "indefinite"])
def test_impossible_inertia_is_refused_naming_the_link_and_values(tmp_path, inertia, moments):
    msg = _refused(_one(tmp_path, inertia=inertia))
    values = " ".join(f"{a}={v!r}" for a, v in (kv.split("=") for kv in inertia.replace('"', "").split()))
    assert msg.startswith(f"path: link 'arm': <inertia> {values} is not a physical inertia: principal moments "
                          f"({moments}) kg·m²"), msg


def test_non_finite_inertia_is_refused(tmp_path):
    msg = _refused(_one(tmp_path, inertia=UNIT.replace('iyz="0"', 'iyz="nan"')))
    assert msg.startswith("path: link 'arm': <inertia> iyz='nan' must be a finite number"), msg


def test_impossible_inertia_on_a_locked_or_fixed_link_is_refused_too(tmp_path):
    bad = '<inertial><mass value="-0.2"/><inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial>'
    msg = _refused(_one(tmp_path, tool=bad))
    assert msg.startswith("path: link 'tool0': <mass> value='-0.2' must be >= 0 kg"), msg


# --------------------------------------------------------------------------------- axis
def test_zero_axis_is_refused_at_load_naming_joint_and_axis(tmp_path):
    msg = _refused(_one(tmp_path, axis="0 0 0"))
    assert msg.startswith("path: joint 'shoulder': <axis> xyz='0 0 0' must be a nonzero vector"), msg


@pytest.mark.parametrize("axis", ["1e-200 0 0", "0 0", "inf 0 0", "0 x 1"])
def test_degenerate_or_malformed_axis_is_refused(tmp_path, axis):
    msg = _refused(_one(tmp_path, axis=axis))
    assert msg.startswith(f"path: joint 'shoulder': <axis> xyz={axis!r} must be"), msg


def test_zero_axis_on_a_locked_joint_is_refused_too(tmp_path):
    p = _one(tmp_path, tool=None)
    text = p.read_text().replace("</robot>", (
        f'<link name="finger"><inertial><mass value="0.1"/><inertia {UNIT}/></inertial></link>'
        '<joint name="finger_joint" type="prismatic"><parent link="arm"/><child link="finger"/><axis xyz="0 0 0"/>'
        '<limit lower="0" upper="0.04" effort="10" velocity="0.1"/></joint></robot>'))
    p.write_text(text)
    msg = _refused(p)
    assert msg.startswith("path: joint 'finger_joint': <axis> xyz='0 0 0' must be a nonzero vector"), msg


def test_a_non_unit_axis_is_normalized_as_the_urdf_spec_says(tmp_path):
    unit = robots.from_urdf(_one(tmp_path, axis="0 0.6 0.8", name="unit.urdf"))
    long = robots.from_urdf(_one(tmp_path, axis="0 3 4", name="long.urdf"))
    q = np.array([0.7])
    np.testing.assert_allclose(long.fk(q), unit.fk(q), rtol=0, atol=1e-12)
    np.testing.assert_allclose(long.mass_matrix(q), unit.mass_matrix(q), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------- CLI
def test_cli_robots_refuses_in_one_line_with_exit_2(tmp_path, capsys):
    from armtrack.cli import main

    for p, said in ((_one(tmp_path, mass="-1", name="neg.urdf"), "link 'arm': <mass> value='-1'"),
                    (_one(tmp_path, axis="0 0 0", name="axis.urdf"), "joint 'shoulder': <axis> xyz='0 0 0'")):
        assert main(["robots", "--robot", str(p)]) == 2
        out, err = capsys.readouterr()
        assert out == "" and err.count("\n") == 1 and said in err and str(p) in err, err


def test_cli_simulate_refuses_a_zero_axis_at_load(tmp_path, capsys, monkeypatch):
    from armtrack.cli import main

    p = _one(tmp_path, axis="0 0 0")
    sc = tmp_path / "sc.toml"
    sc.write_text(f'name = "sc"\nrobot = {{ urdf = "{p}" }}\nduration_s = 0.2\n[reference]\nmethod = "quintic"\n'
                  'segment_s = 1.0\nwaypoints = [[0.0], [0.2]]\n[controller]\nname = "ctc"\n')
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", str(sc), "--out", "sim"]) == 2
    out, err = capsys.readouterr()
    assert "joint 'shoulder': <axis> xyz='0 0 0' must be a nonzero vector" in err and str(p) in err, err
    assert "motion subspace" not in err and err.count("\n") == 1


# ------------------------------------------------------------------- every shipped robot
@pytest.mark.parametrize("name", robots.names())
def test_every_shipped_robot_still_loads(name):
    assert robots.load(name).dof > 0


_SHIPPED_AND_FIXTURE_URDFS = sorted([*Path(robots.__file__).parent.glob("data/**/*.urdf"), *FIX.glob("**/*.urdf")])
_OPTIONS = {"solo12.urdf": [{"joints": [f"{leg}_HAA", f"{leg}_HFE", f"{leg}_KFE"]} for leg in ("FL", "FR", "HL", "HR")]}


def test_the_urdf_list_holds_the_shipped_panda_and_the_real_fixtures():
    names = {p.name for p in _SHIPPED_AND_FIXTURE_URDFS}
    assert {"panda.urdf", "ur5_robot.urdf", "ur10_robot.urdf", "kinova.urdf", "solo12.urdf"} <= names


@pytest.mark.parametrize("path", _SHIPPED_AND_FIXTURE_URDFS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_every_shipped_and_fixture_urdf_still_loads(path):
    """Their massless dummy links (world, base, tool0, ee_link, panda_link8) and tiny
    finger/foot inertias are accepted."""
    for options in _OPTIONS.get(path.name, [{}]):
        assert robots.from_urdf(path, **options).dof > 0


def test_an_inertia_missing_an_entry_is_refused_not_read_as_a_point_mass(tmp_path):
    # urdfdom warns and Pinocchio loads the link as a point mass (zero rotational inertia)
    msg = _refused(_one(tmp_path, inertia=UNIT.replace(' ixz="0"', "")))
    assert msg.startswith("path: link 'arm': <inertia> must give ixx, ixy, ixz, iyy, iyz, izz; ixz is missing"), msg


def test_an_inertial_without_mass_is_refused(tmp_path):
    p = _one(tmp_path)
    p.write_text(p.read_text().replace('<mass value="1"/>', ""))  # urdfdom warns and drops the <inertial>
    msg = _refused(p)
    assert msg.startswith("path: link 'arm': <inertial> must hold <mass value=...>"), msg


def test_an_inertial_without_inertia_is_refused(tmp_path):
    p = _one(tmp_path)
    p.write_text(p.read_text().replace(f"<inertia {UNIT}/>", ""))  # urdfdom warns and loads a point mass
    msg = _refused(p)
    assert msg.startswith("path: link 'arm': <inertial> must hold <inertia"), msg
