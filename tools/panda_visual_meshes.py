"""Make the shipped Panda's visual meshes from example-robot-data's (run once, by hand).

Reads ``panda_description/meshes/visual/*.dae`` of an unpacked ``example-robot-data`` wheel
(PyPI, 6.0.0; Apache-2.0) through coal's mesh loader, decimates each to ``--triangles``
triangles (quadric decimation, fast-simplification) and writes it as binary STL into
``src/armtrack/robots/data/panda/meshes/visual/``; the animation decimates all of a robot's
meshes together to at most 2000 triangles, so 180 per mesh (11 meshes) needs no more.

    python tools/panda_visual_meshes.py ERD_PREFIX/share/example-robot-data/robots/panda_description
"""

from __future__ import annotations

import argparse
import struct
from pathlib import Path

import numpy as np

from armtrack.report.meshes import decimate_to_budget, load_mesh

OUT = Path(__file__).resolve().parents[1] / "src" / "armtrack" / "robots" / "data" / "panda" / "meshes" / "visual"


def write_stl(path: Path, verts: np.ndarray, tris: np.ndarray) -> None:
    with open(path, "wb") as f:
        f.write(b"armtrack: decimated from example-robot-data panda_description (Apache-2.0)".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for t in tris:
            a, b, c = verts[t[0]], verts[t[1]], verts[t[2]]
            n = np.cross(b - a, c - a)
            n = n / (np.linalg.norm(n) or 1.0)
            f.write(struct.pack("<12fH", *n, *a, *b, *c, 0))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("panda_description", type=Path)
    ap.add_argument("--triangles", type=int, default=180)
    a = ap.parse_args(argv)
    OUT.mkdir(parents=True, exist_ok=True)
    for dae in sorted((a.panda_description / "meshes" / "visual").glob("*.dae")):
        mesh = load_mesh(dae, [1.0, 1.0, 1.0])
        (small,) = decimate_to_budget([mesh], budget=a.triangles)
        write_stl(OUT / (dae.stem + ".stl"), *small)
        print(f"{dae.name}: {len(mesh[1])} -> {len(small[1])} triangles")


if __name__ == "__main__":
    main()
