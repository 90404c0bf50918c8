#!/bin/bash
# Replicas of the built grasp-server on one PostgreSQL database, behind Debian's nginx as the load
# balancer, as a team runs them (README, "Beyond one machine"):
#   - an edit through replica A changes replica B's answer, within 1 s;
#   - recognitions through the balancer reach every replica and name the edited affordance;
#   - a stream of writes through the balancer, with one replica SIGKILLed mid-stream: the balancer
#     routes around it and every write it acknowledged is in the database;
#   - a p(g) set through one replica is served by the others (as a trained head is: the same
#     notification; tests/server/core/model_follower_test.cpp covers the head).
# The cluster is the one ctest's `postgres` fixture started (GRASP_TEST_POSTGRES).
#
# usage: replicas_test.sh GRASP_SERVER MODEL_DIR
# Exit 0 on success, 77 (ctest's skip) without PostgreSQL, nginx or the test model, 1 on failure.
set -euo pipefail

server_bin=$1
model_dir=$2
nginx=$(command -v nginx || echo /usr/sbin/nginx)
[[ -x $nginx ]] || { echo "SKIP: nginx is not installed (apt-get install nginx)"; exit 77; }
command -v psql >/dev/null || { echo "SKIP: psql is not installed (apt-get install postgresql)"; exit 77; }
cluster_dir=${GRASP_TEST_POSTGRES:-}
if [[ -z $cluster_dir || ! -f $cluster_dir/url ]]; then
  reason="GRASP_TEST_POSTGRES names no running cluster: run it through ctest"
  [[ -n $cluster_dir && -f $cluster_dir/skip ]] && reason=$(cat "$cluster_dir/skip")
  echo "SKIP: $reason"
  exit 77
fi
cluster=$(cat "$cluster_dir/url")

work_name=replicas
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
chmod 755 "$work"
status_of() { curl -s -o /dev/null -w '%{http_code}' "$@"; }

database="replicas_$$"
psql -q "$cluster" -c "CREATE DATABASE $database" || fail "cannot create a database on $cluster"
db="${cluster%/*}/$database"

ports=()
replica_pid=()
for i in 0 1 2; do
  ports[i]=$(free_port)
  "$server_bin" --host 127.0.0.1 --port "${ports[i]}" --db "$db" --models "$model_dir" \
    --static "$work/no-static" --threads 1 >"$work/replica$i.log" 2>&1 &
  replica_pid[i]=$!
  pids+=("$!")
done
for i in 0 1 2; do wait_for "http://127.0.0.1:${ports[i]}/health"; done

balancer=$(free_port)
mkdir -p "$work/nginx"
cat >"$work/nginx.conf" <<EOF
worker_processes 1;
daemon off;
pid $work/nginx/nginx.pid;
error_log $work/nginx.log warn;
events { worker_connections 256; }
http {
  access_log off;
  client_body_temp_path $work/nginx/body;
  proxy_temp_path $work/nginx/proxy;
  fastcgi_temp_path $work/nginx/fastcgi;
  uwsgi_temp_path $work/nginx/uwsgi;
  scgi_temp_path $work/nginx/scgi;
  upstream grasp {
    server 127.0.0.1:${ports[0]} max_fails=1 fail_timeout=10s;
    server 127.0.0.1:${ports[1]} max_fails=1 fail_timeout=10s;
    server 127.0.0.1:${ports[2]} max_fails=1 fail_timeout=10s;
    keepalive 16;
  }
  server {
    listen 127.0.0.1:$balancer;
    client_max_body_size 64m;
    location / {
      proxy_pass http://grasp;
      proxy_http_version 1.1;
      proxy_set_header Connection "";
      proxy_next_upstream error timeout http_502 http_503;
      proxy_connect_timeout 2s;
    }
  }
}
EOF
"$nginx" -c "$work/nginx.conf" -p "$work/nginx" >"$work/nginx-stdout.log" 2>&1 &
term_pids+=("$!")
wait_for "http://127.0.0.1:$balancer/health"

a=http://127.0.0.1:${ports[0]}
b=http://127.0.0.1:${ports[1]}
lb=http://127.0.0.1:$balancer

echo "== an edit through A changes B's answer within 1 s"
curl -sf -X PUT "$a/v1/objects/widget" -H 'Content-Type: application/json' \
  -d '{"counts": {"tripod": 3, "medium_wrap": 1}}' >/dev/null || fail "PUT through A"
"$python" - "$b" <<'PY' || fail "B did not see A's edit within 1 s"
import json, sys, time, urllib.request
start = time.monotonic()
while time.monotonic() - start < 1.0:
    with urllib.request.urlopen(sys.argv[1] + "/v1/objects/widget") as r:
        counts = json.load(r).get("counts", {})
    if counts.get("tripod") == 3:
        print("B saw it after %.0f ms" % ((time.monotonic() - start) * 1000))
        sys.exit(0)
    time.sleep(0.01)
sys.exit(1)
PY
# A second edit, B must not answer from what it cached of the first.
curl -sf -X PUT "$a/v1/objects/widget" -H 'Content-Type: application/json' \
  -d '{"counts": {"power_sphere": 5}}' >/dev/null || fail "second PUT through A"
