#!/usr/bin/env bash
# Whole-scene speed on the reference silo in steady discharge (D = 10 d; N = 5000 in the
# reference 50 d x 100 d silo and N = 10000 in a 100 d wide one), on 1 and 2 threads, scalar
# and SIMD: particle-steps per second of the warm-up phase (30000 steps of discharge with
# re-insertion after a settled packing, made once per size), from summary.json; then
# perf/engine_bench (kernel micro-benchmarks and the bed from 1e3 to 1e6 particles, 1 and 2
# threads; then the bed's SIMD rows again with its ids shuffled, as a silo's are after
# re-insertion, and with every bed 20 rows high, so that every size has the same column).
# About 20 minutes on 2 cores (the 20-row runs add 13 s on one thread and 9 s on two).
#   perf/engine_bench.sh [BUILD_DIR] [OUT_DIR]
set -euo pipefail
build=${1:-build}
out=${2:-runs/engine_bench}
mkdir -p "$out"
echo "| scene | particles | kernel | threads | particle-steps/s (discharge) |"
echo "|---|---|---|---|---|"
for n in 5000 10000; do
  width=$([ $n = 5000 ] && echo 50.0 || echo 100.0)
  for simd in true false; do
    cat > "$out/N$n-$simd.toml" <<TOML
model = "planar"  # the committed table is the planar model's
[silo]
width_d = $width
height_d = 100.0
outlet_d = 10.0
particles = $n
[protocol]
warmup_steps = 30000
[record]
consecutive_frames = 0
average_frames = 0
[kernels]
simd = $simd
TOML
  done
  [ -f "$out/packing$n.bin" ] || "$build/engine/silo_run" "$out/N$n-true.toml" --quiet \
    --save-packing "$out/packing$n.bin" --out "$out/fill$n" > /dev/null
  for simd in true false; do
    for t in 1 2; do
      OMP_NUM_THREADS=$t "$build/engine/silo_run" "$out/N$n-$simd.toml" --quiet \
        --from-packing "$out/packing$n.bin" --out "$out/N$n-$simd-$t" > /dev/null
      rate=$(python3 -c "import json,sys; s=json.load(open('$out/N$n-$simd-$t/summary.json')); print('%.3g' % [p for p in s['phases'] if p['name']=='warmup'][0]['particle_steps_per_second'])")
      echo "| silo D = 10 d, W = ${width%.0} d | $n | $([ $simd = true ] && echo SIMD || echo scalar) | $t | $rate |"
    done
  done
done
echo
for t in 1 2; do
  echo "OMP_NUM_THREADS=$t:"
  OMP_NUM_THREADS=$t "$build/perf/engine_bench"
  echo
  echo "OMP_NUM_THREADS=$t, ids shuffled:"
  OMP_NUM_THREADS=$t "$build/perf/engine_bench" --kernel simd --mixed-ids
  echo
  echo "OMP_NUM_THREADS=$t, every bed 20 rows high (the same column at every size):"
  OMP_NUM_THREADS=$t "$build/perf/engine_bench" --kernel simd --rows 20
  echo
done
