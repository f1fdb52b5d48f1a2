#!/usr/bin/env python3
"""Independent check of `sypka export RUN.mcap --vtk VTK_DIR --csv CSV_DIR`.

Usage:
    python3 tools/check_export.py RUN.mcap VTK_DIR CSV_DIR

Reads the run with the PyPI MCAP readers (mcap, mcap-protobuf-support) and the export with
VTK's own XML readers (PyPI vtk: the library ParaView is built on), and checks that
  * VTK_DIR/run.pvd lists, at each exported frame's time, its particles .vtp (part 0) and
    every surface_<name>.vtp (parts 1…), and nothing else;
  * each particles .vtp has the frame's particles: positions, velocity and angular_velocity
    vectors, radius, orientation, id, material, shape and body equal to /particles/state's (bit for bit: float64 both);
  * each surface_<name>.vtp has the last /surfaces/<name>/liner map's triangles (corners)
    and its pressure, wear and shear-work fields as cell data, equal to the JSON's;
  * each CSV_DIR/particles_<k>.csv has units in its header and the frame's values.
Exit status 0 when every check passes, 1 otherwise (FAIL lines say what differs).
"""
import csv
import json
import os
import re
import struct
import sys
import xml.etree.ElementTree as ET

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory
import vtk
from vtk.util.numpy_support import vtk_to_numpy

FAILS = []


def fail(msg):
    FAILS.append(msg)
    print("FAIL:", msg)


def frames_and_liners(path):
    """(time s, {field: list}) per /particles/state message; the last JSON liner map per surface."""
    frames, liners = [], {}
    with open(path, "rb") as f:
        proto = DecoderFactory()
        for schema, channel, message in make_reader(f).iter_messages():
            if channel.topic == "/particles/state":
                decoded = proto.decoder_for(channel.message_encoding, schema)(message.data)
                codes = {8: ("d", 8), 5: ("I", 4)}  # foxglove NumericType FLOAT64, UINT32
                fields = {}
                data = bytes(decoded.data)
                n = len(data) // decoded.point_stride if decoded.point_stride else 0
                for fd in decoded.fields:
                    code, size = codes[fd.type]
                    fields[fd.name] = [struct.unpack_from("<" + code, data, k * decoded.point_stride + fd.offset)[0] for k in range(n)]
                frames.append((message.log_time * 1e-9, fields))
            m = re.fullmatch(r"/surfaces/(.+)/liner", channel.topic)
            if m:
                liners[m.group(1)] = json.loads(message.data)
    return frames, liners


def read_vtp(path):
    r = vtk.vtkXMLPolyDataReader()
    r.SetFileName(path)
    r.Update()
    if r.GetErrorCode() != 0:
        fail(f"{path}: VTK cannot read it (error {r.GetErrorCode()})")
    return r.GetOutput()


def same(name, got, want):
    got, want = list(got), list(want)
    if len(got) != len(want) or any(a != b for a, b in zip(got, want)):
        diffs = [k for k, (a, b) in enumerate(zip(got, want)) if a != b][:3]
        fail(f"{name}: {len(got)} values, the MCAP {len(want)}; first differences at {diffs}")
        return False
    return True


