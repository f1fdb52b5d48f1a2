#!/usr/bin/env bash
# A throughput sitting in interleaved rounds, for a shared and noisy machine: for each bed,
# R rounds of one LIGGGHTS run of the anchor (../shared/anchors/run_throughput.sh, REPS=1),
# then `sypka bench` on one thread, then on two; each round's ratios are taken within the
# round (Sypka one thread / LIGGGHTS per CPU-second, two threads per wall second / one
# thread), so a host that speeds up or slows down between rounds moves both sides alike.
# Prints every run and, per bed, the ratios and their median.
#
# Usage: bash tools/throughput_sitting.sh [ANCHOR_WORKDIR]   (from the repository root)
# Environment: R10 (rounds on the 10k bed, default 6), R50 (50k, default 4; 0 skips it),
#              SYPKA (binary; default: target/release/sypka, built from this tree first),
#              SYPKA_SHARED (the shared/ folder, default ../shared).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SHARED="${SYPKA_SHARED:-$ROOT/../shared}"
WORK="${1:-$HOME/.cache/sypka-anchors/throughput}"
if [ -z "${SYPKA:-}" ]; then
  cargo build --release
  SYPKA=target/release/sypka
fi
LOG="$(mktemp)"
ERR="$(mktemp)"
steal() { awk '/^cpu /{print $9}' /proc/stat; }
echo "start $(date -u +%T) UTC; $(uptime | sed 's/.*load/load/'); steal ticks $(steal)"
for bed in "10000 ${R10:-6} 2000" "50000 ${R50:-4} 1000"; do
  read -r n rounds steps <<< "$bed"
  for _ in $(seq 1 "$rounds"); do
    REPS=1 bash "$SHARED/anchors/run_throughput.sh" "$WORK" "$n" 2>&1 | grep '^LIGGGHTS' | tee -a "$LOG"
    for t in 1 2; do
      # The bench's progress lines go to a file, shown only when it fails.
      if ! out=$("$SYPKA" bench --particles "$n" --steps "$steps" --threads "$t" 2>"$ERR"); then
        echo "sypka bench --particles $n --threads $t failed:" >&2
        cat "$ERR" >&2
        exit 1
      fi
      echo "SYPKA $(tail -1 <<< "$out")" | tee -a "$LOG"
    done
  done
done
echo "end $(date -u +%T) UTC; $(uptime | sed 's/.*load/load/'); steal ticks $(steal)"
python3 - "$LOG" <<'PY'
import json, re, statistics, sys
rounds = {}
round_ = None
for line in open(sys.argv[1]):
    m = re.match(r"LIGGGHTS N=(\d+) .*-> ([0-9.e+]+) particle-steps/s \(cpu\)", line)
    if m:
        # One round: LIGGGHTS per CPU-s, Sypka 1 thread per CPU-s, 2 threads per wall-s.
        round_ = [float(m.group(2)), None, None]
        rounds.setdefault(int(m.group(1)), []).append(round_)
    elif line.startswith("SYPKA ") and round_ is not None:
        d = json.loads(line[6:])
        rate = d["particle_steps_per_second"]
        if d["threads"] == 1:
            round_[1] = rate["cpu"]
        else:
            round_[2] = rate["wall"]
for n, rs in sorted(rounds.items()):
    rs = [r for r in rs if None not in r]
    if not rs:
        continue
    one = [r[1] / r[0] for r in rs]
    two = [r[2] / r[1] for r in rs]
    fmt = lambda xs: " ".join(f"{x:.2f}" for x in xs)
    print(f"{n} particles, {len(rs)} rounds: LIGGGHTS {fmt([r[0] / 1e6 for r in rs])} M, Sypka 1 thread {fmt([r[1] / 1e6 for r in rs])} M, 2 threads {fmt([r[2] / 1e6 for r in rs])} M")
    print(f"  1 thread / LIGGGHTS: {fmt(one)} (median {statistics.median(one):.2f}); 2 threads / 1 thread: {fmt(two)} (median {statistics.median(two):.2f})")
PY
rm -f "$LOG"
