#!/usr/bin/env bash
# Trajectory size, speed and contact agreement on the reference silo at D = 10 d (N = 5000,
# mu = 0.5): a lossless stride-1 consecutive recording of 2000 frames after a 50000-step
# warm-up, re-encoded at several precisions by perf/trajectory_bench. Writes
# docs/trajectory-size.md. About 5 minutes on one core.
#   bash perf/trajectory_size.sh [build-dir]
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:-build}
out=runs/trajectory_size
mkdir -p "$out"
cat > "$out/scene.toml" <<TOML
model = "planar"  # the committed results are the planar model's
[silo]
width_d = 50.0
height_d = 100.0
outlet_d = 10.0
particles = 5000
[protocol]
warmup_steps = 50000
[record]
consecutive_frames = 2000
stride_steps = 1
average_frames = 0
[output]
dir = "$out"
precision = "lossless"
TOML
"$build/engine/silo_run" "$out/scene.toml" --quiet > "$out/run.log"
# The observation window: D x D above the outlet, W = 50 d, D = 10 d, d = 1 mm.
{
  echo "# Trajectory size and precision"
  echo
  echo "Measured with \`bash perf/trajectory_size.sh\` ($(date -u +%Y-%m-%d), $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs))"
  echo "on the reference silo at D = 10 d (N = 5000, W = 50 d, mu = 0.5), the consecutive"
  echo "recording (stride 1, the region of interest: the window plus 2 d margins), 2000 frames."
  echo
  "$build/perf/trajectory_bench" "$out/traj.bin" 0.010 0.020 0.030
  echo
  echo "Writing cost during the run (from its summary.json, default precision):"
} > docs/trajectory-size.md
sed -i 's/precision = "lossless"/precision = "quantized"/' "$out/scene.toml"
"$build/engine/silo_run" "$out/scene.toml" --quiet > "$out/run2.log"
python3 - "$out/summary.json" >> docs/trajectory-size.md <<'PY'
import json, sys
s = json.load(open(sys.argv[1]))
w = s["recording_write_seconds"]
ph = {p["name"]: p for p in s["phases"]}
print(f"the consecutive recording phase took {ph['record_consecutive']['wall_seconds']:.2f} s of which "
      f"{w['consecutive']:.3f} s capturing, encoding and writing frames: "
      f"{100 * w['consecutive_fraction']:.2f} % of the phase.")
PY
echo "written docs/trajectory-size.md"
