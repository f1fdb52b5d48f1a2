#!/usr/bin/env python3
"""Generates the meshes in assets/ (binary STL). Run: python3 tools/make_assets.py

plate.stl: a flat square plate, 40 mm x 40 mm at z = 0, centred on the origin, 8 x 8 quads
split along alternating diagonals (vertices shared by 4 and 8 triangles), so a sphere
dropped on its centre lands exactly on a vertex.

rock.stl: a crushed-rock grain, the convex hull of 14 points on an ellipsoid of semi-axes
30 x 22 x 16 mm (radii jittered 0.8-1.0, seed 26; 37 x 36 x 30 mm across): the polyhedron the shipped `rock8`
template fills (`sypka template assets/rock.stl --spheres 8`, assets/templates.ron).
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


def arc_sheet(center, radius, th0, th1, n_arc, span, n_span, plane):
    """A curved sheet: an arc (degrees th0 -> th1 about `center`, in the given plane) swept
    along the third axis over `span` = (lo, hi). plane "xz": the arc lies in x-z and is swept
    along y; plane "yz": the arc lies in y-z and is swept along x. Coordinates in m."""
    import math
    pts = []
    for i in range(n_arc + 1):
        th = math.radians(th0 + (th1 - th0) * i / n_arc)
        a, b = center[0] + radius * math.cos(th), center[1] + radius * math.sin(th)
        row = []
        for j in range(n_span + 1):
            w = span[0] + (span[1] - span[0]) * j / n_span
            row.append((a, w, b) if plane == "xz" else (w, a, b))
        pts.append(row)
    tris = []
    for i in range(n_arc):
        for j in range(n_span):
            p00, p10, p11, p01 = pts[i][j], pts[i + 1][j], pts[i + 1][j + 1], pts[i][j + 1]
            tris += [(p00, p10, p11), (p00, p11, p01)]
    return tris


# Transfer chute (scenarios/transfer_chute.ron), world coordinates, m. The feed belt runs
# along +x and ends at the head pulley at x = 0 (belt top z = 2.0); the receiving belt runs
# along +y at z = 0.2 below the chute.
def hood():
    """Hood: a concave arc in x-z (centre (0.05, 1.55), R 0.85 m, from 75 deg down to -15 deg)
    across y = -0.45..0.45: it catches the trajectory off the head pulley and turns it down."""
    return arc_sheet((0.05, 1.55), 0.85, 75.0, -15.0, 30, (-0.45, 0.45), 6, "xz")


def spoon():
    """Spoon: a concave arc in y-z (centre (0.7, 1.3), R 1.05 m, from 180 deg to 270 deg) across
    x = 0.4..1.2: it turns the falling stream into the receiving belt's direction (+y) and
    sets it down tangentially at z = 0.25."""
    return arc_sheet((0.7, 1.3), 1.05, 180.0, 270.0, 30, (0.4, 1.2), 8, "yz")


def annulus(d_orifice, r_outer=0.105, nseg=64):
    """Silo bottom plate at z = 0: an annulus with a central orifice of diameter d_orifice,
    outer radius r_outer, 64 segments (as ../shared/anchors/make_plate_stl.py)."""
    import math
    ri = d_orifice / 2.0
    p = lambda r, k: (r * math.cos(2 * math.pi * k / nseg), r * math.sin(2 * math.pi * k / nseg), 0.0)
    tris = []
    for k in range(nseg):
        a, b, c, d = p(ri, k), p(ri, k + 1), p(r_outer, k), p(r_outer, k + 1)
        tris += [(a, c, d), (a, d, b)]
    return tris


def rock(n=14, axes=(0.030, 0.022, 0.016), seed=26):
    """Convex hull of n random points on a jittered ellipsoid, by brute force: a triple of
    points is a face when every other point lies strictly behind its plane (the points are
    in general position, so every face is a triangle); faces wound outwards."""
    import math
    import random
    rnd = random.Random(seed)
    pts = []
    for _ in range(n):
        z = rnd.uniform(-1.0, 1.0)
        phi = rnd.uniform(0.0, 2.0 * math.pi)
        s = math.sqrt(1.0 - z * z) * rnd.uniform(0.8, 1.0)
        r = rnd.uniform(0.8, 1.0)
        u = (s * math.cos(phi), s * math.sin(phi), z * r)
        pts.append(tuple(axes[i] * u[i] for i in range(3)))
    sub = lambda a, b: [a[i] - b[i] for i in range(3)]
    cross = lambda u, v: [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
    dot = lambda u, v: sum(u[i] * v[i] for i in range(3))
    tris = []
    for i in range(n):
        for j in range(i + 1, n):
            for k in range(j + 1, n):
                a, b, c = pts[i], pts[j], pts[k]
                nrm = cross(sub(b, a), sub(c, a))
                side = [dot(nrm, sub(p, a)) for m, p in enumerate(pts) if m not in (i, j, k)]
                if all(x < 0 for x in side):
                    tris.append((a, b, c))
                elif all(x > 0 for x in side):
                    tris.append((a, c, b))
    return tris


if __name__ == "__main__":
    os.makedirs(ASSETS, exist_ok=True)
    meshes = [("plate.stl", plate()), ("hood.stl", hood()), ("spoon.stl", spoon()),
              ("hopper_plate_D060.stl", annulus(0.06)), ("hopper_plate_D080.stl", annulus(0.08)), ("rock.stl", rock())]
    for name, tris in meshes:
        write_stl(os.path.join(ASSETS, name), tris)
        print(f"wrote assets/{name} ({len(tris)} triangles)")
