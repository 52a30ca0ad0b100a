"""URDF ``<visual>`` meshes for the animation pages: read, scaled, decimated to a budget.

A mesh file (STL, DAE, OBJ: whatever coal's Assimp-based ``MeshLoader`` reads) is loaded
with its ``scale``; the meshes of one robot are then decimated together to at most
:data:`MESH_TRIANGLES` triangles (quadric decimation, ``fast_simplification``), each
keeping ``min(its count, cap)`` triangles with one ``cap`` for all, the largest that fits
(small meshes stay whole; the large ones share the rest equally), because every animation
frame carries every vertex of every solid.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["MESH_TRIANGLES", "load_mesh", "decimate_to_budget"]

#: Most triangles of all the mesh visuals of one robot, drawn in every frame.
MESH_TRIANGLES = 2000
#: Fewest triangles a decimated mesh keeps.
_MIN_TRIANGLES = 8


def load_mesh(path: Path, scale) -> tuple[np.ndarray, np.ndarray]:
    """Vertices ``(m, 3)`` [m, in the mesh's frame, scaled] and triangles ``(f, 3)`` of a
    mesh file, through coal's mesh loader (the one Pinocchio uses)."""
    import coal

    mesh = coal.MeshLoader().load(str(path), np.asarray(scale, dtype=float))
    verts = np.array(mesh.vertices(), dtype=float).reshape(-1, 3)
    tris = np.array([[t[0], t[1], t[2]] for t in (mesh.tri_indices(i) for i in range(mesh.num_tris))],
                    dtype=np.int64).reshape(-1, 3)
    return verts, tris


def _cap(sizes, budget: int) -> int:
    """The largest ``cap`` with ``sum(min(n, cap) for n in sizes) <= budget``."""
    left = budget
    ordered = sorted(sizes)
    for k, n in enumerate(ordered):
        cap = left // (len(ordered) - k)
        if n > cap:
            return max(_MIN_TRIANGLES, cap)
        left -= n
    return max(ordered, default=0)


def decimate_to_budget(meshes, budget: int = MESH_TRIANGLES) -> list[tuple[np.ndarray, np.ndarray]]:
    """``meshes`` (a list of ``(vertices, triangles)``) with at most ``budget`` triangles in
    all (module doc: one cap for every mesh; meshes within it unchanged). A mesh the
    decimator cannot bring down to the cap (many separate parts) keeps what it reached, and
    the others share what is left, once; only then can the total exceed the budget."""
    if sum(len(t) for _, t in meshes) <= budget:
        return list(meshes)
    import fast_simplification

    def reduce(k, target):
        verts, tris = meshes[k]
        if len(tris) <= target:
            return verts, tris
        v, t = fast_simplification.simplify(verts.astype(np.float64), tris.astype(np.int64),
                                            target_reduction=1.0 - target / len(tris))
        return np.asarray(v, dtype=float), np.asarray(t, dtype=np.int64)

    cap = _cap([len(t) for _, t in meshes], budget)
    out = [reduce(k, cap) for k in range(len(meshes))]
    stuck = [k for k, (_, t) in enumerate(out) if len(t) > cap]
    rest = [k for k in range(len(meshes)) if k not in stuck]
    if stuck and rest and sum(len(t) for _, t in out) > budget:
        left = budget - sum(len(out[k][1]) for k in stuck)
        cap = _cap([len(meshes[k][1]) for k in rest], max(left, _MIN_TRIANGLES * len(rest)))
        for k in rest:
            out[k] = reduce(k, cap)
    return out
