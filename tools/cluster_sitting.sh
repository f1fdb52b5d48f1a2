#!/usr/bin/env bash
# A cluster (MPI) sitting in interleaved rounds, for a shared and noisy 2-core machine: on the
# 10k settled bed of the throughput anchor, 2000 timed steps, each round runs in turn
#   LIGGGHTS, one process        (the anchor itself: ../shared/anchors/run_throughput.sh, REPS=1)
#   LIGGGHTS, mpirun -np 2       (the anchor's method on tools/cluster_sitting/in.throughput_time,
#                                 which differs only in `processors * 1 1`; see that file)
#   sypka bench --threads 1
#   sypka bench --threads 2
#   mpirun -np 2 sypka bench --threads 1
# and takes its ratios within the round (per wall second: Sypka mpirun-2 / 1 thread, Sypka
# mpirun-2 / 2 threads, LIGGGHTS mpirun-2 / 1 process, Sypka mpirun-2 / LIGGGHTS mpirun-2), so
# a host that speeds up or slows down between rounds moves both sides alike; prints the medians.
# The Sypka runs must all end in the same state (the bench's state_digest): a warning if not.
#
# LIGGGHTS rates are the anchor's: wall = the log's Loop time; CPU = user CPU of the whole
# process tree (mpirun waits for its ranks, so theirs is counted) of an ntime=2000 run minus an
# ntime=0 run. Sypka's CPU is user + system summed over ranks. Both MPI codes' ranks spin while
# they wait for messages, so an MPI run's CPU seconds include that waiting.
#
# Output lines, for a log to parse later: `START ...`, `RUN {json}` (one run), `RATIO round=R
# name=X value=V`, `MEDIAN name=X value=V rounds=K values=...`, `WARN ...`, `END ...`.
# The RUN objects are also appended, one a line, to $OUT.
#
# Usage: bash tools/cluster_sitting.sh [ANCHOR_WORKDIR]   (from anywhere; runs in the repository root)
# Environment: R (rounds, default 5); SYPKA (binary built with MPI, default target/release/sypka;
#              not built here); OUT (JSON lines, default benches/results/<UTC date>-cluster.jsonl);
#              SYPKA_SHARED (the shared/ folder, default ../shared).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
SHARED="${SYPKA_SHARED:-$ROOT/../shared}"
WORK="${1:-$HOME/.cache/sypka-anchors/throughput}"
ROUNDS="${R:-5}"
N=10000 STEPS=2000 L=0.2 DT=4.3e-5          # the anchor's 10k bed: base 0.2 m, dt as in run_throughput.sh
OUT="${OUT:-benches/results/$(date -u +%F)-cluster.jsonl}"
SYPKA="${SYPKA:-target/release/sypka}"
[ -x "$SYPKA" ] || { echo "no executable $SYPKA: build it (with MPI) first, or set SYPKA" >&2; exit 1; }
# A copy, so a rebuild of target/ during the sitting cannot mix two binaries in one sitting.
BIN="$(mktemp /tmp/sypka-cluster-XXXXXX)"
cp "$SYPKA" "$BIN" && chmod 755 "$BIN"
LOG="$(mktemp)"
ERR="$(mktemp)"
trap 'rm -f "$BIN" "$LOG" "$ERR" "$ERR.args"' EXIT
mkdir -p "$(dirname "$OUT")"

