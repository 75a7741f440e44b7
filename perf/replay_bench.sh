#!/usr/bin/env bash
# The replay's speed and memory on the reference silo's D = 10 d stride-1 recording (made by
# perf/replay_stride.sh if missing): perf/replay_bench (collision pass, whole analysis,
# decoding; particle-frames per second on one core) and silo_replay's peak memory.
#   perf/replay_bench.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
build=${1:-build}
out=${2:-runs/replay}
[ -f "$out/D10/traj.bin" ] || perf/replay_stride.sh "$build" "$out" > /dev/null
"$build/perf/replay_bench" "$out/D10/traj.bin" 5
tmp=$(mktemp -d)
/usr/bin/time -f "# silo_replay: %e s wall, peak RSS %M kB" "$build/replay/silo_replay" \
  "$out/D10/traj.bin" --no-plots --out "$tmp" > /dev/null
rm -rf "$tmp"
