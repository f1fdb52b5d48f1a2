# Writes incline_<θ>.ron for each θ (degrees) given: the dumbbell of ../shared/anchors/yade/clump_incline.py
# on a floor with gravity tilted by θ (tools/clump_incline/README.md).
import math, sys
for th in sys.argv[1:]:
    t = math.radians(float(th))
    gx, gz = 9.81*math.sin(t), -9.81*math.cos(t)
    open(f"incline_{th}.ron", "w").write(f"""// Dumbbell (two touching spheres r = 0.01 m) on an incline, theta = {th} deg (gravity tilted), cf. Yade clump_incline.py
Scenario(
    version: 1,
    name: "incline_{th}",
    gravity: ({gx!r}, 0.0, {gz!r}),
    duration: 1.0,
    time_step: Auto(fraction: 0.2),
    materials: {{
        "ore": (density: 2500.0, youngs_modulus: 1.0e8, poisson_ratio: 0.25),
        "steel": (density: 7850.0, youngs_modulus: 2.0e11, poisson_ratio: 0.3),
    }},
    templates: {{ "dumbbell": (spheres: [((-0.01, 0.0, 0.0), 0.01), ((0.01, 0.0, 0.0), 0.01)]) }},
    interactions: [
        (materials: ("ore", "steel"), restitution: 0.3, friction: 0.5),
        (materials: ("ore", "ore"), restitution: 0.3, friction: 0.5),
    ],
    surfaces: [
        (name: "floor", material: "steel", shape: Plane(point: (0.0, 0.0, 0.0), normal: (0.0, 0.0, 1.0))),
    ],
    particles: [
        (material: "ore", shape: "dumbbell", radius: 0.02, position: (0.0, 0.0, 0.0101), orientation: (1.0, 0.0, 0.0, 0.0)),
    ],
    output: (file: "incline_{th}.mcap", frame_rate: 200.0),
)
""")
