"""Naive numpy/trimesh displacement: the baseline of `microtexture bench --displace`.

usage: numpy_displace.py DESIGN.stl TILE.f64 box|cylindrical W H TILE_W_MM TILE_H_MM OX OY OZ RADIUS_MM MAX_EDGE_MM OUT.stl

Reads the design with trimesh (vertices merged), splits every triangle uniformly with
trimesh.remesh.subdivide_to_size until its edges are at most MAX_EDGE_MM, takes trimesh's
vertex normals, maps each vertex (cylindrical: s = R·atan2(y, x), t = z about the origin; box:
the axis of its normal's largest component, seen from outside), samples the seamless tile
(W × H f64 heights in mm, row 0 on top) with scipy's periodic cubic spline, moves the vertices
along their normals and writes binary STL. Prints the stage times and the triangles out.
"""
import sys
import time

import numpy as np
import trimesh
from scipy.ndimage import map_coordinates


def main():
    design, tile_path, mapping = sys.argv[1:4]
    w, h = int(float(sys.argv[4])), int(float(sys.argv[5]))
    tile_w, tile_h, ox, oy, oz, radius, max_edge = map(float, sys.argv[6:13])
    out = sys.argv[13]
    tile = np.fromfile(tile_path, dtype="<f8").reshape(h, w)

    t0 = time.perf_counter()
    mesh = trimesh.load(design, process=True)
    t1 = time.perf_counter()
    vertices, faces = trimesh.remesh.subdivide_to_size(mesh.vertices, mesh.faces, max_edge, max_iter=40)
    refined = trimesh.Trimesh(vertices, faces, process=True)
    t2 = time.perf_counter()
    q = refined.vertices - np.array([ox, oy, oz])
    normals = refined.vertex_normals
    if mapping == "cylindrical":
        s, t = radius * np.arctan2(q[:, 1], q[:, 0]), q[:, 2]
    else:
        axis = np.argmax(np.abs(normals), axis=1)
        positive = normals[np.arange(len(q)), axis] >= 0
        x, y, z = q[:, 0], q[:, 1], q[:, 2]
        s = np.select(
            [(axis == 0) & positive, axis == 0, (axis == 1) & positive, axis == 1, positive],
            [y, -y, -x, x, x],
            -x,
        )
        t = np.where(axis == 2, y, z)
    col = s / (tile_w / w) + w / 2 - 0.5
    row = h / 2 - 0.5 - t / (tile_h / h)
    heights = map_coordinates(tile, [row, col], order=3, mode="grid-wrap")
    displaced = refined.vertices + normals * heights[:, None]
    t3 = time.perf_counter()
    trimesh.Trimesh(displaced, refined.faces, process=False).export(out)
    t4 = time.perf_counter()
    ms = lambda a, b: f"{(b - a) * 1e3:.0f}"
    print(
        f"{len(mesh.faces)} → {len(refined.faces)} triangles; read {ms(t0, t1)} ms, refine {ms(t1, t2)} ms, "
        f"sample {ms(t2, t3)} ms, write {ms(t3, t4)} ms; total {ms(t0, t4)} ms"
    )


if __name__ == "__main__":
    main()
