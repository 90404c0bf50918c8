#!/bin/bash
# --log-format json: every line the built server writes to stderr is one JSON object with time,
# level and message; a request's line carries the X-Request-Id the client saw, its status and
# time, and an error response's message.
#
# usage: json_logs_test.sh GRASP_SERVER MODEL_DIR
# Exit 0 on success, 77 (ctest's skip) when the test model or curl is missing, 1 on failure.
set -euo pipefail

server_bin=$1
model_dir=$2
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
write_red_png "$work/red.png"

port=$(free_port)
base=http://127.0.0.1:$port
GRASP_LOG_FORMAT=json "$server_bin" --port "$port" --db "$work/affordances.db" \
  --models "$model_dir" --static "$work/no-static" 2>"$work/server.log" &
server_pid=$!
wait_until_ready "$base/health"

code=$(curl -s -o "$work/mug.json" -w '%{http_code}' -H 'X-Request-Id: lab-run-7' \
  -F "image=@$work/red.png" -F object=mug "$base/v1/recognize")
[[ $code == 200 ]] || fail "recognize answered $code"
code=$(curl -s -o /dev/null -w '%{http_code}' -H 'X-Request-Id: bad-one' \
  -X PUT -H 'Content-Type: application/json' -d '{"counts": {"no_such_grasp": 1}}' \
  "$base/v1/objects/mug")
[[ $code == 400 ]] || fail "a bad edit answered $code"
curl -s -o /dev/null "$base/v1/objects/%ff%22quoted%22" || true

stop_server

"$python" - "$work/server.log" <<'PY' || fail "the log is not one JSON object per line"
import json, sys
lines = open(sys.argv[1], encoding="utf-8").read().splitlines()
assert lines, "no log lines"
events = [json.loads(line) for line in lines]
for e in events:
    assert {"time", "level", "message"} <= e.keys(), e
    assert e["time"].endswith("Z"), e
requests = {e.get("id"): e for e in events if e["message"] == "request"}
ok = requests["lab-run-7"]
assert ok["method"] == "POST" and ok["path"] == "/v1/recognize", ok
assert ok["status"] == 200 and isinstance(ok["ms"], (int, float)) and ok["ms"] >= 0, ok
assert "error" not in ok, ok
bad = requests["bad-one"]
assert bad["status"] == 400 and "no_such_grasp" in bad["error"], bad
assert any(e["message"] == "request" and e["status"] == 400 and "quoted" in e["path"]
           and "not UTF-8" in e["error"] for e in events), "the odd path's line is missing"
assert any(e["message"].startswith("listening on") and e["threads"] >= 1 for e in events)
assert events[-1]["message"] == "stopped", events[-1]
print(f"{len(events)} JSON log lines, {len(requests)} request lines")
PY
echo "PASS"
