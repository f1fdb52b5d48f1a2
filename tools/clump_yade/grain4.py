#!/usr/bin/env python3
"""Mass properties of Sypka's grain4 template (scenarios/angle_of_repose_angular.ron), for heap.py.

    python3 grain4.py [N]        # N x N columns over the footprint (default 1024)

The union of the four spheres is integrated column by column as Sypka's src/clump/template.rs
does: each (x, y) column cut by every sphere in an exact z-interval, the intervals merged.
Prints the centre of mass, the bounding radius about it (max |c_k - COM| + r_k), the volume
and principal moments of the template as written and scaled to bounding radius 1.
"""
import math, sys
import numpy as np

C = np.array([(0.26, 0.26, 0.26), (-0.26, -0.26, 0.26), (-0.26, 0.26, -0.26), (0.26, -0.26, -0.26)])
R = np.array([0.55] * 4)


def union_props(C, R, n):
    lo, hi = (C - R[:, None]).min(0), (C + R[:, None]).max(0)
    xs = lo[0] + (np.arange(n) + 0.5) * (hi[0] - lo[0]) / n
    ys = lo[1] + (np.arange(n) + 0.5) * (hi[1] - lo[1]) / n
    dA = (hi[0] - lo[0]) * (hi[1] - lo[1]) / n / n
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    X, Y = X.ravel(), Y.ravel()
    ivs = []
    for c, r in zip(C, R):
        h2 = r * r - (X - c[0]) ** 2 - (Y - c[1]) ** 2
        h = np.sqrt(np.maximum(h2, 0.0))
        a = np.where(h2 > 0, c[2] - h, np.nan); b = np.where(h2 > 0, c[2] + h, np.nan)
        ivs.append((a, b))
    A = np.stack([i[0] for i in ivs], 1); B = np.stack([i[1] for i in ivs], 1)
    # merge intervals per column (4 spheres: sort by start)
    order = np.argsort(np.where(np.isnan(A), np.inf, A), axis=1)
    A = np.take_along_axis(A, order, 1); B = np.take_along_axis(B, order, 1)
    m0 = np.zeros(len(X)); m1 = np.zeros(len(X)); m2 = np.zeros(len(X))
    cs = A[:, 0].copy(); ce = B[:, 0].copy()
    def flush(mask, s, e):
        m0[mask] += (e - s)[mask]; m1[mask] += ((e ** 2 - s ** 2) / 2)[mask]; m2[mask] += ((e ** 3 - s ** 3) / 3)[mask]
    for k in range(1, 4):
        a, b = A[:, k], B[:, k]
        valid = ~np.isnan(a) & ~np.isnan(cs)
        disjoint = valid & (a > ce)
        flush(disjoint, cs, ce)
        cs = np.where(disjoint, a, cs)
        ce = np.where(valid & ~disjoint, np.maximum(ce, b), np.where(disjoint, b, ce))
    flush(~np.isnan(cs), cs, ce)
    V = m0.sum() * dA
    com = np.array([(X * m0).sum(), (Y * m0).sum(), m1.sum()]) * dA / V
    # second moments about the origin
    Sxx = (X * X * m0).sum() * dA; Syy = (Y * Y * m0).sum() * dA; Szz = m2.sum() * dA
    Sxy = (X * Y * m0).sum() * dA; Sxz = (X * m1).sum() * dA; Syz = (Y * m1).sum() * dA
    S = np.array([[Sxx, Sxy, Sxz], [Sxy, Syy, Syz], [Sxz, Syz, Szz]]) - V * np.outer(com, com)
    I = np.trace(S) * np.eye(3) - S           # per unit density
    return V, com, np.linalg.eigvalsh(I)


if __name__ == "__main__":
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 1024
    V, com, I = union_props(C, R, n)
    rb = max(np.linalg.norm(c - com) + r for c, r in zip(C, R))
    print(f"grain4 as written: COM {com}, bounding radius {rb!r}, union volume {V!r} (sum of spheres {sum(4/3*math.pi*R**3)!r})")
    print(f"scaled to bounding radius 1: member centres at |c| = {0.26*math.sqrt(3)/rb!r}, member radius {0.55/rb!r}, "
          f"volume {V/rb**3!r}, principal moments / (rho Rb^5) {I/rb**5}")
