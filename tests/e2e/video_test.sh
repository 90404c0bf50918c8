#!/usr/bin/env bash
# A video as a user sends it to the built binary, with the default MediaPipe model: the one-shot
# `grasp-server recognize VIDEO` prints the segments, the server answers POST /v1/recognize/video
# (JSON and NDJSON), and refuses a photo sent as a video and a clip over --max-video-frames.
# Usage: video_test.sh GRASP_SERVER MAKE_TEST_VIDEO MODELS_DIR SHARED_DIR
set -euo pipefail
server_bin="$1"
make_video="$2"
model_dir="$3/default"
photo="$4/data/images/apple_grasp.jpg"
[[ -f $photo ]] || { echo "SKIP: no shared photo $photo"; exit 77; }
source "$(dirname "$0")/lib.sh"

"$make_video" "$work/clip.avi" "$photo" 20 || fail "could not write the test clip"

# The one-shot command: one segment line, then the summary with the network runs.
"$server_bin" recognize "$work/clip.avi" --object apple --models "$model_dir" --db "$work/a.db" \
  >"$work/cli.txt" 2>"$work/cli.err" || { cat "$work/cli.err"; fail "recognize VIDEO failed"; }
cat "$work/cli.txt"
[[ $(grep -c '  frames ' "$work/cli.txt") == 1 ]] || fail "expected one segment line"
grep -q '1 segments over 20 frames' "$work/cli.txt" || fail "no summary line"
grep -q 'apple' "$work/cli.txt" || fail "the segment does not name the object"

port=$(free_port)
mkdir "$work/tmp"
TMPDIR="$work/tmp" "$server_bin" --port "$port" --models "$model_dir" --db "$work/b.db" --threads 1 \
  --max-video-frames 30 >"$work/server.log" 2>&1 &
server_pid=$!
base="http://127.0.0.1:$port"
wait_until_ready "$base/health"

status=$(curl -s -o "$work/answer.json" -w '%{http_code}' -F video=@"$work/clip.avi" \
  -F object=apple "$base/v1/recognize/video")
[[ $status == 200 ]] || fail "POST /v1/recognize/video answered $status: $(cat "$work/answer.json")"
[[ $(json "$work/answer.json" 'len(j["frames"])') == 20 ]] || fail "not 20 frames"
[[ $(json "$work/answer.json" 'len(j["segments"])') == 1 ]] || fail "not one segment"
[[ $(json "$work/answer.json" 'sum(f["network_runs"]["palm_detector"] for f in j["frames"][1:])') == 0 ]] ||
  fail "the palm search ran on tracked frames"

# The raw body with a video Content-Type, streamed as NDJSON: header, 20 frames, segments.
curl -s -H 'Content-Type: video/x-msvideo' -H 'Accept: application/x-ndjson' \
  --data-binary @"$work/clip.avi" "$base/v1/recognize/video?fps=10" >"$work/answer.ndjson"
[[ $(wc -l <"$work/answer.ndjson") == $((1 + 7 + 1)) ]] || fail "expected 9 NDJSON lines (7 frames at 10 fps)"
tail -n 1 "$work/answer.ndjson" | grep -q '"type":"segments"' || fail "no segments line"

# A photo is not a video; 40 frames are over --max-video-frames 30.
status=$(curl -s -o "$work/err.json" -w '%{http_code}' -H 'Content-Type: video/mp4' \
  --data-binary @"$photo" "$base/v1/recognize/video")
[[ $status == 415 ]] || fail "a photo as a video answered $status"
[[ $(json "$work/err.json" 'j["error"]["code"]') == unsupported_media_type ]] || fail "not the error shape"
"$make_video" "$work/long.avi" "$photo" 40
status=$(curl -s -o "$work/err.json" -w '%{http_code}' -F video=@"$work/long.avi" "$base/v1/recognize/video")
[[ $status == 413 ]] || fail "40 frames over the limit answered $status"
grep -q -- '--max-video-frames' "$work/err.json" || fail "the 413 does not name the flag"
# The requests left nothing in the server's temporary folder.
[[ -z $(ls -A "$work/tmp") ]] || fail "temporary files left behind: $(ls "$work/tmp")"

stop_server
echo "PASS"
