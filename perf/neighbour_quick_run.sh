#!/usr/bin/env bash
# The whole quick reference run (fill, settle, warm-up, recordings) at several neighbour
# settings, in interleaved rounds: which skin and sort interval the quick run's default
# should be (docs/speed-vs-accuracy.md, "Defaults"). Prints one line per run: setting, round,
# wall seconds of each phase and of the run. Results do not depend on the settings (the
# study checks it bitwise); only the cost does.
#   perf/neighbour_quick_run.sh [BUILD_DIR] [ROUNDS]      (about 8 minutes on 2 cores)
set -euo pipefail
build=${1:-build}
rounds=${2:-2}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
settings=("1e-4 1000" "2e-4 1000" "4e-4 1000" "4e-4 10000")
echo "skin_m sort_every round fill settle warmup record_consecutive record_averages total"
for r in $(seq 1 "$rounds"); do
  for s in "${settings[@]}"; do
    set -- $s
    printf 'model = "planar"\n[silo]\noutlet_d = 6.0\n[neighbour]\nskin = %s\nsort_every = %s\n' "$1" "$2" > "$out/scene.toml"
    "$build/engine/silo_run" "$out/scene.toml" --quiet --out "$out/run" > /dev/null
    python3 - "$out/run/summary.json" "$1" "$2" "$r" <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
ph = [p["wall_seconds"] for p in s["phases"]]
print(sys.argv[2], sys.argv[3], sys.argv[4], " ".join(f"{w:.1f}" for w in ph), f"{s['wall_seconds']:.1f}")
PY
  done
done
