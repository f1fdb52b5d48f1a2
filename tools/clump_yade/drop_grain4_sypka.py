#!/usr/bin/env python3
"""Sypka's side of drop_grain4.py: writes drop.ron (one grain4, Rb 8 mm, vertex-down at 1 m/s onto a
steel plane, no gravity). Run: python3 drop_grain4_sypka.py && sypka run drop.ron -q, then read the last
/particles/state frame (README's snippet): vz of the members is the rebound speed (e = vz / 1 m/s)."""
import math
u = [1 / math.sqrt(3)] * 3; v = [0.0, 0.0, -1.0]                       # member 0's direction -> straight down
ax = [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]
q = [1 + sum(a * b for a, b in zip(u, v))] + ax; n = math.sqrt(sum(x * x for x in q)); q = [x / n for x in q]
h = (0.26 * math.sqrt(3) + 0.55) / 1.0003332099679083 * 0.008 + 1e-4
open("drop.ron", "w").write(f"""Scenario(
    version: 1, name: "drop_grain4", gravity: (0.0, 0.0, 0.0), duration: 0.01, time_step: Auto(fraction: 0.18),
    materials: {{
        "gravel": (density: 2650.0, youngs_modulus: 1.0e7, poisson_ratio: 0.25),
        "steel": (density: 7800.0, youngs_modulus: 2.0e11, poisson_ratio: 0.3),
    }},
    templates: {{
        "grain4": (spheres: [((0.26, 0.26, 0.26), 0.55), ((-0.26, -0.26, 0.26), 0.55),
                             ((-0.26, 0.26, -0.26), 0.55), ((0.26, -0.26, -0.26), 0.55)]),
    }},
    interactions: [
        (materials: ("gravel", "gravel"), restitution: 0.3, friction: 0.6),
        (materials: ("gravel", "steel"), restitution: 0.3, friction: 0.6),
    ],
    surfaces: [(name: "floor", material: "steel", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0)))],
    particles: [(material: "gravel", shape: "grain4", radius: 0.008, position: (0.0, 0.0, {h!r}), velocity: (0.0, 0.0, -1.0),
                 orientation: ({q[0]!r}, {q[1]!r}, {q[2]!r}, {q[3]!r}))],
    output: (file: "drop.mcap", frame_rate: 100.0),
)
""")
