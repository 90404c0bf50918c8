#!/bin/bash
# The built grasp-server refuses a database file with corrupt pages: it exits non-zero at once,
# saying on stderr which file and what to do, rather than starting, saying it is healthy, and
# answering 500 on every route that reads the database. A sound file still starts.
#
# usage: corrupt_db_test.sh GRASP_SERVER MODEL_DIR
# Exit 0 on success, 77 (ctest's skip) when the test model or curl is missing, 1 on failure.
set -euo pipefail

server_bin=$1
model_dir=$2
# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"

db=$work/affordances.db
echo "== a new database, created and seeded by a one-shot command"
"$server_bin" export-csv --db "$db" >"$work/export.csv" 2>>"$work/server.log" \
  || fail "export-csv on a new database"
grep -q '^,' "$work/export.csv" || fail "the export has no header row"

echo "== the cell pointers of the objects table's root page overwritten (the file header kept)"
"$python" - "$db" <<'PY'
import sqlite3, sys
path = sys.argv[1]
with sqlite3.connect(path) as c:
    page = c.execute("SELECT rootpage FROM sqlite_master WHERE name = 'objects'").fetchone()[0]
    size = c.execute("PRAGMA page_size").fetchone()[0]
c.close()
with open(path, "r+b") as f:
    f.seek((page - 1) * size + 8)  # past the page's 8-byte b-tree header
    f.write(b"\xff" * 32)
PY
[[ $(head -c 15 "$db") == "SQLite format 3" ]] || fail "the file header was damaged too"

echo "== the server refuses to start on it"
port=$(free_port)
status=0
timeout 20 "$server_bin" --host 127.0.0.1 --port "$port" --db "$db" --models "$model_dir" \
  --static "$work/no-static" --threads 1 >"$work/out.txt" 2>"$work/server.log" || status=$?
[[ $status != 0 ]] || fail "the server exited 0 on a corrupt database"
[[ $status != 124 ]] || fail "the server started on a corrupt database (killed after 20 s)"
grep -q "$db is corrupt" "$work/server.log" || fail "stderr does not name the corrupt file"
grep -q 'quick_check' "$work/server.log" || fail "stderr does not say what found it"
grep -q 'restore a backup' "$work/server.log" || fail "stderr does not say to restore a backup"
grep -qF "sqlite3 $db \".recover\"" "$work/server.log" || fail "stderr does not give .recover"
echo "   exit $status: $(head -c 300 "$work/server.log")"

echo "== so do the one-shot commands"
status=0
"$server_bin" export-csv --db "$db" >/dev/null 2>"$work/export.log" || status=$?
[[ $status != 0 ]] || fail "export-csv exited 0 on a corrupt database"
grep -q "$db is corrupt" "$work/export.log" || fail "export-csv: $(cat "$work/export.log")"

echo "== a file that is not a database at all"
printf 'not a database %.0s' $(seq 1 300) >"$work/notes.db"
status=0
"$server_bin" export-csv --db "$work/notes.db" >/dev/null 2>"$work/notes.log" || status=$?
[[ $status != 0 ]] || fail "export-csv exited 0 on a text file"
grep -q "$work/notes.db is not a SQLite database" "$work/notes.log" \
  || fail "not named: $(cat "$work/notes.log")"
echo "PASS"
