# The clump centre's acceleration along the slope of each incline_<θ>.mcap (a fit of v_x over 0.2-1.0 s),
# against g(sin θ − μ cos θ) (μ 0.5; 0 below the friction angle). Needs numpy, mcap, mcap-protobuf-support.
import sys, math, numpy as np
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
STATE = np.dtype([(n, "<f8") for n in "x y z vx vy vz wx wy wz radius qw qx qy qz".split()] + [(n, "<u4") for n in "id material shape body".split()])
for f in sys.argv[1:]:
    th = float(f.split("_")[-1].replace(".mcap", ""))
    T, V, X, W, Z, TILT, NP = [], [], [], [], [], [], []
    for _, ch, m, pc in make_reader(open(f, "rb"), decoder_factories=[DecoderFactory()]).iter_decoded_messages(topics=["/particles/state"]):
        names = [fl.name for fl in pc.fields]
        assert names == "x y z vx vy vz wx wy wz radius qw qx qy qz id material shape body".split(), names
        assert pc.point_stride == 128
        p = np.frombuffer(pc.data, dtype=STATE)
        NP.append(len(p))
        if len(p) != 2: continue
        T.append(m.log_time/1e9); V.append(p["vx"].mean()); X.append(p["x"].mean()); Z.append(p["z"].mean())
        W.append(np.sqrt(p["wx"]**2+p["wy"]**2+p["wz"]**2).max())
        a = p[1]; b = p[0]; TILT.append(math.degrees(math.atan2(a["z"]-b["z"], a["x"]-b["x"])))
    T = np.array(T); V = np.array(V); X = np.array(X)
    w = (T >= 0.2-1e-9) & (T <= 1.0+1e-9)
    acc = np.polyfit(T[w], V[w], 1)[0]
    t = math.radians(th); aex = max(0.0, 9.81*(math.sin(t)-0.5*math.cos(t)))
    print(f"SYPKA theta={th} frames={len(T)} nparts={set(NP)} acc_fit={acc:.6g} acc_exact={aex:.6g} rel={(acc/aex-1) if aex>0 else float('nan'):.3g} "
          f"vmax_win={np.abs(V[w]).max():.4g} vx_end={V[-1]:.6g} x_disp_end={X[-1]-X[0]:.6g} x_disp_win={X[w][-1]-X[w][0]:.4g} "
          f"z_end={Z[-1]:.8g} overlap_end={0.01-Z[-1]:.4g} tilt_max={np.abs(TILT).max():.3g} wmax_win={np.array(W)[w].max():.3g} t0={T[0]} t_end={T[-1]}")
