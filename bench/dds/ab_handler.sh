#!/bin/bash
# Alternating before/after runs of bench_dds with handlers (docs/benchmarks.md, "Reproducing";
# the runs of "icom over DDS" in its history used it): OLD holds the base commit's bench_dds
# and libicom (built from that commit and copied there: the endpoint templates of the new
# headers call a virtual the old library does not have, so the old library needs the old
# binary), the new ones are this tree's build/. Rounds alternate which goes first.
# Usage: bench/dds/ab_handler.sh OLD_DIR OUT_DIR [rounds=6] [sizes=64,4096,65536,1500000] [pins="pinned unpinned"]
set -eu
old=$1 out=$2 rounds=${3:-6} sizes=${4:-64,4096,65536,1500000} pins=${5:-pinned unpinned}
args="seconds=2 sizes=$sizes throughput=off receive=handler policy=keep_latest"
mkdir -p "$out"
for round in $(seq 1 "$rounds"); do
  if [ $((round % 2)) -eq 1 ]; then order="old new"; else order="new old"; fi
  for pin in $pins; do
    for v in $order; do
      if [ "$v" = old ]; then bench=(env LD_LIBRARY_PATH="$old" "$old/bench_dds"); else bench=(build/bin/bench_dds); fi
      prefix=(); [ "$pin" = pinned ] && prefix=(taskset -c 1)
      { echo "# $(date -u +%T) load $(cut -d' ' -f1-3 /proc/loadavg) round $round $pin $v"
        "${prefix[@]}" "${bench[@]}" $args; } > "$out/r${round}_${pin}_${v}.md" 2>&1
    done
  done
done
