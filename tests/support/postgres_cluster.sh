#!/usr/bin/env bash
# A throwaway PostgreSQL cluster for the tests, from Debian's postgresql package.
#   postgres_cluster.sh start DIR   initdb into a fresh temp folder, start the server on a free
#                                   127.0.0.1 port, write its URL to DIR/url
#   postgres_cluster.sh stop DIR    stop it and remove its folder
# Without the server's binaries, `start` writes why to DIR/skip and exits 0, so the tests that
# need the cluster skip and say so instead of failing. initdb refuses to run as root (CI runs as
# root), so as root the cluster runs as the package's `postgres` user (or nobody).
set -euo pipefail

command=${1:?usage: postgres_cluster.sh start|stop DIR}
dir=${2:?usage: postgres_cluster.sh start|stop DIR}
mkdir -p "$dir"

as_owner() {
  if [ "$(id -u)" -eq 0 ]; then runuser -u "$owner" -- "$@"; else "$@"; fi
}

owner=$(id -un)
if [ "$(id -u)" -eq 0 ]; then
  owner=nobody
  if id postgres >/dev/null 2>&1; then owner=postgres; fi
fi

bin=$(find /usr/lib/postgresql -maxdepth 2 -name bin -type d 2>/dev/null | sort -V | tail -1)

stop() {
  [ -f "$dir/data_dir" ] || return 0
  local data
  data=$(cat "$dir/data_dir")
  if [ -n "$bin" ] && [ -f "$data/postmaster.pid" ]; then
    if ! as_owner "$bin/pg_ctl" -D "$data" -m immediate -w -t 20 stop >/dev/null 2>&1; then
      local pid
      pid=$(head -1 "$data/postmaster.pid" 2>/dev/null || true)
      if [ -n "$pid" ]; then kill -KILL "$pid" 2>/dev/null || true; fi
      sleep 1
    fi
  fi
  # A server process still exiting may write a file as the folder goes: try again once.
  rm -rf "$data" 2>/dev/null || { sleep 1; rm -rf "$data"; }
  rm -f "$dir/data_dir" "$dir/url"
}

free_port() {
  /usr/bin/python3 -c 'import socket
s = socket.socket()
s.bind(("127.0.0.1", 0))
print(s.getsockname()[1])'
}

start() {
  stop
  rm -f "$dir/skip"
  if [ -z "$bin" ] || [ ! -x "$bin/initdb" ]; then
    echo "PostgreSQL's server is not installed (apt-get install postgresql)" >"$dir/skip"
    echo "skip: $(cat "$dir/skip")"
    return 0
  fi
  local data
  data=$(mktemp -d /tmp/grasp-postgres.XXXXXX)
  echo "$data" >"$dir/data_dir"
  chown "$owner" "$data"
  chmod 700 "$data"
  as_owner "$bin/initdb" -D "$data" -U grasp -A trust -E UTF8 --locale=C --no-instructions \
    >"$dir/initdb.log" 2>&1 || { cat "$dir/initdb.log"; exit 1; }
  # A port is free when asked and may be taken before the server binds it: try a few.
  local port attempt
  for attempt in 1 2 3 4 5; do
    port=$(free_port)
    if as_owner "$bin/pg_ctl" -D "$data" -l "$data/server.log" -w -t 30 \
      -o "-p $port -c listen_addresses=127.0.0.1 -k $data -c max_connections=200" \
      start >/dev/null; then
      echo "postgresql://grasp@127.0.0.1:$port/postgres" >"$dir/url"
      echo "PostgreSQL $("$bin/postgres" --version | awk '{print $3}') on 127.0.0.1:$port ($data)"
      return 0
    fi
    echo "attempt $attempt: port $port: $(tail -1 "$data/server.log" 2>/dev/null)"
  done
  cat "$data/server.log"
  exit 1
}

case "$command" in
  start) start ;;
  stop) stop ;;
  *) echo "usage: postgres_cluster.sh start|stop DIR" >&2; exit 2 ;;
esac
