#!/usr/bin/env bash
# Runs the fuzz targets for RUNS executions each (default 1,000,000), outside CI:
#   bash fuzz/run.sh [RUNS]
# Needs cargo-fuzz (cargo install cargo-fuzz); on the stable toolchain RUSTC_BOOTSTRAP=1
# lets it use the sanitizer flags. Seeds: the shipped scenarios, the example files, meshes.
set -euo pipefail
cd "$(dirname "$0")"
RUNS=${1:-1000000}
mkdir -p corpus/scenario corpus/stl corpus/obj
cp ../scenarios/*.ron ../tests/scenarios/good/*.ron ../tests/scenarios/bad/*.ron corpus/scenario/
cp ../assets/*.stl corpus/stl/
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\nf -1 -2 -3\nf 1/1/1 2/2/2 3/3/3 4\n' > corpus/obj/seed.obj
printf 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid\n' > corpus/stl/ascii.stl
for t in stl obj scenario; do
  echo "== fuzz target $t: $RUNS runs"
  RUSTC_BOOTSTRAP=1 cargo fuzz run "$t" "corpus/$t" -- -runs="$RUNS" -max_len=65536 2>&1 | grep -E "Done [0-9]+ runs|ERROR|panicked|SUMMARY|crash-" || true
done
