#!/usr/bin/env bash
# What a recording stride > 1 misses: the reference silo (N = 5000, W = 50 d, mu = 0.5) recorded
# at stride 1 (20000 consecutive frames, default quanta, the engine counting the window's new
# contacts itself), analysed by silo_replay on every k-th frame. Prints a Markdown table of
# collisions, Gamma, Gamma* and the fraction of contacts seen in a single frame against k.
#   perf/replay_stride.sh [BUILD_DIR] [OUT_DIR]      (about 4 minutes on 2 cores)
set -euo pipefail
build=${1:-build}
out=${2:-runs/replay}
mkdir -p "$out"
for D in 6 10; do
  if [ ! -f "$out/D$D/summary.json" ]; then
    cat > "$out/D$D.toml" <<TOML
model = "planar"  # the committed results are the planar model's
[silo]
outlet_d = $D
[protocol]
warmup_steps = 30000
[record]
consecutive_frames = 20000
stride_steps = 1
average_frames = 20
average_every_steps = 2000
count_collisions = true
TOML
    "$build/engine/silo_run" "$out/D$D.toml" --quiet --out "$out/D$D" > /dev/null
  fi
done
echo "| D (d) | stride (steps) | collisions | engine's new contacts (every step) | missed | Gamma (1/s) | Gamma* (1/(s d^2)) | single-frame contacts |"
echo "|---|---|---|---|---|---|---|---|"
for D in 6 10; do
  engine=$(grep -o '"window_new_contacts": [0-9]*' "$out/D$D/summary.json" | grep -o '[0-9]*$')
  for k in 1 2 5 10 20 50; do
    dir=$(mktemp -d)
    "$build/replay/silo_replay" "$out/D$D/traj.bin" --subsample $k --allow-coarse-stride --no-plots --out "$dir" > /dev/null 2>&1
    python3 - "$dir/replay.json" "$D" "$k" "$engine" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
c = r["collisions"]
n, e = c["count"], int(sys.argv[4])
print(f"| {sys.argv[2]} | {sys.argv[3]} | {n} | {e} | {100 * (1 - n / e):.1f} % | "
      f"{c['gamma_per_s']:.0f} +- {c['gamma_stderr']:.0f} | {c['gamma_star_per_s_d2']:.1f} +- "
      f"{c['gamma_star_per_s_d2_stderr']:.1f} | {100 * c['single_frame_fraction']:.1f} % |")
PY
    rm -rf "$dir"
  done
done
