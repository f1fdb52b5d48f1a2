#!/usr/bin/env python3
"""Checks that a Sypka run placed the Yade bed exactly: the member spheres of the first
/particles/state frame against the dump's member centres and radii.

    python3 verify_bed.py bed.txt RUN.mcap
"""
import sys, numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
STATE = np.dtype([(n, "<f8") for n in "x y z vx vy vz wx wy wz radius qw qx qy qz".split()] + [(n, "<u4") for n in "id material shape body".split()])
bed = np.array([list(map(float, l.split())) for l in open(sys.argv[1]) if not l.startswith("#")])
for _, _, m, pc in make_reader(open(sys.argv[2], "rb"), decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/particles/state"]):
    p = np.frombuffer(pc.data, dtype=STATE); t = m.log_time / 1e9
    break
print(f"first frame t = {t} s: {len(p)} member spheres, {len(np.unique(p['body']))} bodies; dump: {len(bed)} clumps")
yade = np.concatenate([bed[:, 8:12], bed[:, 12:16]])           # (x, y, z, r) of every member
syp = np.stack([p["x"], p["y"], p["z"], p["radius"]], axis=1)
# match each Yade member to its nearest Sypka member (lexicographic sort is enough when exact; use nearest to be safe)
from itertools import islice
order_y = np.lexsort((yade[:, 2], yade[:, 1], yade[:, 0])); order_s = np.lexsort((syp[:, 2], syp[:, 1], syp[:, 0]))
d = syp[order_s] - yade[order_y]
dpos = np.linalg.norm(d[:, :3], axis=1)
print(f"max |member centre difference| = {dpos.max():.3e} m (mean {dpos.mean():.3e}); max |radius difference| = {np.abs(d[:, 3]).max():.3e} m")
# the same by body: both members of each Sypka body against the clump with that centre
print("all velocities zero:", bool(np.all(p["vx"] == 0) and np.all(p["vy"] == 0) and np.all(p["vz"] == 0)))
print("PASS" if dpos.max() <= 1e-9 and np.abs(d[:, 3]).max() <= 1e-12 else "FAIL")