def main(mcap_path, vtk_dir, csv_dir):
    frames, liners = frames_and_liners(mcap_path)
    pvd = ET.parse(os.path.join(vtk_dir, "run.pvd")).getroot()
    every = pvd.findall("./Collection/DataSet")
    datasets = [d for d in every if d.get("part") == "0"]
    if not datasets:
        fail("run.pvd lists no particle dataset")
    surface_files = sorted(f for f in os.listdir(vtk_dir) if f.startswith("surface_") and f.endswith(".vtp"))
    for ds in datasets:
        at = sorted(d.get("file") for d in every if d.get("timestep") == ds.get("timestep") and d.get("part") != "0")
        if at != surface_files:
            fail(f"run.pvd at {ds.get('timestep')} s lists surfaces {at}, the folder holds {surface_files}")
    checked_points = 0
    for ds in datasets:
        name = ds.get("file")
        k = int(re.fullmatch(r"particles_(\d+)\.vtp", name).group(1))
        t, fields = frames[k]
        if abs(float(ds.get("timestep")) - t) > 1e-9 * max(1.0, t):
            fail(f"{name}: timestep {ds.get('timestep')}, the MCAP frame {k} is at {t} s")
        pd = read_vtp(os.path.join(vtk_dir, name))
        n = len(fields["x"])
        if pd.GetNumberOfPoints() != n or pd.GetNumberOfVerts() != n:
            fail(f"{name}: {pd.GetNumberOfPoints()} points, {pd.GetNumberOfVerts()} vertices; the MCAP frame has {n} particles")
            continue
        if n == 0:
            continue
        pts = vtk_to_numpy(pd.GetPoints().GetData())
        for axis, c in enumerate("xyz"):
            same(f"{name} points.{c}", pts[:, axis], fields[c])
        data = pd.GetPointData()
        for vec, comps in (("velocity", ("vx", "vy", "vz")), ("angular_velocity", ("wx", "wy", "wz"))):
            arr = data.GetArray(vec)
            if arr is None or arr.GetNumberOfComponents() != 3:
                fail(f"{name}: no 3-component point array '{vec}'")
                continue
            a = vtk_to_numpy(arr)
            for axis, c in enumerate(comps):
                same(f"{name} {vec}.{c}", a[:, axis], fields[c])
        for scalar in ("radius", "qw", "qx", "qy", "qz", "id", "material", "shape", "body"):
            arr = data.GetArray(scalar)
            if arr is None:
                fail(f"{name}: no point array '{scalar}'")
                continue
            same(f"{name} {scalar}", vtk_to_numpy(arr), fields[scalar])
        checked_points += n
    print(f"check_export: {len(datasets)} particle frames, {checked_points} particle records equal to /particles/state")

    cell_fields = {
        "pressure_Pa": "pressure",
        "wear_depth_mm": "wear_depth_mm",
        "wear_rate_mm_per_Mt": "wear_rate_mm_per_mt",
        "shear_work_density_J_per_m2": "shear_work_density",
        "impact_energy_density_J_per_m2": "impact_energy_density",
        "area_m2": "area",
    }
    for surface, liner in sorted(liners.items()):
        path = os.path.join(vtk_dir, f"surface_{surface}.vtp")
        if not os.path.exists(path):
            fail(f"no {path} for /surfaces/{surface}/liner")
            continue
        pd = read_vtp(path)
        tris = liner["triangles"]
        if pd.GetNumberOfPolys() != len(tris):
            fail(f"{path}: {pd.GetNumberOfPolys()} triangles, the liner map {len(tris)}")
            continue
        pts = vtk_to_numpy(pd.GetPoints().GetData())
        same(f"{path} corners", pts.reshape(-1), [x for t in tris for c in "abc" for x in t[c]])
        for cell, key in cell_fields.items():
            arr = pd.GetCellData().GetArray(cell)
            if arr is None:
                fail(f"{path}: no cell array '{cell}'")
                continue
            same(f"{path} {cell}", vtk_to_numpy(arr), [t[key] for t in tris])
        peak = max((t["pressure"] for t in tris), default=0.0)
        print(f"check_export: surface {surface}: {len(tris)} triangles equal to the liner map (peak pressure {peak:.1f} Pa)")

    units = {"x": "[m]", "y": "[m]", "z": "[m]", "vx": "[m/s]", "vy": "[m/s]", "vz": "[m/s]",
             "wx": "[rad/s]", "wy": "[rad/s]", "wz": "[rad/s]", "radius": "[m]"}
    csvs = sorted(f for f in os.listdir(csv_dir) if f.endswith(".csv"))
    if not csvs:
        fail(f"{csv_dir} holds no CSV")
    for name in csvs:
        k = int(re.fullmatch(r"particles_(\d+)\.csv", name).group(1))
        _, fields = frames[k]
        with open(os.path.join(csv_dir, name)) as f:
            rows = list(csv.reader(f))
        header = rows[0]
        for h in header:
            base = h.split(" ")[0]
            if base in units and h != f"{base} {units[base]}":
                fail(f"{name}: header '{h}', expected '{base} {units[base]}'")
        for col, h in enumerate(header):
            same(f"{name} {h}", [float(r[col]) for r in rows[1:]], fields[h.split(" ")[0]])
    print(f"check_export: {len(csvs)} particle CSVs with units in the header, values equal to /particles/state")
    return 1 if FAILS else 0


if __name__ == "__main__":
    if len(sys.argv) != 4:
        print(__doc__)
        sys.exit(2)
    sys.exit(main(*sys.argv[1:]))
