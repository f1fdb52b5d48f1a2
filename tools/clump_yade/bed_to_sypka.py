#!/usr/bin/env python3
"""Writes a Sypka scenario of the settled Yade dumbbell bed (tools/clump_yade/README.md).

    python3 bed_to_sypka.py bed.txt STEPS OUT.ron [--dt 4.3e-5] [--frame-rate R]

Every clump of the dump (settle_dump.py: cid, centre of mass, Yade quaternion, two member
spheres) becomes a placed particle of the template "dumbbell" (spheres at (-1,0,0) and
(1,0,0), radius 1: bounding radius 2, scaled to 2R = 8 mm), at the clump's centre of mass,
its orientation the quaternion turning the template's x axis onto the line from member 1 to
member 2 (the members are ordered so that this axis has x >= 0; the spin about the axis is
immaterial for two spheres on it), at rest. Material, contact law parameters, the five walls
(planes) and the fixed time step are Yade's; duration = STEPS * dt.
"""
import argparse, math

ap = argparse.ArgumentParser()
ap.add_argument("bed"); ap.add_argument("steps", type=int); ap.add_argument("out")
ap.add_argument("--dt", type=float, default=None, help="default: the dt in the dump's header")
ap.add_argument("--frame-rate", type=float, default=1e-3)
ap.add_argument("--L", type=float, default=0.2)
a = ap.parse_args()

rows, dt = [], a.dt
for line in open(a.bed):
    if line.startswith("#"):
        if dt is None and " dt=" in line:
            dt = float(line.split(" dt=")[1].split()[0])
        continue
    v = line.split()
    rows.append((int(v[0]),) + tuple(map(float, v[1:])))
assert dt, "no dt"


def quat_x_to(u):
    """Unit quaternion (w, x, y, z) rotating (1, 0, 0) onto the unit vector u (u_x >= 0)."""
    w, x, y, z = 1.0 + u[0], 0.0, -u[2], u[1]
    n = math.sqrt(w * w + x * x + y * y + z * z)
    return (w / n, x / n, y / n, z / n)


parts = []
for r in rows:
    cid, c, m1, m2 = r[0], r[1:4], r[8:12], r[12:16]
    if m2[0] - m1[0] < 0:
        m1, m2 = m2, m1
    d = [m2[k] - m1[k] for k in range(3)]
    n = math.sqrt(sum(x * x for x in d))
    u = [x / n for x in d]
    q = quat_x_to(u)
    R = m1[3]
    parts.append(f'        (material: "bed", shape: "dumbbell", radius: {2 * R!r}, position: ({c[0]!r}, {c[1]!r}, {c[2]!r}), '
                 f'orientation: ({q[0]!r}, {q[1]!r}, {q[2]!r}, {q[3]!r})),')
L = a.L
open(a.out, "w").write(f"""// The settled Yade bed of {len(rows)} dumbbells ({a.bed}), {a.steps} steps of {dt!r} s (tools/clump_yade/)
Scenario(
    version: 1,
    name: "samebed_dumbbells",
    gravity: (0.0, 0.0, -9.81),
    duration: {a.steps * dt!r},
    time_step: Fixed({dt!r}),
    materials: {{
        "bed": (density: 2500.0, youngs_modulus: 1.0e7, poisson_ratio: 0.3),
    }},
    templates: {{ "dumbbell": (spheres: [((-1.0, 0.0, 0.0), 1.0), ((1.0, 0.0, 0.0), 1.0)]) }},
    interactions: [
        (materials: ("bed", "bed"), restitution: 0.5, friction: 0.5),
    ],
    surfaces: [
        (name: "floor", material: "bed", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0))),
        (name: "x0", material: "bed", shape: Plane(point: (0.0, 0.0, 0.0), normal: (1.0, 0.0, 0.0))),
        (name: "x1", material: "bed", shape: Plane(point: ({L!r}, 0.0, 0.0), normal: (-1.0, 0.0, 0.0))),
        (name: "y0", material: "bed", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 1.0, 0.0))),
        (name: "y1", material: "bed", shape: Plane(point: (0.0, {L!r}, 0.0), normal: (0.0, -1.0, 0.0))),
    ],
    particles: [
{chr(10).join(parts)}
    ],
    output: (file: "samebed.mcap", frame_rate: {a.frame_rate!r}, stats_rate: {a.frame_rate!r}),
    expected_speed: 0.5,
)
""")
print(f"{a.out}: {len(rows)} clumps, dt {dt!r}, {a.steps} steps, duration {a.steps * dt!r}")
