#!/usr/bin/env python3
"""Grains per bounding radius in a heap: a Yade dump of heap.py (member spheres, 4 per grain, in
order) or a Sypka MCAP (last /particles/state, grouped by body).  python3 heap_sizes.py FILE..."""
import sys, collections, numpy as np
RB_T = 1.0003332099679083; V = 2.271142555331999; RHO = 2650.0
for path in sys.argv[1:]:
    if path.endswith(".mcap"):
        from mcap.reader import make_reader
        from mcap_protobuf.decoder import DecoderFactory
        STATE = np.dtype([(n, "<f8") for n in "x y z vx vy vz wx wy wz radius qw qx qy qz".split()] + [(n, "<u4") for n in "id material shape body".split()])
        for _, _, m, pc in make_reader(open(path, "rb"), decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/particles/state"]):
            p = np.frombuffer(pc.data, dtype=STATE)
        r = {}
        for b, rad in zip(p["body"], p["radius"]): r[int(b)] = rad
        member_r = np.array(list(r.values()))
        zmin = None
    else:
        rows = [l.split() for l in open(path).read().split("ITEM: ATOMS")[-1].split("\n")[1:] if l.strip()]
        member_r = np.array([float(x[1]) for x in rows])[::4]
    rb = np.round(member_r / 0.55 * RB_T * 1e4) / 1e4
    c = collections.Counter(rb.tolist())
    mass = sum(RHO * V * k ** 3 * n for k, n in c.items())
    print(f"{path}: {len(rb)} grains; by bounding radius {dict(sorted(c.items()))}; mass by Rb^3 {mass:.4f} kg; "
          f"mass fractions {[round(RHO*V*k**3*n/mass, 3) for k, n in sorted(c.items())]}")
