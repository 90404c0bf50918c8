#!/usr/bin/env bash
# Fetches the four MediaPipe Hands .tflite models from the npm package @mediapipe/hands into OUT_DIR
# and checks each against a pinned SHA-256.
#
# Usage: tools/fetch_mediapipe_hands.sh OUT_DIR
#
# The package tarball (fetched with npm, or curl without it) is cached in ${GRASP_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/grasp-server},
# so a second run needs no network. The palm detectors are packed inside
# hands_solution_packed_assets.data at byte ranges listed in hands_solution_packed_assets_loader.js;
# the landmark models ship as plain files in the package (the loader does not list them).
set -euo pipefail

readonly PACKAGE="@mediapipe/hands"
readonly VERSION="0.4.1675469240"
readonly TARBALL="mediapipe-hands-${VERSION}.tgz"
readonly PACKED_DATA="hands_solution_packed_assets.data"
readonly PACKED_LOADER="hands_solution_packed_assets_loader.js"

# SHA-256 of each model as shipped in ${PACKAGE}@${VERSION}.
declare -A -r MODEL_SHA256=(
  [palm_detection_lite]=e9a4aaddf90dda56a87235303cf00e4c2d3fb28725f68fd88772997dac905c18
  [palm_detection_full]=2f25e740121983f68ffc05f99991d524dc0ea812134f6316a26125816941ee85
  [hand_landmark_lite]=d7fde8ac11f8ce03f8663775bfc323f4fc9f2a38062b4f4efa142874ef5b2a48
  [hand_landmark_full]=8c026882c9ec059ce0f8e75266bee5a9a23c341a40e0000df755374d3d1b9b68
)
readonly MODELS=(palm_detection_lite palm_detection_full hand_landmark_lite hand_landmark_full)

die() {
  echo "fetch_mediapipe_hands: error: $*" >&2
  exit 1
}

log() {
  echo "fetch_mediapipe_hands: $*" >&2
}

cache_dir() {
  echo "${GRASP_CACHE_DIR:-${XDG_CACHE_HOME:-$HOME/.cache}/grasp-server}"
}

# The package's tarball from the registry npm is configured with (npm pack), or, without npm,
# from ${NPM_CONFIG_REGISTRY:-https://registry.npmjs.org} with curl. Writes it into DIR.
download_tarball() {
  local dir="$1"
  if command -v npm >/dev/null 2>&1; then
    log "downloading ${PACKAGE}@${VERSION} with npm pack"
    (cd "${dir}" && npm pack --loglevel=error "${PACKAGE}@${VERSION}" >/dev/null)
    return
  fi
  command -v curl >/dev/null 2>&1 ||
    die "neither npm nor curl found: install one (Debian: apt-get install curl)," \
      "or place ${TARBALL} in $(cache_dir)"
  local registry="${NPM_CONFIG_REGISTRY:-https://registry.npmjs.org}"
  local url="${registry%/}/${PACKAGE}/-/${PACKAGE#*/}-${VERSION}.tgz"
  log "downloading ${url} with curl"
  curl -fsSL --retry 3 -o "${dir}/${TARBALL}" "${url}"
}

# Prints the path of the package tarball, downloading it unless it is already cached.
cached_tarball() {
  local cache tarball
  cache="$(cache_dir)"
  tarball="${cache}/${TARBALL}"
  if [[ -s "${tarball}" ]]; then
    log "using cached ${tarball}"
    echo "${tarball}"
    return
  fi
  mkdir -p "${cache}" || die "cannot create cache directory ${cache}"
  local staging
  staging="$(mktemp -d "${cache}/download.XXXXXX")"
  if ! download_tarball "${staging}"; then
    rm -rf "${staging}"
    die "downloading ${PACKAGE}@${VERSION} failed (no network, or the npm registry is unreachable?)"
  fi
  [[ -s "${staging}/${TARBALL}" ]] || {
    rm -rf "${staging}"
    die "the download did not produce ${TARBALL}"
  }
  mv "${staging}/${TARBALL}" "${tarball}"
  rmdir "${staging}"
  echo "${tarball}"
}

