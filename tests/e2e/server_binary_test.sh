#!/bin/bash
# The built grasp-server as a user runs it: serve on a free port of 127.0.0.1, answer curl,
# take an edit, stop on SIGTERM, start again and still have the edit; then the one-shot
# commands (health, recognize, import-csv, export-csv).
#
# usage: server_binary_test.sh GRASP_SERVER MODEL_DIR
# Exit 0 on success, 77 (ctest's skip) when the test model or curl is missing, 1 on failure.
set -euo pipefail

server_bin=$1
model_dir=$2
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
write_red_png "$work/red.png"

db=$work/data/affordances.db
port=
base=

start_server() {
  port=$(free_port)
  base=http://127.0.0.1:$port
  "$server_bin" --host 127.0.0.1 --port "$port" --db "$db" --models "$model_dir" \
    --static "$work/no-static" --threads 2 >>"$work/server.log" 2>&1 &
  server_pid=$!
  wait_until_ready "$base/health"
}

echo "== serve"
start_server
curl -sf "$base/health" -o "$work/health.json" || fail "GET /health"
[[ $(json "$work/health.json" 'j["status"]') == ok ]] || fail "health is not ok"

echo "== grasp-server health: what a container's health check runs"
"$server_bin" health --port "$port" >"$work/probe.out" || fail "health probe: $(cat "$work/probe.out")"
grep -q "/health: 200" "$work/probe.out" || fail "probe output: $(cat "$work/probe.out")"
GRASP_HOST=0.0.0.0 GRASP_PORT=$port "$server_bin" health >/dev/null \
  || fail "the probe does not ask loopback for a wildcard listen address"

echo "== the warm-up recognized one image per worker (2) before the server said it was ready"
warmed=$(curl -sf "$base/metrics" | awk '$1 == "grasp_inference_completed_total" {print $2}')
[[ $warmed == 2 ]] || fail "grasp_inference_completed_total at start is '$warmed', not 2"

echo "== curl -F image=@red.png -F object=mug $base/v1/recognize"
code=$(curl -s -o "$work/mug.json" -w '%{http_code}' -F "image=@$work/red.png" -F object=mug \
  "$base/v1/recognize")
[[ $code == 200 ]] || fail "recognize answered $code: $(cat "$work/mug.json")"
[[ $(json "$work/mug.json" 'j["object"]["known"]') == True ]] || fail "mug is not a known object"
[[ $(json "$work/mug.json" 'sorted(j["fused"]) == sorted(j["classifier"]) == sorted(j["affordance"]) == sorted(j["prior"])') == True ]] \
  || fail "the distributions do not share the model's labels"
[[ $(json "$work/mug.json" 'abs(sum(j["fused"].values()) - 1) < 1e-9') == True ]] \
  || fail "fused does not sum to 1"
[[ $(json "$work/mug.json" 'j["grasp"] == max(j["fused"], key=j["fused"].get)') == True ]] \
  || fail "grasp is not the argmax of fused"
[[ $(json "$work/mug.json" 'j["model"]["name"]') == colour-test-model ]] || fail "model name"

echo "== a bad upload is a 4xx with the error shape, and the server stays up"
code=$(curl -s -o "$work/bad.json" -w '%{http_code}' -F "image=@$work/server.log" \
  "$base/v1/recognize")
[[ $code == 415 || $code == 400 ]] || fail "a text upload answered $code"
[[ $(json "$work/bad.json" 'sorted(j["error"])') == "['code', 'message', 'status']" ]] \
  || fail "error shape: $(cat "$work/bad.json")"

echo "== edit: PUT /v1/objects/teapot"
code=$(curl -s -o "$work/teapot.json" -w '%{http_code}' -X PUT -H 'Content-Type: application/json' \
  -d '{"counts": {"lateral_tripod": 2}, "aliases": ["brown betty"]}' "$base/v1/objects/teapot")
[[ $code == 201 ]] || fail "PUT answered $code: $(cat "$work/teapot.json")"

curl -s -D "$work/headers.txt" -o /dev/null -X PUT -H 'Content-Type: application/json' \
  -d '{"counts": {"tripod": 1}}' "$base/v1/objects/spray%20gun"
grep -qi '^Location: /v1/objects/spray%20gun' "$work/headers.txt" \
  || fail "Location is not percent-encoded: $(cat "$work/headers.txt")"

echo "== SIGTERM"
stop_server
grep -q "received SIGTERM" "$work/server.log" || fail "the log does not show the signal"

echo "== the probe says 1 when nothing answers"
status=0
"$server_bin" health --port "$port" >"$work/probe.out" || status=$?
[[ $status == 1 ]] && grep -q "no answer" "$work/probe.out" \
  || fail "probe of a stopped server: status $status, $(cat "$work/probe.out")"

echo "== restart: the edit persisted"
start_server
curl -sf "$base/v1/objects/brown%20betty" -o "$work/teapot-again.json" || fail "teapot is gone"
[[ $(json "$work/teapot-again.json" 'j["name"] == "teapot" and j["counts"] == {"lateral_tripod": 2}') == True ]] \
  || fail "teapot changed: $(cat "$work/teapot-again.json")"
