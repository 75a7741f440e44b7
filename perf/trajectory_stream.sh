#!/usr/bin/env bash
# Streaming with bounded memory: writes a synthetic lossless trajectory of about 3 GB (5000
# particles per frame, every quantity random: it hardly compresses), then reads all of it with
# `silo_replay info` and reports the peak resident size. Appends to docs/trajectory-size.md.
#   bash perf/trajectory_stream.sh [build-dir]      (needs ~3 GB of disk in runs/)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
mkdir -p runs
f=runs/synthetic.bin
"$build/perf/trajectory_bench" --synthetic-gb 3 "$f"
size=$(stat -c %s "$f")
/usr/bin/time -f "%M %e" -o runs/stream.time "$build/replay/silo_replay" info "$f" > runs/stream.info
read -r rss_kb secs < runs/stream.time
{
  echo
  echo "Streaming (\`bash perf/trajectory_stream.sh\`): \`silo_replay info\` read a $((size / 1000000)) MB"
  echo "synthetic lossless trajectory ($(grep -m1 -o '[0-9]* frames' runs/stream.info) of 5000 particles) in ${secs} s"
  echo "with a peak resident size of $((rss_kb / 1024)) MB."
} >> docs/trajectory-size.md
rm -f "$f"
echo "peak RSS ${rss_kb} kB for ${size} bytes"