# Prints "START END" for a file listed in the packed-assets loader script, nothing if unlisted.
packed_range() {
  local loader="$1" name="$2" entry
  entry="$(grep -oE "\"filename\": *\"[^\"]*/${name}\", *\"start\": *[0-9]+, *\"end\": *[0-9]+" \
    "${loader}" || true)"
  [[ -n "${entry}" ]] || return 0
  [[ "$(wc -l <<<"${entry}")" -eq 1 ]] || die "${name} is listed more than once in ${PACKED_LOADER}"
  sed -E 's/.*"start": *([0-9]+), *"end": *([0-9]+)/\1 \2/' <<<"${entry}"
}

# Copies bytes [START, END) of a file.
copy_range() {
  local source="$1" start="$2" end="$3" target="$4"
  ((end > start)) || die "bad byte range ${start}..${end} in ${PACKED_LOADER}"
  dd if="${source}" of="${target}" bs=1M iflag=skip_bytes,count_bytes skip="${start}" \
    count="$((end - start))" status=none || die "cannot read ${source}"
  [[ "$(stat -c %s "${target}")" -eq $((end - start)) ]] ||
    die "${PACKED_DATA} is shorter than the range ${start}..${end} its loader lists"
}

verify_sha256() {
  local file="$1" name="$2" expected="$3" actual
  actual="$(sha256sum "${file}" | cut -d' ' -f1)"
  if [[ "${actual}" != "${expected}" ]]; then
    rm -f "${file}"
    die "SHA-256 mismatch for ${name}.tflite: expected ${expected}, got ${actual}" \
      "(corrupt cache? delete $(cache_dir)/${TARBALL} and retry)"
  fi
}

# Writes OUT_DIR/NAME.tflite from the unpacked package directory.
extract_model() {
  local package_dir="$1" name="$2" out_dir="$3"
  local target="${out_dir}/${name}.tflite" partial="${out_dir}/.${name}.tflite.partial" range
  range="$(packed_range "${package_dir}/${PACKED_LOADER}" "${name}.tflite")"
  if [[ -n "${range}" ]]; then
    # shellcheck disable=SC2086 # range is "START END"
    copy_range "${package_dir}/${PACKED_DATA}" ${range} "${partial}"
  elif [[ -f "${package_dir}/${name}.tflite" ]]; then
    cp "${package_dir}/${name}.tflite" "${partial}"
  else
    die "${name}.tflite is neither listed in ${PACKED_LOADER} nor a file of the package"
  fi
  chmod 0644 "${partial}" # the package's own modes vary (some files are read-only, executable)
  verify_sha256 "${partial}" "${name}" "${MODEL_SHA256[${name}]}"
  mv "${partial}" "${target}"
  log "wrote ${target} (sha256 ok)"
}

main() {
  [[ $# -eq 1 ]] || {
    echo "usage: $0 OUT_DIR" >&2
    exit 2
  }
  local out_dir="$1" tarball
  mkdir -p "${out_dir}" || die "cannot create ${out_dir}"
  tarball="$(cached_tarball)"
  UNPACKED="$(mktemp -d)"
  trap 'rm -rf "${UNPACKED}"' EXIT
  local listing name members=("package/${PACKED_DATA}" "package/${PACKED_LOADER}")
  listing="$(tar -tzf "${tarball}")" || die "cannot read ${tarball} (corrupt? delete it and retry)"
  for name in "${MODELS[@]}"; do
    if grep -qxF "package/${name}.tflite" <<<"${listing}"; then
      members+=("package/${name}.tflite")
    fi
  done
  tar -xzf "${tarball}" -C "${UNPACKED}" "${members[@]}" ||
    die "cannot unpack ${members[*]} from ${tarball} (corrupt? delete it and retry)"
  for name in "${MODELS[@]}"; do
    extract_model "${UNPACKED}/package" "${name}" "${out_dir}"
  done
}

main "$@"
