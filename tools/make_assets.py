#!/usr/bin/env python3
"""Generates the meshes in assets/ (binary STL). Run: python3 tools/make_assets.py

plate.stl: a flat square plate, 40 mm x 40 mm at z = 0, centred on the origin, 8 x 8 quads
split along alternating diagonals (vertices shared by 4 and 8 triangles), so a sphere
dropped on its centre lands exactly on a vertex.
"""
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
ASSETS = os.path.join(HERE, "..", "assets")


def write_stl(path, tris):
    with open(path, "wb") as f:
        f.write(b"sypka generated".ljust(80, b" "))
        f.write(struct.pack("<I", len(tris)))
        for a, b, c in tris:
            u = [b[i] - a[i] for i in range(3)]
            v = [c[i] - a[i] for i in range(3)]
            n = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
            ln = sum(x * x for x in n) ** 0.5 or 1.0
            f.write(struct.pack("<3f", *[x / ln for x in n]))
            for p in (a, b, c):
                f.write(struct.pack("<3f", *p))
            f.write(b"\0\0")


def plate(size=0.04, n=8):
    h = size / n
    tris = []
    for i in range(n):
        for j in range(n):
            x0, y0 = -size / 2 + i * h, -size / 2 + j * h
            p = [(x0, y0, 0.0), (x0 + h, y0, 0.0), (x0 + h, y0 + h, 0.0), (x0, y0 + h, 0.0)]
            if (i + j) % 2 == 0:
                tris += [(p[0], p[1], p[2]), (p[0], p[2], p[3])]
            else:
                tris += [(p[0], p[1], p[3]), (p[1], p[2], p[3])]
    return tris


if __name__ == "__main__":
    os.makedirs(ASSETS, exist_ok=True)
    write_stl(os.path.join(ASSETS, "plate.stl"), plate())
    print("wrote assets/plate.stl")