curl -sf -F "image=@$work/red.png" -F object=teapot "$base/v1/recognize" -o "$work/teapot-rec.json" \
  || fail "recognize teapot"
[[ $(json "$work/teapot-rec.json" 'j["grasp"] == "lateral_tripod" and j["fused"]["lateral_tripod"] == 1') == True ]] \
  || fail "the edit did not reach recognize: $(cat "$work/teapot-rec.json")"
stop_server

echo "== one-shot: grasp-server recognize IMAGE --object mug"
"$server_bin" recognize "$work/red.png" --object mug --models "$model_dir" --db "$db" \
  >"$work/oneshot.json" 2>"$work/oneshot.err" || fail "recognize failed: $(cat "$work/oneshot.err")"
"$python" - "$work/mug.json" "$work/oneshot.json" <<'EOF' || fail "one-shot output differs from HTTP"
import json, sys
http, oneshot = (json.load(open(p)) for p in sys.argv[1:])
assert sorted(http) == sorted(oneshot), (sorted(http), sorted(oneshot))
for key in ("fused", "classifier", "affordance", "prior"):
    for label, p in http[key].items():
        assert abs(p - oneshot[key][label]) < 1e-9, (key, label)
assert http["grasp"] == oneshot["grasp"] and http["object"] == oneshot["object"]
EOF

status=0
"$server_bin" recognize "$work/red.png" --fps 3 --models "$model_dir" --db "$db" \
  >/dev/null 2>"$work/fps.err" || status=$?
[[ $status == 2 ]] && grep -q -- "--fps is for a video" "$work/fps.err" \
  || fail "--fps on an image exited $status: $(cat "$work/fps.err")"

echo "== export-csv and import-csv"
"$server_bin" export-csv "$work/export.csv" --db "$db" || fail "export-csv to a file"
head -1 "$work/export.csv" | grep -q ',teapot' || fail "the export lacks teapot"
"$server_bin" export-csv --db "$db" --affordance uniform >"$work/uniform.csv" || fail "export to stdout"
grep -q '^lateral_tripod' "$work/uniform.csv" || fail "the uniform export lacks a row"
printf ',Whisk,Mug\nMediumWrap,1,0.5\nTripod,0,0.5\n' >"$work/import.csv"
"$server_bin" import-csv "$work/import.csv" --db "$db" >"$work/import.out" || fail "import-csv"
grep -q "imported 2 objects" "$work/import.out" || fail "import summary: $(cat "$work/import.out")"
"$server_bin" export-csv --db "$db" | head -1 | grep -q ',Whisk' || fail "the import is not exported"
"$server_bin" import-csv "$work/import.csv" --replace --db "$db" >/dev/null || fail "import --replace"
[[ $("$server_bin" export-csv --db "$db" | head -1) == ",mug,Whisk" ]] || fail "--replace kept others"
printf ',Whisk\nwaving,1\n' >"$work/bad.csv"
status=0
"$server_bin" import-csv "$work/bad.csv" --db "$db" 2>"$work/bad.err" || status=$?
[[ $status == 2 ]] || fail "a bad CSV exited with $status"
grep -q "CSV line 2" "$work/bad.err" || fail "the error does not name the line: $(cat "$work/bad.err")"
[[ $("$server_bin" export-csv --db "$db" | head -1) == ",mug,Whisk" ]] || fail "a failed import changed the database"
# The task layout: imported with its tasks counted, exported with them (--layout tasks).
printf ',Whisk,Whisk\ntask,,stir\nMediumWrap,1,0\nTripod,0,1\n' >"$work/tasks.csv"
"$server_bin" import-csv "$work/tasks.csv" --db "$db" >"$work/tasks.out" || fail "import the task layout"
grep -q "imported 1 objects and 1 tasks" "$work/tasks.out" || fail "task import summary: $(cat "$work/tasks.out")"
"$server_bin" export-csv --db "$db" --layout tasks | sed -n 2p | grep -q ',stir' \
  || fail "the task export lacks the task: $("$server_bin" export-csv --db "$db" --layout tasks)"

echo "== a model that cannot load: the server exits 1, never hangs"
for _ in 1 2 3 4 5; do
  status=0
  timeout 20 "$server_bin" --port 0 --db "$db" --models "$work/no-model" --static "$work/no-static" \
    >"$work/nomodel.log" 2>&1 || status=$?
  [[ $status == 1 ]] || fail "a missing model exited with $status (124: it hung)"
done
grep -q "cannot load the model" "$work/nomodel.log" || fail "no reason logged: $(cat "$work/nomodel.log")"

echo "== a bad flag exits 2 with a message"
status=0
"$server_bin" --port http 2>"$work/flag.err" || status=$?
[[ $status == 2 ]] && grep -q -- "--port" "$work/flag.err" || fail "bad --port: status $status"

echo "PASS"
