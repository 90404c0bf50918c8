#!/usr/bin/env bash
# Replicas behind a load balancer, in one run (make bench runs it last): k grasp-server replicas
# (1 inference worker each) on one throwaway PostgreSQL database, behind Debian's nginx, on this
# machine's cores. Prints, each as a ratio measured in this run with its target:
#   - recognitions of apple_grasp.jpg through the balancer, k = 1 and 2, against k x one
#     replica's own throughput measured directly (>= 0.9);
#   - affordance reads (GET /v1/objects/apple) through the balancer, k = 1 and 2, against one
#     replica directly, each at the better of 32 and 64 connections, in alternating rounds
#     (>= 0.8);
#   - edit-to-visible latency across replicas: a PUT through replica A, then B polled until it
#     answers the new counts; p50 and p99 over BENCH_EDITS edits (p99 <= 1 s).
#
# Builds nothing: it needs BUILD/grasp-server, BUILD/bench/http_load and BUILD/models/default
# (make bench makes them), PostgreSQL's server and nginx (tools/debian-packages-replicas.txt).
#
# Usage: bench/run_replicas_bench.sh [BUILD]
# Environment: BENCH_SECONDS per recognition phase (4), BENCH_AFFORDANCE_SECONDS per read (2),
# BENCH_EDITS (200).
set -euo pipefail

src=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
build=$(cd "${1:-$src/build}" && pwd)
models=$build/models/default
shared=${GRASP_SHARED_DIR:-$src/../shared}
photo=$shared/data/images/apple_grasp.jpg
seconds=${BENCH_SECONDS:-4}
affordance_seconds=${BENCH_AFFORDANCE_SECONDS:-2}
edits=${BENCH_EDITS:-200}
python=/usr/bin/python3
load=$build/bench/http_load
nginx=$(command -v nginx || echo /usr/sbin/nginx)

skip() { echo "run_replicas_bench: SKIP: $*"; exit 0; }
[[ -f $photo ]] || skip "no $photo (set GRASP_SHARED_DIR to the shared folder)"
[[ -x $nginx ]] || skip "nginx is not installed (apt-get install nginx)"
for f in "$build/grasp-server" "$load" "$models/model.json"; do
  [[ -e $f ]] || { echo "run_replicas_bench: missing $f (run make bench)" >&2; exit 1; }
done

work=$(mktemp -d "${TMPDIR:-/tmp}/grasp-replicas-bench.XXXXXX")
chmod 755 "$work"
pids=()
nginx_pids=()
cleanup() {
  # nginx's master stops its workers on TERM; a SIGKILLed master would leave them running.
  for pid in "${nginx_pids[@]}"; do kill -TERM "$pid" 2>/dev/null || true; done
  for pid in "${pids[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
  "$src/tests/support/postgres_cluster.sh" stop "$work/pg" >/dev/null 2>&1 || true
  rm -rf "$work"
}
trap cleanup EXIT

"$src/tests/support/postgres_cluster.sh" start "$work/pg" >/dev/null
[[ -f $work/pg/url ]] || skip "$(cat "$work/pg/skip")"
cluster=$(cat "$work/pg/url")
psql -q "$cluster" -c "CREATE DATABASE bench"
db="${cluster%/*}/bench"

