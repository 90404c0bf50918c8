#!/bin/bash
# deploy/nginx/grasp-server.conf as shipped, in front of the built grasp-server: only its ports
# and certificate paths are substituted (a self-signed certificate made here). Through it, over
# TLS: health, a recognition, keys, nginx's own body limit, the request id passed through.
#
# usage: reverse_proxy_test.sh GRASP_SERVER MODEL_DIR SITE_CONF
# Exit 0 on success, 77 (ctest's skip) without nginx, openssl, curl or the test model.
set -euo pipefail

server_bin=$1
model_dir=$2
site_conf=$3
nginx=$(command -v nginx || echo /usr/sbin/nginx)
[[ -x $nginx ]] || { echo "SKIP: nginx is not installed (apt-get install nginx)"; exit 77; }
command -v openssl >/dev/null || { echo "SKIP: openssl is not installed"; exit 77; }
# shellcheck source=../e2e/lib.sh
source "$(dirname "$0")/../e2e/lib.sh"
write_red_png "$work/red.png"

port=$(free_port)
proxy_port=$(free_port)
"$server_bin" --host 127.0.0.1 --port "$port" --db "$work/affordances.db" --models "$model_dir" \
  --static "$work/no-static" --threads 2 --api-key admin --max-body-mb 32 \
  >>"$work/server.log" 2>&1 &
server_pid=$!
wait_until_ready "http://127.0.0.1:$port/health"

openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=127.0.0.1 \
  -keyout "$work/privkey.pem" -out "$work/fullchain.pem" 2>/dev/null
sed -e "s|server 127.0.0.1:8080;|server 127.0.0.1:$port;|" \
  -e "s|listen 443 ssl;|listen 127.0.0.1:$proxy_port ssl;|" \
  -e "s|/etc/ssl/grasp/|$work/|" "$site_conf" >"$work/site.conf"
grep -q "127.0.0.1:$proxy_port ssl" "$work/site.conf" || fail "the site file's listen line changed"
mkdir -p "$work/nginx-temp"
cat >"$work/nginx.conf" <<EOF
$([[ $(id -u) == 0 ]] && echo "user root;")
pid $work/nginx.pid;
error_log $work/nginx-error.log;
events { worker_connections 256; }
http {
  access_log $work/nginx-access.log;
  client_body_temp_path $work/nginx-temp/body;
  proxy_temp_path $work/nginx-temp/proxy;
  fastcgi_temp_path $work/nginx-temp/fastcgi;
  uwsgi_temp_path $work/nginx-temp/uwsgi;
  scgi_temp_path $work/nginx-temp/scgi;
  include $work/site.conf;
}
EOF
"$nginx" -p "$work" -c "$work/nginx.conf" -t >"$work/nginx-check.log" 2>&1 ||
  fail "nginx refuses the site file: $(cat "$work/nginx-check.log")"
"$nginx" -p "$work" -c "$work/nginx.conf" -g 'daemon off;' >>"$work/nginx-error.log" 2>&1 &
term_pids+=("$!")
base=https://127.0.0.1:$proxy_port
for _ in $(seq 1 100); do
  [[ $(curl -sk -o /dev/null -w '%{http_code}' "$base/health") == 200 ]] && break
  sleep 0.05
done

echo "== health through the proxy, over TLS"
[[ $(curl -sk -o /dev/null -w '%{http_code}' "$base/health") == 200 ]] ||
  fail "GET /health through nginx: $(cat "$work/nginx-error.log")"

echo "== a recognition through the proxy, with the request id passed on"
code=$(curl -sk -D "$work/headers" -o "$work/mug.json" -w '%{http_code}' \
  -F "image=@$work/red.png" -F object=mug "$base/v1/recognize")
[[ $code == 200 ]] || fail "recognize through nginx answered $code: $(cat "$work/mug.json")"
[[ $(json "$work/mug.json" 'j["object"]["known"]') == True ]] || fail "mug unknown"
id=$(awk 'tolower($1) == "x-request-id:" {print $2}' "$work/headers" | tr -d '\r')
[[ ${#id} == 32 ]] || fail "the response's X-Request-Id is '$id', not nginx's 32-digit one"
grep -q "id=$id" "$work/server.log" || fail "the server's log has no line with nginx's id $id"

echo "== keys pass through: a write without one is 401, with one 201"
code=$(curl -sk -o /dev/null -w '%{http_code}' -X PUT -H 'Content-Type: application/json' \
  -d '{"counts": {"medium_wrap": 1}}' "$base/v1/objects/proxy-test-jar")
[[ $code == 401 ]] || fail "a write without the key answered $code through nginx"
code=$(curl -sk -o /dev/null -w '%{http_code}' -X PUT -H 'Content-Type: application/json' \
  -H 'Authorization: Bearer admin' -d '{"counts": {"medium_wrap": 1}}' "$base/v1/objects/proxy-test-jar")
[[ $code == 201 ]] || fail "a write with the key answered $code through nginx"

echo "== a body over client_max_body_size stops at nginx"
head -c $((33 << 20)) /dev/zero >"$work/big.bin"
code=$(curl -sk -o /dev/null -w '%{http_code}' -H 'Content-Type: image/png' \
  --data-binary @"$work/big.bin" "$base/v1/recognize")
[[ $code == 413 ]] || fail "a 33 MiB body answered $code through nginx"

echo "PASS"
