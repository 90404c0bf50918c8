#!/bin/bash
# Crash safety of the built grasp-server: a client streams affordance writes (POST observations
# and PUT objects) and logs each one the server acknowledged; the server is killed with SIGKILL
# mid-stream; then the database must pass PRAGMA integrity_check (before and after a restart)
# and every acknowledged write must be there. Then the same for a graceful drain: SIGTERM
# during the stream, after which requests in flight were answered and the server exits 0.
#
# usage: crash_test.sh GRASP_SERVER MODEL_DIR
# Exit 0 on success, 77 (ctest's skip) without the test model, 1 on failure.
set -euo pipefail

server_bin=$1
model_dir=$2
work_name=crash
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
client_pid=

db=$work/data/affordances.db
port=$(free_port)

start_server() {
  "$server_bin" --host 127.0.0.1 --port "$port" --db "$db" --models "$model_dir" \
    --static "$work/no-static" --threads 2 --drain-seconds 5 >>"$work/server.log" 2>&1 &
  server_pid=$!
  wait_until_ready "http://127.0.0.1:$port/health" 30
}

# The client: at most LIMIT writes with PREFIX, one connection each; every acknowledged write is
# appended (and flushed) to OUT. It stops by itself at the first refused connection, or, with
# "killed", at an answer cut short: a SIGKILL can land between an answer's header and its body.
# A drain must finish every answer it starts, so without "killed" a cut answer is a failure.
# usage: client.py PORT PREFIX LIMIT OUT [killed]
cat >"$work/client.py" <<'PY'
import http.client, json, sys
port, prefix, limit, out = int(sys.argv[1]), sys.argv[2], int(sys.argv[3]), sys.argv[4]
killed = sys.argv[5:] == ["killed"]
with open(out, "a", buffering=1) as acked:
    for i in range(limit):
        try:
            c = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
            if i % 2 == 0:
                body = json.dumps({"grasp": "tripod", "count": 1})
                c.request("POST", "/v1/objects/%s-stream/observations" % prefix, body,
                          {"Content-Type": "application/json"})
                kind = "obs"
            else:
                body = json.dumps({"counts": {"medium_wrap": i}})
                c.request("PUT", "/v1/objects/%s-%d" % (prefix, i), body,
                          {"Content-Type": "application/json"})
                kind = "put"
            r = c.getresponse()
            r.read()
            if r.status in (200, 201):
                acked.write("%s %d\n" % (kind, i))
            elif r.status == 503:
                acked.write("refused %d\n" % i)
            else:
                sys.exit("unexpected status %d" % r.status)
            c.close()
        except (ConnectionError, OSError):
            break
        except http.client.HTTPException as e:
            if not killed:
                sys.exit("an answer was cut short: %r" % e)
            break
PY

# PRAGMA integrity_check through Python's sqlite3 module (no sqlite3 CLI needed).
integrity() {
  "$python" -c "import sqlite3, sys; print(sqlite3.connect(sys.argv[1]).execute('PRAGMA integrity_check').fetchone()[0])" "$db"
}

# Every acknowledged write of prefix $1 is in the database the running server serves.
check_acknowledged() {
  "$python" - "$port" "$1" "$work/acked-$1" <<'PY' || fail "an acknowledged write of $1 is missing"
import json, sys, urllib.request, urllib.error
port, prefix, path = sys.argv[1], sys.argv[2], sys.argv[3]
lines = [l.split() for l in open(path)]
observed = sum(1 for kind, _ in lines if kind == "obs")
puts = [int(i) for kind, i in lines if kind == "put"]
def get(name):
    with urllib.request.urlopen("http://127.0.0.1:%s/v1/objects/%s" % (port, name)) as r:
        return json.load(r)
if observed:
    counts = get(prefix + "-stream")["counts"]
    # Unacknowledged writes may have committed too (the kill came before the answer went out).
    if counts.get("tripod", 0) < observed:
        sys.exit("stream has %s tripod, %d acknowledged" % (counts.get("tripod"), observed))
for i in puts:
    if get("%s-%d" % (prefix, i))["counts"].get("medium_wrap") != i:
        sys.exit("%s-%d lost its counts" % (prefix, i))
print("%s: %d observations and %d PUTs acknowledged, all present" % (prefix, observed, len(puts)))
PY
}

echo "== SIGKILL during a stream of writes"
start_server
touch "$work/acked-kill"
"$python" "$work/client.py" "$port" kill 20000 "$work/acked-kill" killed &
client_pid=$!
pids+=("$client_pid")
# Kill once at least 100 writes were acknowledged (or after 30 s: each write waits for fsync,
# which a busy disk makes slow).
for _ in $(seq 1 600); do
  (( $(wc -l <"$work/acked-kill") >= 100 )) && break
  sleep 0.05
done
kill -KILL "$server_pid"
wait "$server_pid" 2>/dev/null || true
server_pid=
wait "$client_pid" || fail "the client saw an unexpected answer"
client_pid=
(( $(wc -l <"$work/acked-kill") >= 10 )) || fail "fewer than 10 writes acknowledged before the kill"
[[ $(integrity) == ok ]] || fail "integrity_check after SIGKILL: $(integrity)"
start_server
[[ $(integrity) == ok ]] || fail "integrity_check after restart: $(integrity)"
check_acknowledged kill

echo "== SIGTERM during a stream of writes: drained, exit 0"
touch "$work/acked-term"
"$python" "$work/client.py" "$port" term 20000 "$work/acked-term" &
client_pid=$!
pids+=("$client_pid")
for _ in $(seq 1 200); do
  (( $(wc -l <"$work/acked-term") >= 50 )) && break
  sleep 0.05
done
kill -TERM "$server_pid"
status=0
wait "$server_pid" || status=$?
server_pid=
[[ $status == 0 ]] || fail "the server exited with status $status on SIGTERM"
wait "$client_pid" || fail "the client saw an unexpected answer during the drain"
client_pid=
grep -q "draining" "$work/server.log" || fail "the log does not say it drained"
[[ $(integrity) == ok ]] || fail "integrity_check after SIGTERM: $(integrity)"
start_server
check_acknowledged term
echo "PASS"
