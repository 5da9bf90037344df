#!/usr/bin/env python3
"""Writes the sample designs of `microtexture displace` (docs/guide/displace-and-print.md):
cylinder.obj — a closed cylinder, radius 10 mm, 20 mm high, axis z, 48 facets around, with
texture coordinates (side: u around from +x counter-clockwise, v up; caps: planar), so its UVs
have a seam down the side and around both rims; box.stl — a closed 30 x 20 x 10 mm box, binary
STL, every facet with its own three corners. Both wound counter-clockwise seen from outside."""
import math
import struct

R, H, N = 10.0, 20.0, 48

def cylinder():
    v, vt, f = [], [], []
    for z in (-H / 2, H / 2):
        for k in range(N):
            a = 2 * math.pi * k / N
            v.append((R * math.cos(a), R * math.sin(a), z))
    v += [(0.0, 0.0, -H / 2), (0.0, 0.0, H / 2)]
    bottom_centre, top_centre = 2 * N + 1, 2 * N + 2  # 1-based
    for j in range(2):  # side UVs, seam column duplicated at u = 1
        for k in range(N + 1):
            vt.append((k / N, float(j)))
    for k in range(N):  # cap UVs: planar
        a = 2 * math.pi * k / N
        vt.append((0.5 + 0.5 * math.cos(a), 0.5 + 0.5 * math.sin(a)))
    vt.append((0.5, 0.5))
    cap = 2 * (N + 1) + 1  # 1-based first cap UV
    for k in range(N):
        n = (k + 1) % N
        b0, b1, t0, t1 = k + 1, n + 1, N + k + 1, N + n + 1
        u0, u1, w0, w1 = k + 1, k + 2, N + 1 + k + 1, N + 1 + k + 2
        f.append(((b0, u0), (b1, u1), (t1, w1)))
        f.append(((b0, u0), (t1, w1), (t0, w0)))
        f.append(((bottom_centre, cap + N), (b1, cap + n), (b0, cap + k)))
        f.append(((top_centre, cap + N), (t0, cap + k), (t1, cap + n)))
    with open("cylinder.obj", "w") as out:
        out.write("# closed cylinder r = 10 mm, h = 20 mm, axis z; units mm (make-designs.py)\n")
        out.writelines(f"v {x:.9g} {y:.9g} {z:.9g}\n" for x, y, z in v)
        out.writelines(f"vt {u:.9g} {w:.9g}\n" for u, w in vt)
        out.writelines("f " + " ".join(f"{a}/{b}" for a, b in face) + "\n" for face in f)

def box():
    sx, sy, sz = 15.0, 10.0, 5.0
    corners = [(x, y, z) for z in (-sz, sz) for y in (-sy, sy) for x in (-sx, sx)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    facets = [(q[0], q[1], q[2]) for q in quads] + [(q[0], q[2], q[3]) for q in quads]
    with open("box.stl", "wb") as out:
        out.write(b"30 x 20 x 10 mm box, units mm (make-designs.py)".ljust(80, b" "))
        out.write(struct.pack("<I", len(facets)))
        for t in facets:
            out.write(struct.pack("<3f", 0, 0, 0))
            for c in t:
                out.write(struct.pack("<3f", *corners[c]))
            out.write(b"\0\0")

cylinder()
box()