sleep 0.2
[[ $(curl -sf "$b/v1/objects/widget" | "$python" -c 'import json,sys; print(json.load(sys.stdin)["counts"])') \
  == "{'power_sphere': 5.0}" ]] || fail "B still answers A's first edit"

echo "== a prior set through A is served by B within 1 s"
curl -sf -X PUT "$a/v1/models/prior" -H 'Content-Type: application/json' \
  -d '{"prior": {"lateral_tripod": 0.1, "medium_wrap": 0.2, "power_sphere": 0.3, "prismatic_2_finger": 0.4}}' \
  >/dev/null || fail "PUT prior through A"
"$python" - "$b" <<'PY' || fail "B did not serve A's prior within 1 s"
import json, sys, time, urllib.request
start = time.monotonic()
while time.monotonic() - start < 1.0:
    with urllib.request.urlopen(sys.argv[1] + "/v1/models/prior") as r:
        prior = json.load(r)
    if prior["source"] == "explicit" and abs(prior["prior"]["prismatic_2_finger"] - 0.4) < 1e-9:
        print("B served it after %.0f ms" % ((time.monotonic() - start) * 1000))
        sys.exit(0)
    time.sleep(0.02)
sys.exit("B's prior: %r" % (prior,))
PY
curl -sf -X DELETE "$a/v1/models/prior" >/dev/null || fail "DELETE prior through A"

echo "== recognitions through the balancer reach the replicas and use the shared affordance"
"$python" - "$lb" "${ports[@]}" <<'PY' || fail "recognitions through the balancer"
import base64, json, struct, sys, urllib.request, zlib
lb = sys.argv[1]
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
rows = b"".join(b"\x00" + b"\xff\x00\x00" * 32 for _ in range(32))
png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 32, 32, 8, 2, 0, 0, 0))
       + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
body = json.dumps({"image": base64.b64encode(png).decode(), "object": "widget"}).encode()
for _ in range(12):
    req = urllib.request.Request(lb + "/v1/recognize", body, {"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=10) as r:
        answer = json.load(r)
    affordance = answer["affordance"]
    top = max(affordance, key=affordance.get) if isinstance(affordance, dict) else None
    if top != "power_sphere":
        sys.exit("affordance through the balancer: %r" % (affordance,))
print("12 recognitions through the balancer, each with widget's shared affordance")
PY

echo "== SIGKILL one replica during a stream of writes through the balancer"
cat >"$work/client.py" <<'PY'
import http.client, json, sys
base, limit, out = sys.argv[1], int(sys.argv[2]), sys.argv[3]
host, port = base.split("//")[1].split(":")
failed = 0
with open(out, "a", buffering=1) as acked:
    for i in range(limit):
        try:
            c = http.client.HTTPConnection(host, int(port), timeout=10)
            if i % 2 == 0:
                c.request("POST", "/v1/objects/stream/observations",
                          json.dumps({"grasp": "tripod", "count": 1}),
                          {"Content-Type": "application/json"})
                kind = "obs"
            else:
                c.request("PUT", "/v1/objects/put-%d" % i,
                          json.dumps({"counts": {"medium_wrap": i}}),
                          {"Content-Type": "application/json"})
                kind = "put"
            r = c.getresponse()
            r.read()
            if r.status in (200, 201):
                acked.write("%s %d\n" % (kind, i))
            else:
                failed += 1  # the write was cut by the kill: not acknowledged, may be retried
            c.close()
        except (OSError, http.client.HTTPException):
            failed += 1
print("%d writes, %d not acknowledged" % (limit, failed))
if failed > limit // 10:
    sys.exit("the balancer did not route around the killed replica")
PY
touch "$work/acked"
"$python" "$work/client.py" "$lb" 600 "$work/acked" >"$work/client.out" 2>&1 &
client=$!
pids+=("$client")
for _ in $(seq 1 600); do
  (( $(wc -l <"$work/acked") >= 100 )) && break
  sleep 0.05
done
kill -KILL "${replica_pid[2]}"
wait "$client" || { cat "$work/client.out"; fail "the client through the balancer"; }
cat "$work/client.out"
"$python" - "$b" "$work/acked" <<'PY' || fail "an acknowledged write is missing"
import json, sys, urllib.request
base, path = sys.argv[1], sys.argv[2]
lines = [l.split() for l in open(path)]
observed = sum(1 for kind, _ in lines if kind == "obs")
puts = [int(i) for kind, i in lines if kind == "put"]
def get(name):
    with urllib.request.urlopen(base + "/v1/objects/" + name) as r:
        return json.load(r)
if get("stream")["counts"].get("tripod", 0) < observed:
    sys.exit("stream lost acknowledged observations")
for i in puts:
    if get("put-%d" % i)["counts"].get("medium_wrap") != i:
        sys.exit("put-%d lost its counts" % i)
print("%d observations and %d PUTs acknowledged, all present on B" % (observed, len(puts)))
PY
echo "PASS"
