#!/usr/bin/env bash
# The HTTP benchmarks, in one run (make bench runs it after hand_pipeline_bench): the built server
# on 127.0.0.1 against its networks' forward time in-process and against a Python peer serving the
# same models, on a 640x480 whole frame and on a hand crop; affordance reads and writes; RSS over
# many requests. Every figure is printed as a ratio measured in this run, with its target.
#
# Builds nothing: it needs BUILD/grasp-server, BUILD/bench/http_load,
# BUILD/bench/hand_pipeline_bench and BUILD/models/default (make bench makes them), gunicorn and
# Debian's python3-opencv and python3-flask.
#
# Usage: bench/run_http_bench.sh [BUILD]        (default: build beside this script's folder)
# Environment (each bounded):
#   BENCH_SECONDS       seconds of each recognition phase (10), split over BENCH_ROUNDS rounds (3):
#                       the phases take turns in short slices, so that each ratio can be taken
#                       within a round, under the load the machine had then
#   BENCH_AFFORDANCE_SECONDS  seconds per affordance phase (5)
#   BENCH_RSS_REQUESTS  requests between the RSS readings of a fresh server (20000): a mix of
#                       BENCH_RSS_RECOGNITIONS recognitions of hand crops (a tenth of them) and
#                       affordance reads, 8 clients; the mix keeps the phase to minutes here
#   BENCH_VARIANTS      byte variants of each image, cycled through (8)
#   GRASP_SHARED_DIR    where data/images/apple_grasp.jpg is (../shared beside the source tree)
set -euo pipefail

src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(cd "${1:-$src/build}" && pwd)
models=$build/models/default
shared=${GRASP_SHARED_DIR:-$src/../shared}
photo=$shared/data/images/apple_grasp.jpg
# A frame whose hand is small, where the crop look finds nothing and the palm search answers.
small_photo=$shared/data/images/pexels-natalie-3759656.jpg
seconds=${BENCH_SECONDS:-10}
rounds=${BENCH_ROUNDS:-3}
affordance_seconds=${BENCH_AFFORDANCE_SECONDS:-5}
rss_requests=${BENCH_RSS_REQUESTS:-20000}
rss_recognitions=${BENCH_RSS_RECOGNITIONS:-$((rss_requests / 10))}
variants=${BENCH_VARIANTS:-8}
cores=$(nproc)
python=/usr/bin/python3 # Debian's, with cv2 and flask; a pyenv python3 on PATH lacks them
load=$build/bench/http_load

if ((rss_recognitions < 16 || rss_recognitions > rss_requests)); then
  echo "run_http_bench: need 16 <= BENCH_RSS_RECOGNITIONS <= BENCH_RSS_REQUESTS" >&2
  exit 1
fi
if [[ ! -f $photo ]]; then
  echo "run_http_bench: SKIP: no $photo (set GRASP_SHARED_DIR to the shared folder)"
  exit 0
fi
for f in "$build/grasp-server" "$load" "$build/bench/hand_pipeline_bench" "$models/model.json"; do
  [[ -e $f ]] || { echo "run_http_bench: missing $f (run make bench)" >&2; exit 1; }
done
if ! command -v gunicorn >/dev/null; then
  echo "run_http_bench: no gunicorn (make bench installs it)" >&2
  exit 1
fi

work=$(mktemp -d "${TMPDIR:-/tmp}/grasp-http-bench.XXXXXX")
server_pid=
peer_pid=
stop() { # PID: TERM, then KILL after 10 s; a peer is its own process group (gunicorn's workers)
  local pid=$1 target=$1
  [[ -n $pid ]] && kill -0 "$pid" 2>/dev/null || return 0
  [[ $pid == "$peer_pid" ]] && target=-$pid
  kill -TERM -- "$target" 2>/dev/null || true
  for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  kill -KILL -- "$target" 2>/dev/null || true
  wait "$pid" 2>/dev/null || true
}
cleanup() {
  stop "$server_pid"
  stop "$peer_pid"
  rm -rf "$work"
}
trap cleanup EXIT
trap 'exit 130' INT TERM

