#!/usr/bin/env python3
"""Discharge rate of scenarios/hopper_discharge.ron, measured as the LIGGGHTS anchor does
(../shared/anchors/analyze_hopper.py), from a run's MCAP.

    python3 tools/analyze_hopper.py RUN.mcap D [--open 1.0] [--density 2500]

- silo mass m(t) = mass in the silo when the plug opens - mass counted by /sensors/orifice;
- W = least-squares slope of m(t) between 85 % and 35 % of the initial mass (or to the end);
- bulk density rho_b = mass of particle centres in the slab z = 0.02..0.10 m (r < 0.1 m),
  over the slab volume, from the /particles/state frame just before the plug opens;
- Beverloo: W = C rho_b sqrt(g) (D - k d)^2.5 with C = 0.58, k = 1.4 / 1.5 / 2.0 / 2.9.
Needs the PyPI packages mcap and mcap-protobuf-support (bash tools/setup_python.sh).
"""
import argparse, math, struct
from mcap.reader import make_reader
from validate_mcap import decoder_factories

ap = argparse.ArgumentParser()
ap.add_argument("mcap"); ap.add_argument("D", type=float)
ap.add_argument("--open", type=float, default=1.0); ap.add_argument("--density", type=float, default=2500.0)
a = ap.parse_args()

series, frame, frame_t = [], None, -1.0
with open(a.mcap, "rb") as f:
    for schema, ch, msg, dec in make_reader(f, decoder_factories=decoder_factories()).iter_decoded_messages(
            topics=["/sensors/orifice", "/particles/state"]):
        t = msg.log_time / 1e9
        if ch.topic == "/sensors/orifice":
            series.append((t, dec["cumulative_mass"]))
        elif t <= a.open + 1e-9 and t > frame_t:
            frame, frame_t = dec, t

stride = frame.point_stride
pts = [struct.unpack_from("<10dI", frame.data, k * stride) for k in range(len(frame.data) // stride)]
mass = lambda r: a.density * 4.0 / 3.0 * math.pi * r ** 3
m0 = sum(mass(p[9]) for p in pts if p[2] > 0.0)
slab = sum(mass(p[9]) for p in pts if 0.02 <= p[2] <= 0.10 and math.hypot(p[0], p[1]) < 0.1)
rho_b = slab / (math.pi * 0.1 ** 2 * 0.08)
d = 2.0 * pts[0][9]
silo = [(t, m0 - c) for t, c in series if t >= a.open]
sel = [(t, m) for t, m in silo if 0.35 * m0 <= m <= 0.85 * m0]
if len(sel) < 3:
    sel = [(t, m) for t, m in silo if m <= 0.85 * m0]
n = len(sel); tb = sum(t for t, _ in sel) / n; mb = sum(m for _, m in sel) / n
W = -sum((t - tb) * (m - mb) for t, m in sel) / sum((t - tb) ** 2 for t, _ in sel)
bev = {k: 0.58 * rho_b * math.sqrt(9.81) * (a.D - k * d) ** 2.5 for k in (1.4, 1.5, 2.0, 2.9)}
kfit = (a.D - (W / (0.58 * rho_b * math.sqrt(9.81))) ** 0.4) / d
print(f"D = {a.D} m, d = {d} m: m0 = {m0:.3f} kg at t = {frame_t:.3f} s, rho_b = {rho_b:.0f} kg/m3 (phi = {rho_b / a.density:.3f})")
print(f"fit window {sel[0][0]:.2f}-{sel[-1][0]:.2f} s ({n} samples, {sel[0][1]:.2f} -> {sel[-1][1]:.2f} kg): W = {W:.3f} kg/s")
print("Beverloo (C = 0.58): " + "  ".join(f"k={k}: {v:.3f}" for k, v in bev.items()) + f"   k fitted: {kfit:.2f}")
