# shellcheck shell=bash disable=SC2154  # model_dir and server_bin are the sourcing test's
# Shared by the shell tests that run the built grasp-server as a user runs it. Source it after
# setting server_bin and model_dir (and work_name, for a clearer temporary folder); it checks what
# the tests need (exit 77, ctest's skip, when the test model or curl is missing) and makes $work.
# On exit it stops what the test started and removes $work: every pid in term_pids by SIGTERM
# (nginx's master stops its workers on it; SIGKILLed, it would leave them running), then
# $server_pid and every pid in pids by SIGKILL.
python=/usr/bin/python3

[[ -f $model_dir/model.json ]] || { echo "SKIP: no test model in $model_dir"; exit 77; }
command -v curl >/dev/null || { echo "SKIP: curl is not installed"; exit 77; }

work=$(mktemp -d "${TMPDIR:-/tmp}/grasp-${work_name:-e2e}.XXXXXX")
server_pid=
pids=()
term_pids=()
cleanup() {
  for pid in "${term_pids[@]}"; do
    kill -TERM "$pid" 2>/dev/null || true
    wait "$pid" 2>/dev/null || true
  done
  for pid in $server_pid "${pids[@]}"; do
    if kill -0 "$pid" 2>/dev/null; then kill -KILL "$pid" 2>/dev/null || true; fi
    wait "$pid" 2>/dev/null || true
  done
  rm -rf "$work"
}
trap cleanup EXIT

# Says why, with the end of every log in $work (the server's, the replicas', nginx's), and exits 1.
fail() {
  echo "FAIL: $*" >&2
  for log in "$work"/*.log; do
    [[ -f $log ]] && { echo "--- ${log##*/} (last 40 lines) ---" >&2; tail -n 40 "$log" >&2; }
  done
  exit 1
}

# Waits up to SECONDS (10) for URL to answer 200, failing at once if $server_pid exits meanwhile.
wait_until_ready() {
  for _ in $(seq 1 $((${2:-10} * 20))); do
    kill -0 "$server_pid" 2>/dev/null || fail "the server exited while starting"
    [[ $(curl -s -o /dev/null -w '%{http_code}' "$1") == 200 ]] && return 0
    sleep 0.05
  done
  fail "$1 did not answer 200 within ${2:-10} s"
}

# Waits up to SECONDS (20) for URL to answer 200, whoever serves it.
wait_for() {
  for _ in $(seq 1 $((${2:-20} * 20))); do
    [[ $(curl -s -o /dev/null -w '%{http_code}' "$1") == 200 ]] && return 0
    sleep 0.05
  done
  fail "$1 did not answer 200 within ${2:-20} s"
}

# Stops $server_pid with SIGTERM and requires exit 0 within 10 s: the drain's contract, and in
# the sanitized build the check that the server ended without a report (leaks are found at exit).
stop_server() {
  kill -TERM "$server_pid"
  for _ in $(seq 1 200); do
    if ! kill -0 "$server_pid" 2>/dev/null; then
      local status=0
      wait "$server_pid" || status=$?
      server_pid=
      [[ $status == 0 ]] || fail "the server exited with status $status on SIGTERM"
      return 0
    fi
    sleep 0.05
  done
  fail "the server did not stop within 10 s of SIGTERM"
}

# Evaluates a Python expression over the JSON in file $1 (bound to j); prints the result.
json() { "$python" -c "import json, sys; j = json.load(open(sys.argv[1])); print($2)" "$1"; }

free_port() {
  "$python" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# write_red_png FILE: a 32x32 solid red PNG, written with the standard library only.
write_red_png() {
  "$python" - "$1" <<'PY'
import struct, sys, zlib
def chunk(kind, data):
    return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
rows = b"".join(b"\x00" + b"\xff\x00\x00" * 32 for _ in range(32))
png = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 32, 32, 8, 2, 0, 0, 0))
       + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))
open(sys.argv[1], "wb").write(png)
PY
}
