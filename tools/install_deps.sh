#!/usr/bin/env bash
# Installs the Debian packages of the given lists (default: what building, preparing the models and
# running need: tools/debian-packages-{build,models,runtime}.txt) that are
# missing, with apt-get (as root, or through sudo). Prints what is missing and fails when it cannot
# install them.
#
# A line is a package name, optionally followed by a command that, when already on PATH, stands
# for the package ("npm npm": a Node.js that bundles its own npm satisfies it).
#
# Usage: tools/install_deps.sh [LIST ...]
set -euo pipefail

tools="$(dirname "${BASH_SOURCE[0]}")"
lists=("$@")
[[ ${#lists[@]} -gt 0 ]] ||
  lists=("${tools}/debian-packages-build.txt" "${tools}/debian-packages-models.txt"
    "${tools}/debian-packages-runtime.txt")
mapfile -t lines < <(sed -e 's/#.*//' -e '/^[[:space:]]*$/d' "${lists[@]}")

missing=()
for line in "${lines[@]}"; do
  read -r package command <<<"${line}"
  [[ -n "${command:-}" ]] && command -v "${command}" >/dev/null 2>&1 && continue
  status="$(dpkg-query -W -f='${Status}' "${package}" 2>/dev/null || true)"
  [[ "${status}" == "install ok installed" ]] || missing+=("${package}")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

echo "install_deps: installing missing Debian packages: ${missing[*]}" >&2
if [[ $(id -u) -eq 0 ]]; then
  sudo=()
elif command -v sudo >/dev/null 2>&1; then
  sudo=(sudo)
else
  echo "install_deps: not root and no sudo: install these yourself: ${missing[*]}" >&2
  exit 1
fi
export DEBIAN_FRONTEND=noninteractive
"${sudo[@]}" apt-get update -qq
"${sudo[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
