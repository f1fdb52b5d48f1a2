#!/usr/bin/env python3
"""A projection, not a measurement: the step time and parallel efficiency of Sypka over MPI
with 10^6 particles per rank at 8, 64 and 1,024 ranks on a 100 Gb/s network, from the
inputs below (each measured on this project's 2-core machine, or stated as an assumption).

Usage: python3 tools/cluster_projection.py [--bytes-per-m2 B] [--rate R] [--threads T]
Prints one table row per rank count, for the re-sort as built (gathered on rank 0) and
for a distributed re-sort (not built), with every input it used; with --snapshot-interval
both also send every row to rank 0 at each frame and statistics sample (`sypka run`).
"""
import argparse
import math

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
# Measured (benches/results/2026-12-22-cluster.*): per step, bytes sent over one cut of the
# settled 10k bed (ghost state up and cross-entry reactions down, both ranks together),
# over the cut's area.
p.add_argument("--bytes-per-m2", type=float, required=True, help="bytes per step per m^2 of cut, both directions")
# Measured: one thread's particle-steps per second on a large bed (README: 1M tiled bed).
p.add_argument("--rate", type=float, default=6.05e6, help="particle-steps/s of one thread")
p.add_argument("--threads", type=int, default=16, help="threads per rank (a rank per 16-core socket)")
p.add_argument("--thread-efficiency", type=float, default=0.9, help="assumed: 2 threads measured 0.91-0.95 per thread")
p.add_argument("--density", type=float, default=2.2e6, help="particles per m^3 of the settled bed (10k in 0.2 x 0.2 x 0.113 m)")
p.add_argument("--bytes-per-row", type=float, default=400.0, help="a row as gathered: 172 B measured without histories, ~400 with them")
p.add_argument("--sort-interval", type=int, default=1000)
# `sypka run` also sends every rank's rows to rank 0 at each frame and statistics sample
# (World::with_rows_on_rank0: one way, no histories, the cut kept).
p.add_argument("--snapshot-interval", type=float, default=0.0, help="steps between frames/statistics samples (0: none, as the bench)")
p.add_argument("--snapshot-bytes-per-row", type=float, default=172.0, help="a row as sent for a snapshot (measured: 172 B)")
p.add_argument("--rebuild-interval", type=int, default=50, help="assumed steps between list rebuilds (the 10k bed: about 100)")
a = p.parse_args()

N_PER_RANK = 1e6
BANDWIDTH = 12.5e9  # 100 Gb/s per node, one rank per node (or per socket sharing it: halve)
LATENCY = 2e-6  # assumed MPI point-to-point latency on InfiniBand-class hardware, s
EDGES = 1.2  # assumed: edge and corner neighbours add a fifth to the six faces' traffic

compute = N_PER_RANK / (a.rate * a.threads * a.thread_efficiency)
side = (N_PER_RANK / a.density) ** (1.0 / 3.0)
print(f"inputs: {a.bytes_per_m2:.3g} B/m^2 per cut per step, {a.rate:.3g} particle-steps/s/thread, "
      f"{a.threads} threads x {a.thread_efficiency}, block side {side:.2f} m, {BANDWIDTH / 1e9} GB/s, "
      f"{LATENCY * 1e6} us latency, {a.bytes_per_row} B per gathered row")
print(f"compute per step: {compute * 1e3:.2f} ms")
print("| ranks | particles | compute ms | halo MB sent per rank | halo ms | rebuild all-to-all ms/step | reduction ms | re-sort and snapshots on rank 0 ms/step | step ms (as built) | efficiency (as built) | step ms (distributed re-sort) | efficiency |")
print("|---|---|---|---|---|---|---|---|---|---|---|---|")
for ranks in (8, 64, 1024):
    total = ranks * N_PER_RANK
    # Blocks of a cubic split k x k x k: a block has 6 (1 - 1/k) faces inside on average;
    # each rank sends its half of each face's traffic (ghosts up or reactions down).
    k = ranks ** (1.0 / 3.0)
    faces = 6.0 * (1.0 - 1.0 / k)
    halo_bytes = 0.5 * faces * side * side * a.bytes_per_m2 * EDGES
    neighbours = min(26, ranks - 1)
    # Two exchanges a step (up, down), each a message per neighbour.
    halo = 2 * neighbours * LATENCY + halo_bytes / BANDWIDTH
    # At each list rebuild the ranks all-gather their boxes and swap run boxes with an
    # all-to-all (P messages one after another at worst, twice), spread over the steps.
    counts = 2 * ranks * LATENCY / a.rebuild_interval
    reduction = 2 * math.log2(ranks) * LATENCY
    # As built: every sort_interval steps all rows go to rank 0 and back (2 x the bytes at
    # its link's bandwidth) and rank 0 sorts them alone (bisection: ~ n log2 n x 5 ns).
    gathered = total * a.bytes_per_row
    resort = (2 * gathered / BANDWIDTH + total * math.log2(total) * 5e-9) / a.sort_interval
    # Snapshots: every row to rank 0, one way, at its link's bandwidth; they stay with
    # a distributed re-sort (one MCAP is written by one rank).
    snapshot = total * a.snapshot_bytes_per_row / BANDWIDTH / a.snapshot_interval if a.snapshot_interval > 0 else 0.0
    resort += snapshot
    fits = gathered < 256e9  # assumed: 256 GB on rank 0's node
    step_built = compute + halo + counts + reduction + resort
    step_dist = compute + halo + counts + reduction + snapshot
    built = f"{step_built * 1e3:.1f}" if fits else f"(rank 0 would hold {gathered / 1e9:.0f} GB)"
    eff_built = f"{compute / step_built:.2f}" if fits else "-"
    print(f"| {ranks} | {total:.3g} | {compute * 1e3:.1f} | {halo_bytes / 1e6:.1f} | {halo * 1e3:.2f} | {counts * 1e3:.2f} | {reduction * 1e3:.3f} | "
          f"{resort * 1e3:.2f} | {built} | {eff_built} | {step_dist * 1e3:.1f} | {compute / step_dist:.2f} |")
