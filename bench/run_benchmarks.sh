#!/usr/bin/env bash
# run_benchmarks.sh: runs every benchmark of docs/benchmarks.md with the arguments the page
# names, saves each program's raw output under bench/results/<date>-<cpu>-<isa>/, then draws
# the page's plots from them (bench/plot_benchmarks.py -> docs/images/bench-*.png).
#
#   bench/run_benchmarks.sh [--build DIR] [--out DIR] [--no-plot] [AREA ...]
#
#   --build DIR   the build tree whose bin/ holds the benchmarks (default: build)
#   --out DIR     where the outputs go (default: bench/results/<UTC date>-<cpu>-<isa>)
#   --no-plot     only run; bench/plot_benchmarks.py DIR draws later
#   AREA          any of: jitter compage icom dds stereo (default: all five)
#
# Each output file starts with `# key: value` lines (command, machine, ISA, start time and
# load average) and ends with one (`# finished: ... load ...`): these machines are shared, so
# the load each figure ran under is kept with it. The benchmarks print their floors and peers
# measured in the same run; the plot script only reads those files.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
build=build
out=
plot=1
areas=()
while [[ $# -gt 0 ]]; do
  case $1 in
    --build) build=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --no-plot) plot=0; shift ;;
    -h|--help) sed -n '2,16p' "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    jitter|compage|icom|dds|stereo) areas+=("$1"); shift ;;
    *) echo "run_benchmarks: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ ${#areas[@]} -gt 0 ]] || areas=(jitter compage icom dds stereo)
bin="$build/bin"
[[ -x "$bin/bench_icom" ]] || { echo "run_benchmarks: $bin/bench_icom not built (cmake --preset dev -DCOMPAGE_BUILD_BENCHMARKS=ON)" >&2; exit 2; }

cpu_model=$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)
if grep -qw avx512_bitalg /proc/cpuinfo; then isa=avx512_bitalg
elif grep -qw avx512bw /proc/cpuinfo; then isa=avx512
elif grep -qw avx2 /proc/cpuinfo; then isa=avx2
else isa=$(uname -m); fi
vendor=$(echo "$cpu_model" | awk '{print tolower($1)}' | tr -cd 'a-z0-9')
case $cpu_model in *EPYC*) vendor=amd-epyc ;; *Xeon*) vendor=intel-xeon ;; esac
out=${out:-"$here/results/$(date -u +%Y-%m-%d)-$vendor-$isa"}
mkdir -p "$out"

header() {  # command...
  echo "# command: $*"
  echo "# machine: $(nproc) CPUs, $cpu_model, $(awk '/MemTotal/ {printf "%.0f GiB", $2 / 1048576}' /proc/meminfo)"
  echo "# isa: $isa"
  echo "# started: $(date -u '+%Y-%m-%d %H:%M:%S UTC'), load $(cut -d' ' -f1-3 /proc/loadavg)"
}

run() {  # file, command...
  local file=$out/$1
  shift
  echo "run_benchmarks: $* > $file" >&2
  { header "$@"; "$@"; echo "# finished: $(date -u '+%Y-%m-%d %H:%M:%S UTC'), load $(cut -d' ' -f1-3 /proc/loadavg)"; } \
    > "$file" 2> "$file.stderr" || { echo "run_benchmarks: $1 failed, see $file.stderr" >&2; return 1; }
  [[ -s "$file.stderr" ]] || rm -f "$file.stderr"
}

for area in "${areas[@]}"; do
  case $area in
    jitter)   # two runs: the floor and compage run one after the other, so one run is noisy
      run loop_jitter-1.txt "$bin/bench_loop_jitter" 10 1000
      run loop_jitter-2.txt "$bin/bench_loop_jitter" 10 1000 ;;
    compage)
      run compage.txt "$bin/bench_compage" 20 10 15 ;;
    icom)     # the full run (iceoryx included), then busy-poll alone, aggregated by the plot
      run icom.txt "$bin/bench_icom" 2000
      for i in 1 2 3 4 5 6; do run "icom_busy_poll-$i.txt" "$bin/bench_icom" 10000 --only busy_poll; done ;;
    dds)      # icom and ddsperf in turn, pair by pair (slices); the pair over three transports; typed
      run dds.txt "$bin/bench_dds" seconds=1 sizes=64,4096,65536,1500000,9437184 slices=6 \
        receive=handler policy=keep_latest
      run transports.txt "$bin/bench_transports" seconds=1.5
      run typed.txt "$bin/bench_typed" seconds=1 slices=5 ;;  # generated types; against plain Cyclone
    stereo)   # three runs of the chain, the matcher alone, the chain through compage
      for i in 1 2 3; do run "stereo-$i.txt" "$bin/bench_stereo" --frames 5; done
      run matcher.txt "$bin/bench_matcher" --frames 10
      run pipeline.txt "$here/stereo/bench_pipeline.sh" "$build" 40 ;;
  esac
done

if [[ $plot == 1 ]]; then  # Debian's python3 has python3-matplotlib; a python3 earlier on PATH may not
  python=python3
  "$python" -c 'import matplotlib' 2>/dev/null || python=/usr/bin/python3
  case $(cd "$out" && pwd) in
    "$here/results/"*) "$python" "$here/plot_benchmarks.py" ;;  # the newest folder of every machine
    *) "$python" "$here/plot_benchmarks.py" "$out" ;;
  esac
fi
echo "run_benchmarks: outputs in $out" >&2
