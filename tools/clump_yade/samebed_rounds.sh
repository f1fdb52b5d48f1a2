#!/usr/bin/env bash
# Interleaved timing rounds on the same settled bed: Yade (samebed_yade.py), then Sypka (samebed_<N>.ron
# minus samebed_<W>.ron), per round; one thread each, nice -n 5. Writes rounds.txt in the current folder.
# Usage: samebed_rounds.sh BED SYPKA_BINARY [ROUNDS=3] [NSTEPS=3000] [WARM=20]
set -euo pipefail
BED=$1; SYPKA=$2; ROUNDS=${3:-3}; N=${4:-3000}; W=${5:-20}
HERE="$(cd "$(dirname "$0")" && pwd)"
PY="$(bash "$HERE/../setup_python.sh" | tail -n 1)"
$PY "$HERE/bed_to_sypka.py" "$BED" $((N + W)) samebed_long.ron
$PY "$HERE/bed_to_sypka.py" "$BED" "$W" samebed_short.ron
last_contacts() { $PY - "$1" <<'PYEOF'
import json, sys
from mcap.reader import make_reader
s = [json.loads(m.data) for _, _, m in make_reader(open(sys.argv[1], "rb")).iter_messages(topics=["/stats"])]
print(s[-1]["contacts"], s[-1]["time"], s[-1]["kinetic_energy"] + s[-1].get("rotational_energy", 0.0))
PYEOF
}
cpu() { /usr/bin/time -f '%U %S %e' -o t.txt nice -n 5 "$SYPKA" run "$1" -o "$2" --threads 1 -q --force >/dev/null 2>&1; awk '{print $1 + $2, $3}' t.txt; }
for r in $(seq 1 "$ROUNDS"); do
  echo "== round $r $(date +%FT%T) uptime: $(uptime)" | tee -a rounds.txt
  BED=$BED NSTEPS=$N WARM=$W TAG=round$r nice -n 5 yade -n -x -j1 "$HERE/samebed_yade.py" 2>&1 | grep -E '^(RESULT|CHECK)' | tee -a rounds.txt
  echo "sypka start $(date +%FT%T) uptime: $(uptime)" | tee -a rounds.txt
  read -r cl wl < <(cpu samebed_long.ron long.mcap); read -r cs ws < <(cpu samebed_short.ron short.mcap)
  read -r con tend ke < <(last_contacts long.mcap); read -r con0 t0 ke0 < <(last_contacts short.mcap)
  echo "RESULT samebed_sypka round=$r date=$(date +%FT%T) steps=$N warm=$W cpu_long=$cl wall_long=$wl cpu_short=$cs wall_short=$ws clump_steps_per_cpu_s=$(awk -v c=$cl -v s=$cs -v n=$N 'BEGIN{printf "%.5g", 2000*n/(c-s)}') contacts_end=$con (t=$tend KE=$ke) contacts_after_warm=$con0 load=$(cut -d' ' -f1-3 /proc/loadavg)" | tee -a rounds.txt
done
echo "== end $(date +%FT%T) uptime: $(uptime)" | tee -a rounds.txt