free_port() {
  "$python" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
wait_for() {
  for _ in $(seq 1 1200); do
    [[ $(curl -s -o /dev/null -w '%{http_code}' "$1") == 200 ]] && return 0
    sleep 0.05
  done
  echo "run_replicas_bench: $1 did not answer 200 within 60 s" >&2
  exit 1
}

ports=()
for i in 0 1; do
  ports[i]=$(free_port)
  "$build/grasp-server" --host 127.0.0.1 --port "${ports[i]}" --db "$db" --models "$models" \
    --static "$work/no-static" --threads 1 --opencv-threads 1 >"$work/replica$i.log" 2>&1 &
  pids+=("$!")
done
for i in 0 1; do wait_for "http://127.0.0.1:${ports[i]}/health"; done

# balancer NAME PORT...: nginx on a free port in front of the given replicas; sets lb.
balancer() {
  local name=$1
  shift
  lb=$(free_port)
  mkdir -p "$work/$name"
  {
    echo "worker_processes auto; daemon off; pid $work/$name/nginx.pid; error_log $work/$name.log warn;"
    echo "events { worker_connections 512; }"
    echo "http { access_log off; client_body_temp_path $work/$name/body; proxy_temp_path $work/$name/proxy;"
    echo "  fastcgi_temp_path $work/$name/f; uwsgi_temp_path $work/$name/u; scgi_temp_path $work/$name/s;"
    echo "  upstream grasp {"
    for port in "$@"; do echo "    server 127.0.0.1:$port;"; done
    # The idle pool must hold a connection for each request in flight (the load's 64 at most):
    # past it, nginx opens and closes a connection to the replica for every request.
    echo "    keepalive 128; }"
    echo "  server { listen 127.0.0.1:$lb; client_max_body_size 64m; client_body_buffer_size 1m;"
    echo "    location / { proxy_pass http://grasp; proxy_http_version 1.1; proxy_set_header Connection \"\"; } } }"
  } >"$work/$name.conf"
  "$nginx" -c "$work/$name.conf" -p "$work/$name" &
  nginx_pids+=("$!")
  wait_for "http://127.0.0.1:$lb/health"
}
balancer one "${ports[0]}"
lb_one=$lb
balancer two "${ports[0]}" "${ports[1]}"
lb_two=$lb

# rps URL CONNECTIONS SECONDS ARGS...: requests per second of one measured run, after a warm-up.
rps() {
  local url=$1 connections=$2 secs=$3
  shift 3
  "$load" --url "$url" "$@" --connections "$connections" --requests $((4 * connections)) \
    --seconds 600 >/dev/null
  "$load" --url "$url" "$@" --connections "$connections" --seconds "$secs" --requests 100000000 |
    "$python" -c 'import json, sys; r = json.load(sys.stdin); print(r["rps"] if r["errors"] == 0 else "errors")'
}
recognize() { rps "http://127.0.0.1:$1/v1/recognize?object=apple" "$2" "$seconds" \
  --body "$photo" --content-type image/jpeg; }
# read_best PORT: affordance reads per second at the better of 32 and 64 connections (at 8, the
# extra hop's latency, not the cores, bounds the balancer).
read_best() {
  local url="http://127.0.0.1:$1/v1/objects/apple" a b
  a=$(rps "$url" 32 "$affordance_seconds")
  b=$(rps "$url" 64 "$affordance_seconds")
  [[ $a != errors && $b != errors ]] || { echo "run_replicas_bench: reads on :$1 failed" >&2; exit 1; }
  "$python" -c "print(max($a, $b))"
}
echo "replicas: 2 on $(nproc) cores, 1 inference worker each, PostgreSQL $(psql -tA "$cluster" -c 'SHOW server_version')"
# Rounds of direct, k=1 and k=2 one after another, so that a shared machine's drift between
# phases falls on every path of a round alike; each ratio is the median over the rounds.
recognitions=() reads=()
for _ in 1 2 3; do
  recognitions+=("$(recognize "${ports[0]}" 2) $(recognize "$lb_one" 2) $(recognize "$lb_two" 4)")
done
for _ in 1 2 3; do
  reads+=("$(read_best "${ports[0]}") $(read_best "$lb_one") $(read_best "$lb_two")")
done

# Where a read's CPU goes, through k=1 at 64 connections: the load generator's own figure, and the
# replica's and nginx's (master and workers) user + system ticks over the same run. All three share
# the cores, so reads through the balancer can reach at most (client + replica) / (client +
# replica + nginx) of the direct rate.
ticks() {
  local pid total=0 stat fields
  for pid in "$@"; do
    stat=$(<"/proc/$pid/stat")
    read -r -a fields <<<"${stat##*) }"
    total=$((total + fields[11] + fields[12]))
  done
  echo "$total"
}
mapfile -t nginx_one < <(pgrep -P "${nginx_pids[0]}")
nginx_one+=("${nginx_pids[0]}")
read_url="http://127.0.0.1:$lb_one/v1/objects/apple"
"$load" --url "$read_url" --connections 64 --requests 256 --seconds 600 >/dev/null
replica_before=$(ticks "${pids[0]}")
nginx_before=$(ticks "${nginx_one[@]}")
"$load" --url "$read_url" --connections 64 --seconds "$affordance_seconds" --requests 100000000 \
  >"$work/split.json"
cpu_split="$(($(ticks "${pids[0]}") - replica_before)) $(($(ticks "${nginx_one[@]}") - nginx_before)) $(getconf CLK_TCK)"

curl -sf -X PUT "http://127.0.0.1:${ports[0]}/v1/objects/bench-edit" -H 'Content-Type: application/json' \
  -d '{"counts": {"tripod": 1}}' >/dev/null
latency=$("$python" - "${ports[0]}" "${ports[1]}" "$edits" <<'PY'
import json, sys, time, urllib.request
a, b, edits = sys.argv[1], sys.argv[2], int(sys.argv[3])
samples = []
for i in range(2, edits + 2):
    body = json.dumps({"counts": {"tripod": i}}).encode()
    put = urllib.request.Request("http://127.0.0.1:%s/v1/objects/bench-edit" % a, body,
                                 {"Content-Type": "application/json"}, method="PUT")
    urllib.request.urlopen(put).read()
    start = time.monotonic()
    while True:
        with urllib.request.urlopen("http://127.0.0.1:%s/v1/objects/bench-edit" % b) as r:
            if json.load(r)["counts"].get("tripod") == i:
                break
        if time.monotonic() - start > 5:
            sys.exit("edit %d not visible on B after 5 s" % i)
    samples.append((time.monotonic() - start) * 1000)
samples.sort()
print("%.1f %.1f" % (samples[len(samples) // 2], samples[min(len(samples) - 1, int(len(samples) * 0.99))]))
PY
)

"$python" - "$latency" "${recognitions[@]}" "${reads[@]}" "$cpu_split" "$work/split.json" <<'PY'
import json, statistics, sys
p50, p99 = (float(v) for v in sys.argv[1].split())
recognitions = [[float(v) for v in r.split()] for r in sys.argv[2:5]]
rounds = [[float(v) for v in r.split()] for r in sys.argv[5:8]]
replica_ticks, nginx_ticks, hz = (int(v) for v in sys.argv[8].split())
split = json.load(open(sys.argv[9]))
def line(what, value, target, ok):
    print("  %-62s %s  (target %s)%s" % (what, value, target, "" if ok else "  NOT MET"))
print("  recognitions /s per round (direct, k=1, k=2): %s"
      % "; ".join(", ".join("%.1f" % v for v in r) for r in recognitions))
for k in (1, 2):
    ratio = statistics.median(r[k] / (k * r[0]) for r in recognitions)
    line("k=%d recognitions through nginx / %d x direct (median of rounds)" % (k, k),
         "%.2f" % ratio, ">= 0.90", ratio >= 0.9)
print("  affordance reads /s per round (direct, k=1, k=2): %s"
      % "; ".join(", ".join("%.0f" % v for v in r) for r in rounds))
for k in (1, 2):
    ratio = statistics.median(r[k] / r[0] for r in rounds)
    line("k=%d affordance reads through nginx / direct (median of rounds)" % k, "%.2f" % ratio,
         ">= 0.80", ratio >= 0.8)
if split["requests"] and split["errors"] == 0:
    per = 1e6 / hz / split["requests"]
    client, replica, nginx = (split["client_cpu_us_per_request"], replica_ticks * per,
                              nginx_ticks * per)
    print("  CPU per read through k=1 (%d reads): load generator %.0f us, replica %.0f us, "
          "nginx %.0f us;" % (split["requests"], client, replica, nginx))
    print("    on shared cores the balancer's share bounds k=1 reads at %.2f of direct"
          % ((client + replica) / (client + replica + nginx)))
line("edit on A visible on B: p50 %.1f ms, p99" % p50, "%.1f ms" % p99, "<= 1000 ms", p99 <= 1000)
PY
