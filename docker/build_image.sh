#!/usr/bin/env bash
# `make image`: builds docker/Dockerfile with podman and smoke-tests the image as a user runs it.
#
#   1. podman, runc and debootstrap from Debian's archive when missing (as root);
#   2. the base: $BASE if set, else debian:bookworm-slim if present, else one made here from the
#      Debian archive (docker/make_base.sh);
#   3. the build, timed, with the host's CA bundle as a build secret (never in a layer);
#   4. the image run on a free port of 127.0.0.1 with a data volume: /health, the health check,
#      a recognition of a real photo, an edit; a restart that keeps the edit; SIGTERM that drains
#      and exits 0; not root; no missing shared library. Then its size.
#
# Usage: docker/build_image.sh [IMAGE]        (default grasp-server:VERSION, also tagged :latest)
# Exit 0 when all held, 77 when podman cannot be installed or run here, 1 on a failure.
set -euo pipefail

cd "$(dirname "${BASH_SOURCE[0]}")/.."
readonly SOURCE_DIR="${PWD}"
VERSION="$(sed -n 's/^project(grasp_server VERSION \([0-9.]*\).*/\1/p' CMakeLists.txt)"
readonly VERSION
readonly IMAGE="${1:-grasp-server:${VERSION}}"
readonly LOCAL_BASE="localhost/grasp-base:bookworm-slim"
readonly PHOTO="${SOURCE_DIR}/../shared/data/images/apple_grasp.jpg"

log() {
  echo "image: $*" >&2
}

fail() {
  echo "image: FAIL: $*" >&2
  if [[ -n "${CONTAINER:-}" ]]; then podman logs --tail 30 "${CONTAINER}" >&2 2>&1 || true; fi
  exit 1
}

skip() {
  echo "image: SKIP: $*" >&2
  exit 77
}

# podman's defaults for open files and processes exceed what a container may be given on these
# machines (runc: "error setting rlimit"): at most this shell's hard limits, and processes at most
# 32768 (more was refused here even under the hard limit).
min() { echo $(($1 < $2 ? $1 : $2)); }
hard_files="$(ulimit -Hn)" hard_procs="$(ulimit -Hu)"
[[ "${hard_files}" == unlimited ]] && hard_files=1048576
[[ "${hard_procs}" == unlimited ]] && hard_procs=32768
NOFILE="$(min "${hard_files}" 1048576)" NPROC="$(min "${hard_procs}" 32768)"
ULIMITS=(--ulimit "nofile=${NOFILE}:${NOFILE}" --ulimit "nproc=${NPROC}:${NPROC}")
# crun refuses these machines' hybrid cgroup layout; runc runs.
PODMAN=(podman --runtime runc)

ensure_podman() {
  if ! command -v podman >/dev/null 2>&1 || ! command -v debootstrap >/dev/null 2>&1 ||
    ! command -v runc >/dev/null 2>&1; then
    [[ $(id -u) -eq 0 ]] || command -v sudo >/dev/null 2>&1 ||
      skip "podman, runc or debootstrap is missing and cannot be installed without root"
    tools/install_deps.sh tools/debian-packages-image.txt ||
      skip "podman, runc and debootstrap could not be installed from Debian's archive"
  fi
  "${PODMAN[@]}" info >/dev/null 2>&1 || skip "podman cannot run here: $(podman info 2>&1 | tail -1)"
}

choose_base() {
  if [[ -n "${BASE:-}" ]]; then
    echo "${BASE}"
  elif podman image exists debian:bookworm-slim; then
    echo debian:bookworm-slim
  else
    docker/make_base.sh "${LOCAL_BASE}" >&2 || fail "could not make the base image"
    echo "${LOCAL_BASE}"
  fi
}

