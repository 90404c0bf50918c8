#!/usr/bin/env bash
# Makes a local debian:bookworm-slim equivalent, for machines that reach Debian's archive but no
# image registry: debootstrap --variant=minbase from the archive this machine's apt sources name,
# the official image's minimizing apt and dpkg configuration, then `podman import` as IMAGE.
#
# Usage: docker/make_base.sh IMAGE        (as root; e.g. localhost/grasp-base:bookworm-slim)
#
# Idempotent: nothing is done when IMAGE exists. Prints IMAGE's size when done.
set -euo pipefail

die() {
  echo "make_base: error: $*" >&2
  exit 1
}

log() {
  echo "make_base: $*" >&2
}

# The first Debian archive URI of this machine's apt sources (deb822 or one-line format), else
# deb.debian.org.
archive_uri() {
  local uri
  uri="$(sed -n 's/^URIs:[[:space:]]*\([^[:space:]]*\).*/\1/p' /etc/apt/sources.list.d/*.sources \
    2>/dev/null | grep -v -e security -e '^$' | head -1 || true)"
  [[ -n "${uri}" ]] || uri="$(sed -n 's/^deb[[:space:]]\+\(\[[^]]*\][[:space:]]\+\)\?\([^[:space:]]*\)[[:space:]]\+bookworm[[:space:]].*/\2/p' \
    /etc/apt/sources.list 2>/dev/null | head -1 || true)"
  echo "${uri:-http://deb.debian.org/debian}"
}

# What the official image does to keep apt and dpkg small (debuerreotype's minimizing config, and
# the slim variant's path excludes); without the clean-up hook the .debs of every apt-get install
# would stay in the image.
minimize() {
  local root="$1"
  cat >"${root}/etc/apt/apt.conf.d/docker-clean" <<'EOF'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
EOF
  echo 'Apt::AutoRemove::SuggestsImportant "false";' >"${root}/etc/apt/apt.conf.d/docker-autoremove-suggests"
  echo 'Acquire::Languages "none";' >"${root}/etc/apt/apt.conf.d/docker-no-languages"
  printf 'Acquire::GzipIndexes "true";\nAcquire::CompressionTypes::Order:: "gz";\n' \
    >"${root}/etc/apt/apt.conf.d/docker-gzip-indexes"
  echo 'force-unsafe-io' >"${root}/etc/dpkg/dpkg.cfg.d/docker-apt-speedup"
  cat >"${root}/etc/dpkg/dpkg.cfg.d/docker" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/groff/*
path-exclude /usr/share/info/*
path-exclude /usr/share/lintian/*
path-exclude /usr/share/linda/*
path-exclude /usr/share/locale/*
EOF
  # What debootstrap installed before the excludes existed.
  find "${root}/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete
  find "${root}/usr/share/doc" -mindepth 1 -type d -empty -delete
  rm -rf "${root}/usr/share/man/"* "${root}/usr/share/info/"* "${root}/usr/share/locale/"* \
    "${root}/usr/share/lintian/"*
  cat >"${root}/etc/apt/sources.list.d/debian.sources" <<EOF
Types: deb
URIs: $2
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg

Types: deb
URIs: ${3}
Suites: bookworm-security
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
  rm -f "${root}/etc/apt/sources.list"
  rm -rf "${root}/var/lib/apt/lists/"* "${root}/var/cache/apt/"* "${root}/var/log/"*.log \
    "${root}/var/log/apt/"* "${root}/tmp/"* "${root}/root/.cache"
  : >"${root}/etc/machine-id"
  echo debian >"${root}/etc/hostname"
}

main() {
  [[ $# -eq 1 ]] || {
    echo "usage: $0 IMAGE" >&2
    exit 2
  }
  local image="$1"
  if podman image exists "${image}"; then
    log "${image} exists"
    return
  fi
  [[ $(id -u) -eq 0 ]] || die "debootstrap needs root"
  command -v debootstrap >/dev/null 2>&1 || die "debootstrap is not installed"
  local uri security
  uri="$(archive_uri)"
  security="${uri%/debian}/debian-security"
  [[ "${uri}" == */debian ]] || security="http://deb.debian.org/debian-security"
  ROOT="$(mktemp -d /var/tmp/grasp-base.XXXXXX)"
  trap 'rm -rf "${ROOT}" "${ROOT}.log"' EXIT
  local root="${ROOT}"
  log "debootstrap --variant=minbase bookworm from ${uri} (about a minute)"
  debootstrap --variant=minbase bookworm "${root}" "${uri}" >"${root}.log" 2>&1 || {
    tail -20 "${root}.log" >&2
    die "debootstrap failed"
  }
  rm -f "${root}.log"
  minimize "${root}" "${uri}" "${security}"
  tar --numeric-owner --xattrs -C "${root}" -c . |
    podman import --quiet --change 'CMD ["bash"]' - "${image}" >/dev/null
  log "imported ${image}: $(podman image inspect --format '{{.Size}}' "${image}" |
    awk '{printf "%.0f MB", $1 / 1e6}')"
}

main "$@"