free_port() {
  "$python" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
wait_ready() { # URL PID LOG: up to 120 s for a 200
  for _ in $(seq 600); do
    curl -fs -o /dev/null "$1" && return 0
    kill -0 "$2" 2>/dev/null || { echo "run_http_bench: it exited:" >&2; cat "$3" >&2; exit 1; }
    sleep 0.2
  done
  echo "run_http_bench: $1 not ready after 120 s" >&2
  cat "$3" >&2
  exit 1
}
rss_kb() { awk '/^VmRSS:/ {print $2}' "/proc/$1/status"; }
# CPU clock ticks (user + system) of a process and its children still running.
cpu_ticks() {
  local total=0 pid
  for pid in "$1" $(pgrep -P "$1" || true); do
    # Fields after the command name, which may hold spaces: utime and stime are 12th and 13th.
    total=$((total + $(sed 's/.*) //' "/proc/$pid/stat" | awk '{print $12 + $13}')))
  done
  echo "$total"
}
# phase NAME PID WARMUP URL ARGS...: WARMUP requests first, unmeasured; then the load generator's
# measured run, its JSON line kept with the CPU time the serving processes spent in $work/NAME.json.
phase() {
  local name=$1 pid=$2 warmup=$3 url=$4
  shift 4
  local before after
  if ((warmup > 0)); then
    "$load" --url "$url" "$@" --requests "$warmup" --seconds 600 >/dev/null
  fi
  before=$(cpu_ticks "$pid")
  "$load" --label "$name" --url "$url" "$@" >"$work/$name.load"
  after=$(cpu_ticks "$pid")
  "$python" - "$work/$name.load" "$((after - before))" "$(getconf CLK_TCK)" \
    >"$work/$name.json" <<'PY'
import json, sys
result = json.load(open(sys.argv[1]))
result["server_cpu_s"] = int(sys.argv[2]) / int(sys.argv[3])
print(json.dumps(result))
PY
  echo "  $name: $(cut -c1-150 "$work/$name.load")" >&2
}
recognize_phase() { # NAME PID PORT IMAGE_STEM CONNECTIONS: one slice, its latencies kept
  local bodies=() i
  for ((i = 0; i < variants; i++)); do bodies+=(--body "$work/$4_$i.jpg"); done
  phase "$1" "$2" $((2 * $5)) "http://127.0.0.1:$3/v1/recognize?object=apple" "${bodies[@]}" \
    --content-type image/jpeg --connections "$5" --seconds "$slice" --requests 1000000 \
    --samples "$work/$1.samples"
}

start_server() { # sets port and server_pid
  port=$(free_port)
  "$build/grasp-server" --host 127.0.0.1 --port "$port" --db "$work/bench.db" --models "$models" \
    --static "$src/static" --log-format text >>"$work/server.log" 2>&1 &
  server_pid=$!
  wait_ready "http://127.0.0.1:$port/health" "$server_pid" "$work/server.log"
}
forward_times() { # OUT FILTER: the networks' forward passes alone, in-process
  GRASP_MODELS_DIR=$build/models GRASP_SHARED_DIR=$shared "$build/bench/hand_pipeline_bench" \
    --benchmark_filter="$2" --benchmark_format=json >"$work/$1"
}

echo "run_http_bench: images, server and peer in $work" >&2
"$python" "$src/bench/http_bench_images.py" frames "$photo" "$work" "$variants"
images=(frame crop)
if [[ -f $small_photo ]]; then
  "$python" "$src/bench/http_bench_images.py" frames "$small_photo" "$work" "$variants" small
  images+=(small)
fi
start_server
# Forward-only is timed on as many OpenCV threads as each of the server's workers uses, which its
# start-up line names; hand_pipeline_bench times one thread (/1) and OpenCV's default (/0).
opencv_threads=$(grep -o 'opencv_threads=[0-9]*' "$work/server.log" | head -1 | cut -d= -f2 ||
  true)
online=$(getconf _NPROCESSORS_ONLN) # OpenCV's default, as the server counts cores
case $opencv_threads in
  1) forward_arg=1 ;;
  "$online") forward_arg=0 ;;
  *) echo "run_http_bench: the server runs forwards on '$opencv_threads' threads;" \
    "hand_pipeline_bench times only 1 or $online" >&2; exit 1 ;;
esac
echo "$opencv_threads $forward_arg" >"$work/opencv_threads"

# What one request of each kind does, from the server's own answers (network_runs), per variant.
probe() { # URL IMAGE_STEM OUT_STEM
  local i
  for ((i = 0; i < variants; i++)); do
    curl -fs -H 'Content-Type: image/jpeg' --data-binary "@$work/$2_$i.jpg" "$1" >"$work/$3_$i.json"
  done
}
probe "http://127.0.0.1:$port/v1/recognize?object=apple" frame probe_frame
crop_size=$("$python" "$src/bench/http_bench_images.py" crops "$work/frame_0.jpg" \
  "$work/probe_frame_0.json" "$work" "$variants")
probe "http://127.0.0.1:$port/v1/recognize?object=apple" crop probe_crop
if [[ -f $work/small_0.jpg ]]; then
  probe "http://127.0.0.1:$port/v1/recognize?object=apple" small probe_small
fi
echo "$crop_size" >"$work/crop_size"

echo "run_http_bench: the networks' forward passes in-process (hand_pipeline_bench)" >&2
forward_times forward_before.json 'BM_(Palm|Landmark)Forward/'

peer_port=$(free_port)
GRASP_MODELS=$models setsid gunicorn -w "$cores" -b "127.0.0.1:$peer_port" \
  --chdir "$src/bench/python_peer" app:app >"$work/peer.log" 2>&1 &
