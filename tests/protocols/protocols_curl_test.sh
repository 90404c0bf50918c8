#!/bin/bash
# The README's curl examples for /openapi.json, the Open Inference Protocol and /ls, against the
# built binary started as a user starts it.
#
# usage: protocols_curl_test.sh GRASP_SERVER MODEL_DIR
# Exit 0 on success, 77 (ctest's skip) without the test model or curl, 1 on failure.
set -euo pipefail

server_bin=$1
model_dir=$2
# shellcheck source=../e2e/lib.sh
source "$(dirname "$0")/../e2e/lib.sh"
write_red_png "$work/photo.png"

port=$(free_port)
base=http://127.0.0.1:$port
"$server_bin" --host 127.0.0.1 --port "$port" --db "$work/db.sqlite" --models "$model_dir" \
  --static "$work/no-static" --threads 2 --label-studio-basic-auth ls:secret \
  >>"$work/server.log" 2>&1 &
server_pid=$!
wait_until_ready "$base/v2/health/ready"

echo "== GET /openapi.json"
curl -sf "$base/openapi.json" -o "$work/openapi.json" || fail "openapi.json"
[[ $(json "$work/openapi.json" '"/v2/models/{name}/infer" in j["paths"] and j["openapi"]') == 3.0.3 ]] \
  || fail "openapi.json lacks the infer path"
echo "== one version everywhere: the CLI, /openapi.json and GET /v2"
version=$("$server_bin" version | awk '{print $2}')
[[ -n $version && $(json "$work/openapi.json" 'j["info"]["version"]') == "$version" ]] \
  || fail "openapi.json's version is not $version"
curl -sf "$base/v2" -o "$work/v2.json" || fail "GET /v2"
[[ $(json "$work/v2.json" 'j["version"]') == "$version" ]] || fail "GET /v2's version is not $version"

cd "$work"
img=photo.png
M=$base/v2/models/colour-test-model
echo "== OIP JSON with classification"
curl -sf $M/infer -H 'Content-Type: application/json' -d '{"inputs": [
  {"name": "IMAGE", "shape": [1], "datatype": "BYTES", "data": ["'"$(base64 -w0 $img)"'"]},
  {"name": "OBJECT", "shape": [1], "datatype": "BYTES", "data": ["mug"]}],
 "outputs": [{"name": "FUSED", "parameters": {"classification": 2}}]}' -o top2.json \
  || fail "JSON infer"
[[ $(json top2.json 'j["outputs"][0]["data"][0]') == 1:0:medium_wrap ]] || fail "top2: $(cat top2.json)"

echo "== OIP binary data extension"
size=$(stat -c%s $img)
header='{"inputs":[{"name":"IMAGE","shape":[1],"datatype":"BYTES","parameters":{"binary_data_size":'$((size + 4))'}},{"name":"OBJECT","shape":[1],"datatype":"BYTES","data":["mug"]}]}'
{ printf '%s' "$header"
  printf "$(printf '\\x%02x\\x%02x\\x%02x\\x%02x' $((size & 255)) $((size >> 8 & 255)) $((size >> 16 & 255)) $((size >> 24 & 255)))"
  cat $img; } > body.bin
curl -sf $M/infer -H 'Content-Type: application/octet-stream' \
  -H "Inference-Header-Content-Length: ${#header}" --data-binary @body.bin -o binary.json \
  || fail "binary infer"
[[ $(json binary.json '[o["name"] for o in j["outputs"]]') == "['FUSED', 'CLASSIFIER', 'AFFORDANCE']" ]] \
  || fail "binary: $(cat binary.json)"
code=$(curl -s -o bad.json -w '%{http_code}' $M/infer -H 'Content-Type: application/octet-stream' \
  -H "Inference-Header-Content-Length: 5" --data-binary @body.bin)
[[ $code == 400 && $(json bad.json 'type(j["error"]).__name__') == str ]] || fail "bad header: $code"
code=$(curl -s -o other.json -w '%{http_code}' $base/v2/models/other)
[[ $code == 404 ]] || fail "unknown model answered $code"
echo "== OIP by version, as tritonclient asks with model_version=\"1\""
[[ $(curl -s -o /dev/null -w '%{http_code}' $M/versions/1/ready) == 200 ]] || fail "version 1 ready"
curl -sf $M/versions/1/infer -H 'Content-Type: application/json' -d '{"inputs": [
  {"name": "IMAGE", "shape": [1], "datatype": "BYTES", "data": ["'"$(base64 -w0 $img)"'"]}]}' \
  -o versioned.json || fail "infer by version"
[[ $(json versioned.json 'j["model_version"]') == 1 ]] || fail "versioned: $(cat versioned.json)"
code=$(curl -s -o v2.json -w '%{http_code}' $M/versions/2)
[[ $code == 404 && $(json v2.json 'j["error"]') == *"serves version 1"* ]] || fail "version 2: $code"

echo "== Label Studio setup and predict (data: URL)"
curl -sf -u ls:secret -X POST $base/ls/setup -H 'Content-Type: application/json' -d '{}' -o setup.json \
  || fail "ls setup"
[[ $(json setup.json 'j["model_version"].startswith("colour-test-model@") and "-r" in j["model_version"]') == True ]] || fail "setup"
[[ $(curl -s -o /dev/null -w '%{http_code}' -X POST $base/ls/setup -d '{}') == 401 ]] || fail "no auth"
curl -sf -u ls:secret $base/ls/predict -H 'Content-Type: application/json' \
  -d '{"tasks": [{"id": 1, "data": {"image": "data:image/png;base64,'"$(base64 -w0 $img)"'", "object": "mug"}}]}' \
  -o predict.json || fail "ls predict"
[[ $(json predict.json 'j["results"][0]["result"][0]["value"]["choices"][0]') == medium_wrap ]] \
  || fail "predict: $(cat predict.json)"
echo "== Label Studio root, webhook and train"
[[ $(curl -s -o root.json -w '%{http_code}' $base/ls/) == 200 && $(json root.json 'j["status"]') == UP ]] \
  || fail "ls root: $(cat root.json)"
code=$(curl -s -o deleted.json -w '%{http_code}' -u ls:secret $base/ls/webhook \
  -H 'Content-Type: application/json' -d '{"action": "ANNOTATIONS_DELETED", "annotations": [{"id": 41}]}')
[[ $code == 200 && $(json deleted.json 'j["status"]') == unchanged ]] || fail "webhook: $code"
code=$(curl -s -o train.json -w '%{http_code}' -u ls:secret -X POST $base/ls/train \
  -H 'Content-Type: application/json' -d '{}')
[[ $code == 201 && $(json train.json 'j["status"]') == ok ]] || fail "train: $code $(cat train.json)"
stop_server
echo "PASS"
