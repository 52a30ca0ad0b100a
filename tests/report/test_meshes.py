"""Mesh visuals in the animation (report/meshes.py): STL and OBJ files read through coal
with their scale and origin, riding on their links, decimated to the triangle budget."""

import struct

import numpy as np
import pytest

from armtrack import robots
from armtrack.report import animation
from armtrack.report.meshes import MESH_TRIANGLES, decimate_to_budget, load_mesh


def _sphere(n_lat=40, n_lon=80):
    """A closed UV sphere of radius 1: (vertices, triangles) with 2·n_lon·(n_lat-1) triangles."""
    lat = np.pi * (np.arange(n_lat) + 1) / (n_lat + 1) - np.pi / 2
    lon = 2 * np.pi * np.arange(n_lon) / n_lon
    body = np.array([[np.cos(b) * np.cos(c), np.cos(b) * np.sin(c), np.sin(b)] for b in lat for c in lon])
    verts = np.vstack([body, [[0, 0, -1], [0, 0, 1]]])
    tris = []
    for a in range(n_lat - 1):
        for c in range(n_lon):
            p0, p1 = a * n_lon + c, a * n_lon + (c + 1) % n_lon
            tris += [[p0, p1, p1 + n_lon], [p0, p1 + n_lon, p0 + n_lon]]
    s, nn = n_lat * n_lon, n_lat * n_lon + 1
    for c in range(n_lon):
        tris += [[s, (c + 1) % n_lon, c], [nn, (n_lat - 1) * n_lon + c, (n_lat - 1) * n_lon + (c + 1) % n_lon]]
    return verts, np.array(tris)


def _write_stl(path, verts, tris):
    with open(path, "wb") as f:
        f.write(b"\0" * 80 + struct.pack("<I", len(tris)))
        for t in tris:
            f.write(struct.pack("<12fH", 0, 0, 0, *verts[t[0]], *verts[t[1]], *verts[t[2]], 0))


BOX_OBJ = """v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1
f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8
"""

URDF = """<?xml version="1.0"?>
<robot name="meshy">
  <link name="base_link"><visual><geometry><mesh filename="meshes/box.obj" scale="0.2 0.2 0.05"/></geometry></visual></link>
  <link name="link1">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <visual><origin xyz="0.3 0 0"/><geometry><mesh filename="package://meshy_description/ball.stl" scale="0.1 0.1 0.1"/></geometry></visual>
    <visual><geometry><mesh filename="package://meshy_description/absent.stl"/></geometry></visual>
  </link>
  <link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base_link"/><child link="link1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="2" effort="10"/></joint>
  <joint name="tool_joint" type="fixed"><parent link="link1"/><child link="tool"/><origin xyz="0.5 0 0"/></joint>
</robot>
"""


@pytest.fixture
def meshy(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "box.obj").write_text(BOX_OBJ)
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    verts, tris = _sphere()
    _write_stl(pkg / "ball.stl", verts, tris)
    (tmp_path / "meshy.urdf").write_text(URDF)
    robot = robots.load_any(str(tmp_path / "meshy.urdf"), package_paths={"meshy_description": pkg})
    return robot, tmp_path / "meshy.urdf", len(tris)


def test_stl_and_obj_meshes_ride_on_their_links_scaled(meshy):
    robot, urdf, n_ball = meshy
    assert n_ball > MESH_TRIANGLES  # the ball must be decimated
    vis = animation.urdf_visuals(robot, urdf)
    assert [(v.link, v.shape) for v in vis] == [("base_link", "mesh"), ("link1", "mesh")]  # absent.stl skipped
    box, ball = vis
    assert len(box.triangles) == 12 and len(box.triangles) + len(ball.triangles) <= MESH_TRIANGLES
    assert len(ball.triangles) >= MESH_TRIANGLES // 2
    q = np.array([[np.pi / 2]])  # link1 (and the ball 0.3 m along it) turned to +y
    _, _, verts, _ = animation._arm_kinematics(robot, q, vis)
    b, s = verts[0][:len(box.vertices)], verts[0][len(box.vertices):]
    assert np.allclose(b.min(axis=0), [-0.2, -0.2, -0.05]) and np.allclose(b.max(axis=0), [0.2, 0.2, 0.05])
    centre = (s.min(axis=0) + s.max(axis=0)) / 2
    assert np.allclose(centre, [0.0, 0.3, 0.1], atol=2e-3)
    assert np.allclose(s.max(axis=0) - s.min(axis=0), 0.2, atol=4e-3)  # radius 1 scaled by 0.1


def test_the_page_draws_the_meshes(meshy, tmp_path):
    robot, urdf, _ = meshy
    t = np.linspace(0.0, 1.0, 11)
    fig = animation.animation_figure(robot, t, np.linspace(0, 1, 11)[:, None])
    (mesh,) = [d for d in fig["data"] if d["type"] == "mesh3d"]
    assert mesh["name"] == "URDF visuals"


def test_a_mesh_within_the_budget_is_kept_and_decimation_is_deterministic():
    verts, tris = _sphere(10, 20)
    (same,) = decimate_to_budget([(verts, tris)], budget=len(tris))
    assert same[1] is tris
    a = decimate_to_budget([(verts, tris)], budget=100)
    b = decimate_to_budget([(verts, tris)], budget=100)
    assert len(a[0][1]) <= 100 and np.array_equal(a[0][0], b[0][0]) and np.array_equal(a[0][1], b[0][1])


def test_load_mesh_applies_the_scale(tmp_path):
    (tmp_path / "box.obj").write_text(BOX_OBJ)
    verts, tris = load_mesh(tmp_path / "box.obj", [1.0, 2.0, 3.0])
    assert tris.shape == (12, 3) and np.allclose(verts.max(axis=0), [1, 2, 3])


def test_a_22_s_page_with_meshes_at_the_budget_stays_under_10_mb(meshy, tmp_path):
    robot, urdf, _ = meshy
    t = np.arange(22001) * 1e-3
    q = np.sin(0.5 * t)[:, None]
    page = animation.animate(robot, t, q, tmp_path / "page.html")
    fig = animation.animation_figure(robot, t, q)
    mesh = [d for d in fig["data"] if d["type"] == "mesh3d"]
    assert len(mesh) == 1 and len(fig["frames"]) >= 200  # about 10 frames per second of motion
    assert page.stat().st_size <= 10_000_000


def test_the_shipped_panda_is_drawn_with_its_meshes():
    panda = robots.load("panda")
    vis = animation.urdf_visuals(panda, robots.panda_urdf_path())
    assert {v.link for v in vis} == {f"panda_link{k}" for k in range(8)} | {"panda_hand", "panda_leftfinger",
                                                                          "panda_rightfinger"}
    assert all(v.shape == "mesh" for v in vis)
    assert 1500 <= sum(len(v.triangles) for v in vis) <= MESH_TRIANGLES