# Open MPI in this container: large shared-memory messages fail (errno 14) unless the vader
# transport's single-copy mechanism is off; and root must be allowed explicitly.
export OMPI_MCA_btl_vader_single_copy_mechanism="${OMPI_MCA_btl_vader_single_copy_mechanism:-none}"
if [ "$(id -u)" = 0 ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
fi
# The same launcher for both codes (Open MPI binds rank 0 and 1 to cores 0 and 1 either way).
MPIRUN=(mpirun --oversubscribe -np 2)

bash "$SHARED/anchors/install.sh"
[ -f "$WORK/settled_N${N}.restart" ] || {
  echo "settling the ${N} bed once into $WORK (a few minutes)" >&2
  REPS=1 bash "$SHARED/anchors/run_throughput.sh" "$WORK" "$N" > /dev/null
}
[ -f "$WORK/settled_N${N}.restart" ] || { echo "no settled restart in $WORK" >&2; exit 1; }
MPI_IN="$ROOT/tools/cluster_sitting/in.throughput_time"

steal() { awk '/^cpu /{print $9}' /proc/stat; }
SITTING="$(date -u +%FT%TZ)"
echo "START $SITTING; rounds $ROUNDS; $(uptime | sed 's/.*load/load/'); steal ticks $(steal); sypka $SYPKA ($(sha256sum "$BIN" | cut -c1-12)); out $OUT"

# One run's record: prints `RUN {json}` and appends the object to $OUT and to this sitting's log.
# Args: code mode round wall_rate cpu_rate extra_json
record() {
  python3 - "$SITTING" "$@" <<'PY' | tee -a "$LOG"
import json, os, sys
sitting, code, mode, round_, wall, cpu, extra = sys.argv[1:8]
o = {"code": code, "mode": mode, "round": int(round_), "particle_steps_per_second_wall": float(wall),
     "particle_steps_per_second_cpu": float(cpu), "particles": 10000, "steps": 2000, "sitting": sitting,
     "loadavg_1min": float(open("/proc/loadavg").read().split()[0])}
o.update(json.loads(extra))
line = json.dumps(o, sort_keys=False)
with open(os.environ["OUT"], "a") as f:
    f.write(line + "\n")
print("RUN " + line)
PY
}
export OUT

# LIGGGHTS on 2 ranks, timed as the anchor times one: "real user" of the process tree.
TIMEFORMAT='%3R %3U'
cpu_of() { { time "$@" > /dev/null 2>"$ERR" ; } 2>&1 | tail -1; }
liggghts_mpi2() {
  # In the workdir, as the anchor runs: the restart is read from there and after_N.restart written there.
  local rnd=$1 base rt log="$WORK/cluster_time_N${N}_mpi2.log"
  base=$(cd "$WORK" && cpu_of timeout 300 "${MPIRUN[@]}" liggghts -in "$MPI_IN" -var restart "settled_N${N}.restart" \
           -var L $L -var dt $DT -var ntime 0 -log none -echo none) || {
    echo "LIGGGHTS mpirun -np 2 (ntime 0) failed:" >&2; cat "$ERR" >&2; exit 1; }
  rt=$(cd "$WORK" && cpu_of timeout 590 "${MPIRUN[@]}" liggghts -in "$MPI_IN" -var restart "settled_N${N}.restart" \
         -var L $L -var dt $DT -var ntime $STEPS -log "$log" -echo none) || {
    echo "LIGGGHTS mpirun -np 2 failed:" >&2; cat "$ERR" >&2; exit 1; }
  # It must really have run on 2 ranks, cut 2 by 1 by 1 (not everything on one rank).
  grep -q "^Loop time of .* on 2 procs for $STEPS steps" "$log" && grep -q "2 by 1 by 1 MPI processor grid" "$log" || {
    echo "LIGGGHTS mpirun -np 2 did not run on 2 procs (see $log):" >&2; cat "$ERR" >&2; exit 1; }
  python3 - "$rnd" "$base" "$rt" "$log" <<'PY' > "$ERR.args"
import json, re, sys
rnd, base, rt, log = sys.argv[1:5]
text = open(log).read()
loop = float(re.search(r"^Loop time of (\S+) on 2 procs", text, re.M).group(1))
nl = re.search(r"^Nlocal:\s+(\S+) ave (\S+) max (\S+) min", text, re.M)
cpu = float(rt.split()[1]) - float(base.split()[1])
ps = 10000 * 2000
extra = {"procs": 2, "grid": "2 by 1 by 1", "loop_wall_s": loop, "user_cpu_s": round(cpu, 3),
         "nlocal_max": float(nl.group(2)), "nlocal_min": float(nl.group(3))}
print(ps / loop, ps / cpu, json.dumps(extra))
PY
  read -r w c x < "$ERR.args"; rm -f "$ERR.args"
  record liggghts mpirun2-1thread "$rnd" "$w" "$c" "$x"
}
liggghts_1() {
  local rnd=$1 line
  line=$(REPS=1 bash "$SHARED/anchors/run_throughput.sh" "$WORK" "$N" 2>&1 | grep '^LIGGGHTS N=') || {
    echo "the LIGGGHTS anchor printed no result" >&2; exit 1; }
  python3 - "$line" <<'PY' > "$ERR.args"
import json, re, sys
line = sys.argv[1]
loop = float(re.search(r"loop_wall_s=(\S+)", line).group(1)); cpu = float(re.search(r"user_cpu_s=(\S+)", line).group(1))
ps = 10000 * 2000
print(ps / loop, ps / cpu, json.dumps({"procs": 1, "loop_wall_s": loop, "user_cpu_s": cpu, "line": line}))
PY
  read -r w c x < "$ERR.args"; rm -f "$ERR.args"
  record liggghts 1proc-1thread "$rnd" "$w" "$c" "$x"
}
# Sypka: args round mode threads [launcher...]; the bench prints one JSON line on stdout.
sypka_run() {
  local rnd=$1 mode=$2 t=$3 out; shift 3
  # The bench's progress lines go to a file, shown only when it fails.
  if ! out=$("$@" "$BIN" bench --particles $N --steps $STEPS --threads "$t" 2>"$ERR"); then
    echo "sypka bench ($mode) failed:" >&2; cat "$ERR" >&2; exit 1
  fi
  python3 - "$(tail -1 <<< "$out")" "$mode" <<'PY' > "$ERR.args"
import json, sys
d, mode = json.loads(sys.argv[1]), sys.argv[2]
want = 2 if mode.startswith("mpirun2") else 1
if d["ranks"] != want:
    sys.exit(f"sypka bench ({mode}) ran on {d['ranks']} ranks, not {want}: is it built with MPI?")
r = d["particle_steps_per_second"]
print(r["wall"], r["cpu"], json.dumps({"procs": d["ranks"], "threads": d["threads"], "state_digest": d["state_digest"], "bench": d}))
PY
  read -r w c x < "$ERR.args"; rm -f "$ERR.args"
  record sypka "$mode" "$rnd" "$w" "$c" "$x"
}

for rnd in $(seq 1 "$ROUNDS"); do
  liggghts_1 "$rnd"
  liggghts_mpi2 "$rnd"
  sypka_run "$rnd" 1proc-1thread 1
  sypka_run "$rnd" 1proc-2threads 2
  sypka_run "$rnd" mpirun2-1thread 1 "${MPIRUN[@]}"
done
echo "END $(date -u +%FT%TZ); $(uptime | sed 's/.*load/load/'); steal ticks $(steal)"

python3 - "$LOG" <<'PY'
import json, statistics, sys
rounds = {}
for line in open(sys.argv[1]):
    if line.startswith("RUN "):
        d = json.loads(line[4:])
        rounds.setdefault(d["round"], {})[(d["code"], d["mode"])] = d
S1, S2, SM = ("sypka", "1proc-1thread"), ("sypka", "1proc-2threads"), ("sypka", "mpirun2-1thread")
L1, LM = ("liggghts", "1proc-1thread"), ("liggghts", "mpirun2-1thread")
ratios = {  # all per wall second
    "sypka_mpirun2/sypka_1thread": (SM, S1),
    "sypka_mpirun2/sypka_2threads": (SM, S2),
    "liggghts_mpirun2/liggghts_1proc": (LM, L1),
    "sypka_mpirun2/liggghts_mpirun2": (SM, LM),
}
got = {k: [] for k in ratios}
for r, runs in sorted(rounds.items()):
    for name, (a, b) in ratios.items():
        if a in runs and b in runs:
            v = runs[a]["particle_steps_per_second_wall"] / runs[b]["particle_steps_per_second_wall"]
            got[name].append(v)
            print(f"RATIO round={r} name={name} value={v:.3f}")
for name, vs in got.items():
    if vs:
        print(f"MEDIAN name={name} value={statistics.median(vs):.3f} rounds={len(vs)} values={','.join(f'{v:.3f}' for v in vs)}")
for key in (L1, LM, S1, S2, SM):
    vs = [runs[key] for runs in rounds.values() if key in runs]
    if vs:
        w = statistics.median(v["particle_steps_per_second_wall"] for v in vs) / 1e6
        c = statistics.median(v["particle_steps_per_second_cpu"] for v in vs) / 1e6
        print(f"MEDIAN name={key[0]}_{key[1]}_rate wall={w:.3f}M cpu={c:.3f}M rounds={len(vs)}")
digests = {runs[k]["state_digest"] for runs in rounds.values() for k in (S1, S2, SM) if k in runs}
if len(digests) > 1:
    print(f"WARN sypka state_digest differs between runs: {sorted(digests)}")
else:
    print(f"DIGEST sypka state_digest equal in all runs: {digests.pop() if digests else 'none'}")
PY