build() {
  local base="$1" revision start
  revision="$(git rev-parse --short HEAD 2>/dev/null || echo unknown)"
  local secret=()
  [[ -s /etc/ssl/certs/ca-certificates.crt ]] &&
    secret=(--secret "id=host-ca,src=/etc/ssl/certs/ca-certificates.crt")
  log "building ${IMAGE} from ${base}"
  start=${SECONDS}
  "${PODMAN[@]}" build --format docker --jobs 2 "${ULIMITS[@]}" "${secret[@]}" \
    --build-arg "BASE=${base}" --build-arg "VERSION=${VERSION}" --build-arg "REVISION=${revision}" \
    -f docker/Dockerfile -t "${IMAGE}" -t "${IMAGE%:*}:latest" . >"${WORK}/build.log" 2>&1 || {
    tail -40 "${WORK}/build.log" >&2
    fail "podman build failed (log above)"
  }
  log "built in $((SECONDS - start)) s"
}

free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

# Waits (at most 90 s) for the container's /health to answer 200.
wait_healthy() {
  for _ in $(seq 1 180); do
    curl -sf "${BASE_URL}/health" >/dev/null 2>&1 && return 0
    [[ "$(podman inspect --format '{{.State.Running}}' "${CONTAINER}")" == true ]] ||
      fail "the container stopped before /health answered"
    sleep 0.5
  done
  fail "/health did not answer within 90 s"
}

# video_smoke_test PHOTO: a one-second clip of PHOTO through POST /v1/recognize/video, so that
# FFmpeg's decoder is proven to load and run without the files dpkg left out. The clip is written
# by the host's OpenCV (python3-opencv, which make test installs); without it this step says so.
video_smoke_test() {
  local clip="${WORK}/clip.avi" code
  if ! /usr/bin/python3 - "$1" "${clip}" <<'EOF' 2>/dev/null; then
import sys
import cv2
frame = cv2.resize(cv2.imread(sys.argv[1]), (320, 240))
out = cv2.VideoWriter(sys.argv[2], cv2.VideoWriter_fourcc(*"MJPG"), 10, (320, 240))
for _ in range(10):
    out.write(frame)
out.release()
EOF
    log "no python3-opencv on the host: the video recognition is not smoke-tested"
    return
  fi
  code="$(curl -s -o "${WORK}/video.json" -w '%{http_code}' \
    -F "video=@${clip};type=video/x-msvideo" -F object=apple "${BASE_URL}/v1/recognize/video")"
  [[ "${code}" == 200 ]] || fail "recognize/video answered ${code}: $(cat "${WORK}/video.json")"
  python3 - "${WORK}/video.json" <<'EOF' || fail "the video recognition is not what the server answers"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["frames_analysed"] >= 1 and len(j["frames"]) == j["frames_analysed"], j["frames_analysed"]
print("image: recognized a clip: %d frames, %d segment(s)" % (j["frames_analysed"], len(j["segments"])),
      file=sys.stderr)
EOF
}

smoke_test() {
  local port
  port="$(free_port)"
  BASE_URL="http://127.0.0.1:${port}"
  VOLUME="grasp-smoke-$$"
  CONTAINER="grasp-smoke-$$"
  "${PODMAN[@]}" volume create "${VOLUME}" >/dev/null
  log "running ${IMAGE} on ${BASE_URL} with volume ${VOLUME}"
  "${PODMAN[@]}" run -d --name "${CONTAINER}" "${ULIMITS[@]}" -p "127.0.0.1:${port}:8080" \
    -v "${VOLUME}:/var/lib/grasp-server" "${IMAGE}" >/dev/null 2>"${WORK}/run.err" ||
    fail "podman run failed: $(cat "${WORK}/run.err")"
  wait_healthy

  "${PODMAN[@]}" healthcheck run "${CONTAINER}" >/dev/null ||
    fail "the image's HEALTHCHECK (grasp-server health) did not pass"
  [[ "$(podman exec "${CONTAINER}" id -u)" != 0 ]] || fail "the server runs as root"
  podman exec "${CONTAINER}" ldd /usr/local/bin/grasp-server >"${WORK}/ldd.txt" ||
    fail "ldd failed in the container"
  ! grep 'not found' "${WORK}/ldd.txt" || fail "shared libraries are missing from the image"

  local photo="${PHOTO}" object=apple
  if [[ ! -s "${photo}" ]]; then
    log "../shared is absent: recognizing a generated image instead of apple_grasp.jpg"
    photo="${WORK}/grey.png"
    python3 -c 'import sys, zlib, struct
w = h = 64
raw = b"".join(b"\x00" + b"\x80" * (3 * w) for _ in range(h))
chunk = lambda t, d: struct.pack(">I", len(d)) + t + d + struct.pack(">I", zlib.crc32(t + d))
sys.stdout.buffer.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
                        + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))' >"${photo}"
  fi
  local code
  code="$(curl -s -o "${WORK}/recognize.json" -w '%{http_code}' -F "image=@${photo}" \
    -F "object=${object}" "${BASE_URL}/v1/recognize")"
  [[ "${code}" == 200 ]] || fail "recognize answered ${code}: $(cat "${WORK}/recognize.json")"
  python3 - "${WORK}/recognize.json" <<'EOF' || fail "the recognition is not what the server answers"