peer_pid=$!
wait_ready "http://127.0.0.1:$peer_port/health" "$peer_pid" "$work/peer.log"
probe "http://127.0.0.1:$peer_port/v1/recognize?object=apple" frame peer_probe_frame
probe "http://127.0.0.1:$peer_port/v1/recognize?object=apple" crop peer_probe_crop
if [[ -f $work/small_0.jpg ]]; then
  probe "http://127.0.0.1:$peer_port/v1/recognize?object=apple" small peer_probe_small
fi

slice=$(awk -v s="$seconds" -v r="$rounds" 'BEGIN { print s / r }')
echo "run_http_bench: recognition, $rounds rounds of $slice s per phase," \
  "the forward passes alone timed right before each 1-client slice" >&2
order=("ours 1" "peer 1" "ours 8" "peer 8" "ours 2")
for ((round = 1; round <= rounds; round++)); do
  for image in "${images[@]}"; do
    for ((k = 0; k < ${#order[@]}; k++)); do
      # Every other round in reverse, so that no phase always runs first.
      ((round % 2)) && entry=${order[k]} || entry=${order[${#order[@]} - 1 - k]}
      read -r who clients <<<"$entry"
      # "p50 at 1 client / forward-only" compares two timings: taken back to back, the machine's
      # drift (its speed moves by a third within minutes here) stays out of the ratio. The
      # small-hand frame has no such target.
      if [[ $who == ours && $clients == 1 && $image != small ]]; then
        forward_times "forward_${image}_r$round.json" "BM_(Palm|Landmark)Forward/$forward_arg/"
      fi
      if [[ $who == ours ]]; then
        recognize_phase "ours_${image}_c${clients}_r$round" "$server_pid" "$port" "$image" \
          "$clients"
      else
        recognize_phase "peer_${image}_c${clients}_r$round" "$peer_pid" "$peer_port" "$image" \
          "$clients"
      fi
    done
  done
done
stop "$peer_pid"
peer_pid= # reaped: its number may be reused, and stop signals a whole process group
echo "run_http_bench: the forward passes again, for the drift over the phases" >&2
forward_times forward_after.json 'BM_(Palm|Landmark)Forward/'

echo "run_http_bench: affordances, $affordance_seconds s per phase" >&2
base=http://127.0.0.1:$port
"$load" --label generator_self_test --self-test --connections 8 --seconds "$affordance_seconds" \
  --warmup 64 >"$work/generator_self_test.json"
phase trivial_get_c8 "$server_pid" 64 "$base/health" --connections 8 \
  --seconds "$affordance_seconds" --requests 10000000
phase reads_c1 "$server_pid" 64 "$base/v1/objects/apple" --connections 1 \
  --seconds "$affordance_seconds" --requests 10000000
phase reads_c8 "$server_pid" 64 "$base/v1/objects/apple" --connections 8 \
  --seconds "$affordance_seconds" --requests 10000000
observation='{"grasp": "power_sphere", "count": 1}'
phase writes_c1 "$server_pid" 8 "$base/v1/objects/bench-jar/observations" --method POST \
  --data "$observation" --content-type application/json --connections 1 \
  --seconds "$affordance_seconds" --requests 10000000
phase writes_c8 "$server_pid" 8 "$base/v1/objects/bench-jar/observations" --method POST \
  --data "$observation" --content-type application/json --connections 8 \
  --seconds "$affordance_seconds" --requests 10000000

# A fresh server, so that "at start" and "after N requests" bracket exactly those requests; RSS
# is read after 1%, 10%, 55% and all of the recognitions too, so that the first use of the network
# copies can be told from growth that goes on.
echo "run_http_bench: RSS of a fresh server over $rss_requests requests" \
  "($rss_recognitions recognitions of hand crops, then affordance reads)" >&2
stop "$server_pid"
start_server
base=http://127.0.0.1:$port
echo "0 $(rss_kb "$server_pid")" >"$work/rss_series"
bodies=()
for ((i = 0; i < variants; i++)); do bodies+=(--body "$work/crop_$i.jpg"); done
done_so_far=0
first=$((rss_recognitions / 100 > 8 ? rss_recognitions / 100 : 8))
for mark in "$first" $((rss_recognitions / 10)) $((rss_recognitions * 55 / 100)) \
  "$rss_recognitions"; do
  ((mark > done_so_far)) || continue
  phase "rss_recognitions_$mark" "$server_pid" 0 "$base/v1/recognize?object=apple" "${bodies[@]}" \
    --content-type image/jpeg --connections 8 --requests $((mark - done_so_far)) --seconds 3600
  done_so_far=$mark
  echo "$mark $(rss_kb "$server_pid")" >>"$work/rss_series"
done
if ((rss_requests > rss_recognitions)); then
  phase rss_reads "$server_pid" 0 "$base/v1/objects/apple" --connections 8 \
    --requests $((rss_requests - rss_recognitions)) --seconds 3600
  echo "$rss_requests $(rss_kb "$server_pid")" >>"$work/rss_series"
fi

"$python" "$src/bench/http_bench_report.py" "$work" "$cores" "$models" "$rounds" "$rss_recognitions"
