#!/usr/bin/env bash
# bench_pipeline.sh: the stereo system run by compage at 1.5 MP, the thesis chain end to end:
# acquisition (Bumblebee-style raw frames: two RGGB sensors byte-interleaved, 2880x1080) ->
# stereo (deinterleave, bilinear demosaic + lightness, undistortion + rectification, features,
# census matching over 128 disparities both ways) -> transfer, over icom inproc (zero copy).
# Reports the pipeline's throughput with the stages overlapping (frames/s between the first and
# the last delivery) and the latency acquisition -> delivery (transfer's own figures), for:
#   A  one stereo instance, 2 threads, frames offered faster than it can take them
#   B  two stereo replicas (PUSH-PULL), 1 thread each, the same offer
#   C  one stereo instance, 2 threads, 4 frames/s (nothing queues: the latency of one frame)
#
#   bench/stereo/bench_pipeline.sh [build dir, default build] [frames, default 40]
set -euo pipefail
build=${1:-build}
frames=${2:-40}
compage="$build/bin/compage"
[[ -x "$compage" ]] || { echo "bench_pipeline: $compage not built" >&2; exit 2; }
tmp=$(mktemp -d /tmp/bench_pipeline.XXXXXX)
trap 'rm -rf "$tmp"' EXIT
"$build/bin/bench_stereo" --write-calibration "$tmp/calibration.yml" >/dev/null

system() {  # name, stereo section body, rate, count
  cat <<INI
[system]
name = bench-pipeline-$$-$1
stop_timeout = 10s

[acquisition:camera]
source = raw
raw_from = synthetic
width = 1440
height = 1080
min_disparity = 10
max_disparity = 115
cameras = 2
byte_map = 0, 1
bayer_pattern = rggb
count = $4
rate_hz = $3
out.frames = stereo/raw

[stereo:match]
backend = census
num_disparities = 128
window_size = 9
calibration = $tmp/calibration.yml
$2
in.frames = stereo/raw
out.disparity = stereo/disparity

[transfer:out]
output_dir = $tmp/out
write = color
every = 0
expect = $4
reorder_depth = 4
in.disparity = stereo/disparity
out.results = stereo/results

[topic:stereo/raw]
policy = block
max_payload = 4MiB
block_timeout = 5s

[topic:stereo/disparity]
policy = block
max_payload = 5MiB
max_held = 8
block_timeout = 5s

[topic:stereo/results]
max_payload = 5MiB
INI
}

run() {  # label, name, stereo body, rate, count
  system "$2" "$3" "$4" "$5" > "$tmp/$2.ini"
  if ! timeout 300 "$compage" run "$tmp/$2.ini" > "$tmp/$2.log" 2>&1; then
    echo "bench_pipeline: variant $2 failed; its log:" >&2
    cat "$tmp/$2.log" >&2
    exit 1
  fi
  local rate latency stages
  rate=$(sed -n 's/.*throughput \([0-9.]*\) frames\/s.*/\1/p' "$tmp/$2.log" | tail -1)
  latency=$(sed -n 's/.*latency acquisition -> delivery: mean \([0-9.]*\) ms, p50 \([0-9.]*\) ms, max \([0-9.]*\) ms.*/\1 | \2 | \3/p' "$tmp/$2.log" | tail -1)
  stages=$(sed -n 's/.*stereo stage, mean ms: \(.*\)/\1/p' "$tmp/$2.log" | tail -1)
  echo "| $1 | $4 | $5 | ${rate:-?} | ${latency:-? | ? | ?} | ${stages:-?} |"
}

echo "\`bench/stereo/bench_pipeline.sh $build $frames\` ($(date -u '+%Y-%m-%d %H:%M UTC'), load average $(cut -d' ' -f1 /proc/loadavg))"
echo
echo "| variant | offered frames/s | frames | delivered frames/s | latency mean ms | p50 ms | max ms | stereo stage, mean ms per frame |"
echo "|---|---:|---:|---:|---:|---:|---:|---|"
run "A: one instance, 2 threads" a "threads = 2" 100 "$frames"
run "B: two replicas, 1 thread each" b $'replicas = 2\nthreads = 1' 100 "$frames"
run "C: one instance, 2 threads, unloaded" c "threads = 2" 4 12
