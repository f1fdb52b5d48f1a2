#!/usr/bin/env bash
# The main job on one process (1 and 2 threads) and on mpirun -np 2 (1 thread a rank),
# interleaved rounds, in one sitting: wall seconds of the step loop and the MCAP digest.
# Usage: R=2 DURATION=2.2 bash tools/cluster_run_sitting.sh > benches/results/DATE-cluster-run.jsonl
# Needs a build with --features mpi (target/release/sypka) and the venv of tools/setup_python.sh.
set -euo pipefail
cd "$(dirname "$0")/.."
R=${R:-2}; DURATION=${DURATION:-2.2}; B=target/release/sypka
PY="$(bash tools/setup_python.sh | tail -n 1)"
export OMPI_MCA_btl_vader_single_copy_mechanism=none OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
out=$(mktemp -d)
for round in $(seq 1 "$R"); do
  for mode in 1proc-1thread 1proc-2threads mpirun2-1thread; do
    case $mode in
      1proc-1thread) cmd=("$B" run scenarios/transfer_chute.ron --threads 1) ;;
      1proc-2threads) cmd=("$B" run scenarios/transfer_chute.ron --threads 2) ;;
      mpirun2-1thread) cmd=(mpirun --oversubscribe -np 2 "$B" run scenarios/transfer_chute.ron --threads 1) ;;
    esac
    line=$("${cmd[@]}" --set duration="$DURATION" -o "$out/$mode.mcap" 2>&1 | grep '^done:')
    wall=$(sed -E 's/.* ([0-9.]+) s wall.*/\1/' <<<"$line")
    digest=$("$PY" tools/mcap_digest.py "$out/$mode.mcap" | sha256sum | cut -c1-16)
    load=$(cut -d' ' -f1 /proc/loadavg)
    printf '{"scenario":"transfer_chute","duration":%s,"mode":"%s","round":%s,"loop_wall_s":%s,"mcap_digest":"%s","loadavg_1min":%s,"line":"%s"}\n' \
      "$DURATION" "$mode" "$round" "$wall" "$digest" "$load" "$line"
  done
done
rm -rf "$out"
