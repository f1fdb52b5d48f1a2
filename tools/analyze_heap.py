#!/usr/bin/env python3
"""Angle of repose of the heap in a run of scenarios/angle_of_repose.ron.

    python3 tools/analyze_heap.py RUN.mcap [--plate 0.12]

From the last /particles/state frame: the heap surface h(rho) is the highest particle top
(z + r) in radial bins of 5 mm; the angle is atan of the least-squares slope of h(rho)
between 25 % and 75 % of the heap's radius (the radius where h falls below one particle
diameter, at most the plate radius). Needs mcap + mcap-protobuf-support (tools/setup_python.sh).
"""
import argparse, math, struct
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

ap = argparse.ArgumentParser(); ap.add_argument("mcap"); ap.add_argument("--plate", type=float, default=0.12)
a = ap.parse_args()
last = None
with open(a.mcap, "rb") as f:
    for _, _, msg, dec in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/particles/state"]):
        last = (msg.log_time / 1e9, dec)
t, cloud = last
pts = [struct.unpack_from("<10dI", cloud.data, k * cloud.point_stride) for k in range(len(cloud.data) // cloud.point_stride)]
pts = [p for p in pts if p[2] > -0.01]
bin_w = 0.005
nb = int(a.plate / bin_w) + 1
top = [0.0] * nb
for p in pts:
    k = int(math.hypot(p[0], p[1]) / bin_w)
    if k < nb:
        top[k] = max(top[k], p[2] + p[9])
d = 2 * sum(p[9] for p in pts) / len(pts)
edge = next((k for k in range(nb) if top[k] < d), nb) * bin_w
sel = [((k + 0.5) * bin_w, top[k]) for k in range(nb) if 0.25 * edge <= (k + 0.5) * bin_w <= 0.75 * edge]
n = len(sel); xb = sum(x for x, _ in sel) / n; yb = sum(y for _, y in sel) / n
slope = sum((x - xb) * (y - yb) for x, y in sel) / sum((x - xb) ** 2 for x, _ in sel)
print(f"t = {t:.3f} s: {len(pts)} particles on the plate, heap height {max(top):.4f} m, heap radius {edge:.3f} m")
print(f"angle of repose: {math.degrees(math.atan(-slope)):.1f} deg (slope fit over {n} bins, {0.25*edge:.3f}-{0.75*edge:.3f} m)")
