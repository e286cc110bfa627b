#!/bin/bash
# Before/after A/B of the benchmarks a change could move (bench_icom, bench_stereo,
# bench_compage), alternating OLD and NEW builds round by round so that both see the same
# machine noise. OLD_BIN and NEW_BIN are the bin/ folders of two builds (cmake --preset dev;
# the lib/ beside each bin/ is put first on LD_LIBRARY_PATH, so copied builds work too).
# Usage: bench/ab_before_after.sh OLD_BIN NEW_BIN OUT_DIR [rounds=3] [benches="icom stereo compage"]
# Then: bench/ab_summary.py OUT_DIR
set -eu
old=$1 new=$2 out=$3 rounds=${4:-3} benches=${5:-icom stereo compage}
mkdir -p "$out"
args_of() {
  case $1 in
    icom) echo "bench_icom 2000 --no-iceoryx" ;;
    stereo) echo "bench_stereo --frames 5" ;;
    compage) echo "bench_compage 20 10 15" ;;
    *) echo "unknown bench $1" >&2; exit 2 ;;
  esac
}
for round in $(seq 1 "$rounds"); do
  if [ $((round % 2)) -eq 1 ]; then order="old new"; else order="new old"; fi
  for b in $benches; do
    read -r program args <<<"$(args_of "$b")"
    for v in $order; do
      if [ "$v" = old ]; then bin=$old; else bin=$new; fi
      { echo "# $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg) round $round $b $v: $program $args"
        env LD_LIBRARY_PATH="$bin/../lib" "$bin/$program" $args; } >"$out/r${round}_${b}_${v}.txt" 2>&1
    done
  done
done
