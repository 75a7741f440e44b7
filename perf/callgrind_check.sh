#!/usr/bin/env bash
# Perf regression check: the instruction count (valgrind --tool=callgrind, one thread) of
# fixed short scenes, a settled lattice of 1000 particles in a box stepped 300 times (planar and
# quasi-2D: every candidate pair a contact), and the planar lattice loosened by a jitter (37 %
# of its candidates in contact: the pair kernel's other path, the law on the contacts only),
# against the committed baselines perf/callgrind_baseline{,_quasi2d,_mixed}.txt; fails on an
# increase of more than 5 %.
# Valgrind does not run AVX-512: under it the SIMD kernel dispatches to AVX2 by itself, so the
# ordinary build is the one measured.
#   perf/callgrind_check.sh [BUILD_DIR]                # check (CI runs this)
#   perf/callgrind_check.sh [BUILD_DIR] --rebaseline   # accept the present count
set -euo pipefail
build=${1:-build}
mode=${2:-check}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
python3 - "$tmp" <<'PY'
import math, sys
d, a = 1e-3, 0.9995e-3
hz, per_row, n = a * math.sqrt(3) / 2, 25, 1000
for scene in ("planar", "quasi2d", "mixed"):
    model = "quasi2d" if scene == "quasi2d" else "planar"
    loose = scene == "mixed"  # jitter of up to 0.03 d: many neighbours apart, some pressed
    with open(f"{sys.argv[1]}/{scene}.toml", "w") as f:
        f.write(f"model = \"{model}\"\n[time]\ndt = 1.0e-5\nsteps = 300\n[output]\n"
                f"every_steps = 300\n[checks]\ninitial_overlap_max = {0.2 if loose else 0.01}\n")
        for k in range(n):
            row, col = divmod(k, per_row)
            x = 0.5 * d + col * a + (0.5 * a if row % 2 else 0) + 1e-7 * ((k * 7919) % 13 - 6)
            z = 0.5 * d + 1e-7 + row * hz
            if loose:
                x += 3e-5 * ((k * 7919) % 13 - 6) / 6
                z += 3e-5 * ((k * 104729) % 11 - 5) / 5
            if model == "planar":
                f.write(f"[[particles]]\ndiameter = {d}\nposition = [{x!r}, {z!r}]\n")
            else:  # up to 0.02 d off the mid-plane: pairs out of the plane, a few face contacts
                y = 2e-5 * (((k * 104729) % 201) / 100.0 - 1.0)
                f.write(f"[[particles]]\ndiameter = {d}\nposition = [{x!r}, {y!r}, {z!r}]\n")
        w = (per_row + 0.5) * a + 1e-7
        f.write("[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0]\nnormal = [1.0, 0.0]\n")
        f.write(f"[[walls]]\ntype = \"plane\"\npoint = [{w!r}, 0.0]\nnormal = [-1.0, 0.0]\n")
        f.write("[[walls]]\ntype = \"plane\"\npoint = [0.0, 0.0]\nnormal = [0.0, 1.0]\n")
PY
status=0
for model in planar quasi2d mixed; do
  file="$here/callgrind_baseline.txt"
  [ "$model" = quasi2d ] && file="$here/callgrind_baseline_quasi2d.txt"
  [ "$model" = mixed ] && file="$here/callgrind_baseline_mixed.txt"
  OMP_NUM_THREADS=1 valgrind --tool=callgrind --callgrind-out-file="$tmp/out_$model" \
    "$build/engine/silo_run" "$tmp/$model.toml" --out "$tmp/traj_$model.bin" > /dev/null \
    2> "$tmp/log"
  count=$(grep -m1 '^summary:' "$tmp/out_$model" | awk '{print $2}')
  [ -n "$count" ] || { cat "$tmp/log"; echo "callgrind_check: no instruction count" >&2; exit 2; }
  if [ "$mode" = --rebaseline ]; then
    echo "$count" > "$file"
    echo "callgrind_check: $model baseline set to $count instructions"
    continue
  fi
  python3 - "$model" "$count" "$(cat "$file")" <<'PY' || status=1
import sys
model, count, base = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
ratio = count / base
print(f"callgrind_check: {model}: {count} instructions, baseline {base}: {100 * (ratio - 1):+.2f} %")
if ratio > 1.05:
    print(f"callgrind_check: {model}: more than 5 % above the baseline (perf/callgrind_check.sh "
          "--rebaseline accepts it, with a reason in the commit)", file=sys.stderr)
    sys.exit(1)
PY
done
exit $status
