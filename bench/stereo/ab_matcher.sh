#!/bin/bash
# Before/after runs of the census matcher (docs/benchmarks.md, "The stereo pipeline"): builds
# stereo_core of commit OLD in a temporary worktree, links this tree's bench_matcher.cpp
# against it, and runs the old and the new (build/bin/bench_matcher, build it first) in turn,
# `rounds` times, alternating which goes first; then prints per-round new/old ratios of the
# minimum and the median, and their medians, for the matching and the feature stage. Extra arguments go to bench_matcher.
# Usage: bench/stereo/ab_matcher.sh OLD_COMMIT [rounds=8] [bench_matcher args, e.g. --threads 1]
set -eu
old_commit=$1 rounds=${2:-8}
shift $(( $# >= 2 ? 2 : 1 ))
root=$(cd "$(dirname "$0")/../.." && pwd)
new_bin=$root/build/bin/bench_matcher
[ -x "$new_bin" ] || { echo "ab_matcher: $new_bin not built (cmake --build build --target bench_matcher)" >&2; exit 2; }
work=$(mktemp -d /tmp/ab_matcher.XXXXXX)
cleanup() { git -C "$root" worktree remove --force "$work/src" >/dev/null 2>&1 || true; rm -rf "$work"; }
trap cleanup EXIT
git -C "$root" worktree add --detach "$work/src" "$old_commit" >/dev/null
cmake -S "$work/src" -B "$work/build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOMPAGE_BUILD_TESTS=OFF >/dev/null
cmake --build "$work/build" --target stereo_core >/dev/null
old_lib=$(find "$work/build" -name libstereo_core.a | head -1)
g++ -O2 -std=c++20 "$root/bench/stereo/bench_matcher.cpp" -I"$work/src/components/stereo/include" \
  -I/usr/include/opencv4 "$old_lib" -lopencv_calib3d -lopencv_imgproc -lopencv_core -lpthread -o "$work/bench_matcher_old"
echo "# old $(git -C "$root" rev-parse --short "$old_commit"), new $(git -C "$root" rev-parse --short HEAD)$(git -C "$root" diff --quiet || echo ' + changes'); args: $*"
for round in $(seq 1 "$rounds"); do
  if [ $((round % 2)) -eq 1 ]; then order="old new"; else order="new old"; fi
  for v in $order; do
    if [ "$v" = old ]; then bin=$work/bench_matcher_old; else bin=$new_bin; fi
    load=$(cut -d' ' -f1 /proc/loadavg)
    "$bin" "$@" | sed "s/^/round $round $v load $load: /"
  done
done | tee "$work/runs.txt"
python3 - "$work/runs.txt" <<'PY'
import re, statistics, sys
for stage in ("matching", "features"):
    runs = {}
    for line in open(sys.argv[1]):
        m = re.match(r"round (\d+) (old|new) .*: " + stage + r"_ms min ([\d.]+) .*median ([\d.]+)", line)
        if m: runs.setdefault(int(m[1]), {})[m[2]] = (float(m[3]), float(m[4]))
    rmin = [r["new"][0] / r["old"][0] for r in runs.values() if len(r) == 2]
    rmed = [r["new"][1] / r["old"][1] for r in runs.values() if len(r) == 2]
    if not rmin: continue
    print(f"{stage}: new/old per round, min: " + " ".join(f"{x:.3f}" for x in rmin))
    print(f"{stage}: new/old per round, median: " + " ".join(f"{x:.3f}" for x in rmed))
    print(f"{stage}: median over {len(rmin)} rounds: new/old of the minimum {statistics.median(rmin):.3f}, of the median {statistics.median(rmed):.3f}")
PY