import json, sys
j = json.load(open(sys.argv[1]))
assert j["object"]["known"], j["object"]
assert abs(sum(j["fused"].values()) - 1) < 1e-6
assert j["grasp"] == max(j["fused"], key=j["fused"].get)
print("image: recognized %s: %s (hand found: %s)" % (j["object"]["name"], j["grasp"],
      j.get("hand") is not None), file=sys.stderr)
EOF

  video_smoke_test "${photo}"

  code="$(curl -s -o "${WORK}/put.json" -w '%{http_code}' -X PUT -H 'Content-Type: application/json' \
    -d '{"counts": {"lateral_tripod": 3}}' "${BASE_URL}/v1/objects/smoke%20test%20teapot")"
  [[ "${code}" == 201 ]] || fail "PUT answered ${code}: $(cat "${WORK}/put.json")"

  log "restarting the container: the edit must survive on the volume"
  "${PODMAN[@]}" restart --time 30 "${CONTAINER}" >/dev/null 2>"${WORK}/run.err" ||
    fail "podman restart failed: $(cat "${WORK}/run.err")"
  wait_healthy
  curl -sf "${BASE_URL}/v1/objects/smoke%20test%20teapot" -o "${WORK}/get.json" ||
    fail "the edit did not survive the restart"
  grep -q '"lateral_tripod":3' "${WORK}/get.json" || fail "the edit changed: $(cat "${WORK}/get.json")"

  log "stopping with SIGTERM"
  # Without systemd, podman says (on run, restart and stop) that it cannot manage the health
  # check's timer; that is all it says, so its stderr is shown only when a step fails.
  "${PODMAN[@]}" stop --time 30 "${CONTAINER}" >/dev/null 2>"${WORK}/stop.err" ||
    fail "podman stop failed: $(cat "${WORK}/stop.err")"
  [[ "$(podman inspect --format '{{.State.ExitCode}}' "${CONTAINER}")" == 0 ]] ||
    fail "the server exited with $(podman inspect --format '{{.State.ExitCode}}' "${CONTAINER}") on SIGTERM"
  podman logs "${CONTAINER}" >"${WORK}/container.log" 2>&1
  grep -q "received SIGTERM, draining" "${WORK}/container.log" ||
    fail "the log does not show SIGTERM being drained"
}

cleanup() {
  if [[ -n "${CONTAINER:-}" ]]; then podman rm -f "${CONTAINER}" >/dev/null 2>&1 || true; fi
  if [[ -n "${VOLUME:-}" ]]; then podman volume rm -f "${VOLUME}" >/dev/null 2>&1 || true; fi
  rm -rf "${WORK}"
}

main() {
  ensure_podman
  WORK="$(mktemp -d)"
  trap cleanup EXIT
  build "$(choose_base)"
  smoke_test
  local size
  size="$(podman image inspect --format '{{.Size}}' "${IMAGE}")"
  log "PASS: ${IMAGE} is $((size / 1000000)) MB ($(podman image inspect --format '{{.Size}}' \
    "${IMAGE}" | awk '{printf "%.0f MiB", $1 / 1048576}'))"
}

main "$@"
