#!/bin/bash
# The speed issue's last item, the scaling to 16 threads, as one prepared run for a lent
# 16-core machine (the device tool; none has been lent to this project so far).
#
#   bash perf/device_scaling.sh pack             # here, after the build: fills build-device/
#   bash perf/device_scaling.sh run [THREADS]    # there, THREADS 1,2,4,8,16 by default
#
# The device tool's call: run(command="bash perf/device_scaling.sh run",
# carry=["build-device"], timeout_s=600). build-device/ is git-ignored (/build*/), about 17 MB.
#
# pack copies silo_run and config_ab with the shared libraries they load (all but the C
# library's own, which the machine has), and the settled packings the runs start from
# (runs/threads, made by perf/thread_scaling.py here). run prints the machine, then
# perf/thread_scaling.py in one process (config_ab, bed and discharge at the reference silo's
# own skin, 0.4 d: planar 5000 and 10000 particles, quasi-2D 5000; two runs each), then whole
# runs (the silo's protocol, two rounds: planar 5000 and 10000). Everything it prints goes to
# $OUT/scaling.txt too. About three minutes on 16 cores, by the counts here.
set -euo pipefail
cd "$(dirname "$0")/.."
pack=build-device

case "${1:-}" in
pack)
  rm -rf "$pack"
  mkdir -p "$pack/build/engine" "$pack/build/perf" "$pack/lib" "$pack/runs/threads"
  cp build/engine/silo_run "$pack/build/engine/"
  cp build/perf/config_ab "$pack/build/perf/"
  for b in "$pack/build/engine/silo_run" "$pack/build/perf/config_ab"; do
    ldd "$b" | awk '/=> \// { print $3 }'
  done | sort -u | grep -v -E '/(libc|libm|libpthread|libdl|librt|ld-linux[^/]*)\.so' |
    while read -r lib; do cp -L "$lib" "$pack/lib/"; done
  for tag in planar_5000 planar_10000 quasi2d_5000; do
    packing=runs/threads/packing_$tag.bin
    decks=runs/threads/decks_$tag/packing.csv
    for f in "$packing" "$decks"; do
      [ -f "$f" ] || {
        echo "device_scaling.sh: $f is missing: run python3 perf/thread_scaling.py --in-process" \
          "--rounds 1 [--particles 10000] [--model quasi2d] here first" >&2
        exit 2
      }
    done
    mkdir -p "$pack/runs/threads/decks_$tag"
    cp "$packing" "$pack/runs/threads/"
    cp "$decks" "$pack/runs/threads/decks_$tag/"
  done
  du -sh "$pack"
  ;;
run)
  threads=${2:-1,2,4,8,16}
  [ -d "$pack" ] || { echo "device_scaling.sh: no $pack/ (pack it here, carry it there)" >&2; exit 2; }
  export LD_LIBRARY_PATH="$PWD/$pack/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  log=${OUT:-$pack}/scaling.txt
  {
    echo "== $(date -u +%FT%TZ) $(nproc) cores: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2)"
    for args in "--particles 5000" "--particles 10000" "--model quasi2d --particles 5000"; do
      # shellcheck disable=SC2086
      python3 perf/thread_scaling.py --build "$pack/build" --out "$pack/runs/threads" \
        --in-process --rounds 2 --skin 0.4 --threads "$threads" $args
      echo
    done
    for n in 5000 10000; do
      python3 perf/thread_scaling.py --build "$pack/build" --out "$pack/runs/threads" \
        --rounds 2 --threads "$threads" --particles "$n"
      echo
    done
  } 2>&1 | tee "$log"
  ;;
*)
  echo "usage: bash perf/device_scaling.sh pack | run [THREADS]" >&2
  exit 2
  ;;
esac
