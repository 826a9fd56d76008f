#!/usr/bin/env bash
# Usage: shaped_link_test.sh TILECAST_BINARY WORK_DIR
#
# A camera change through a slow link the kernel shapes, end to end: a private network namespace
# whose loopback (MTU 1500) carries 100 KB/s (`tc qdisc ... tbf`, both directions, both
# connections), `tilecast serve` and `tilecast view --headless` inside it. Each way of taking
# tiles (fetch, stream, auto), with and without CURVE, turns the camera once; the viewer must end
# without error with the complete frame, and that frame must equal `tilecast render` of the same
# camera, pixel for pixel. Not timed: bench/link/shaped_link.py measures the times.
#
# Needs root (or CAP_NET_ADMIN) for the namespace; exits 77 (skipped) with a message without it.
# The namespace and the server are removed on exit, whatever happens; no traffic leaves it.
set -u
tc=$1 work=$2
rm -rf "$work" && mkdir -p "$work" && cd "$work" || exit 1
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

ns="tilecast-test-$$"
server_pid=""
cleanup() {
  [ -n "$server_pid" ] && kill "$server_pid" 2>/dev/null && wait "$server_pid" 2>/dev/null
  kill $(jobs -p) 2>/dev/null
  ip netns del "$ns" 2>/dev/null
}
trap cleanup EXIT
if ! command -v ip >/dev/null || ! command -v tc >/dev/null || ! ip netns add "$ns" 2>/dev/null; then
  echo "SKIP: cannot make a network namespace here (needs iproute2 and root or CAP_NET_ADMIN)"
  exit 77
fi
in_ns() { ip netns exec "$ns" "$@"; }
in_ns ip link set lo mtu 1500 up || { fail "could not bring the namespace's loopback up"; exit 1; }
# 100 KB/s; a bucket of two full packets (tbf drops packets larger than its burst); up to 2 s of
# data queued before tbf drops, so TCP sees a slow link rather than a lossy one.
in_ns tc qdisc add dev lo root tbf rate 800kbit burst 3000 latency 2s || { fail "tc tbf failed"; exit 1; }

scene=(phantom:shepp-logan:64 --size 160x120)
"$tc" keygen server >/dev/null && "$tc" keygen viewer >/dev/null || { fail "keygen failed"; exit 1; }
mkdir allow && mv viewer.pub allow/

# serve ARGS...: starts the server in the namespace on the next port; returns once it has rendered
# its first frame (its output says so), waiting at most 60 s for each line of it.
port=5553
serve() {
  port=$((port + 2))
  mkfifo serve.out
  # Not through in_ns: $! must be the server itself (ip netns exec execs it), so that kill stops it.
  ip netns exec "$ns" "$tc" serve "${scene[@]}" --bind "tcp://127.0.0.1:$port" "$@" >serve.out 2>&1 &
  server_pid=$!
  local line ok=""
  exec 3<serve.out
  while IFS= read -r -t 60 line <&3; do
    echo "serve: $line" >>serve.log
    case $line in "frame 1:"*) ok=1; break ;; esac
  done
  # Keep reading the server's output so that a full pipe never blocks it.
  cat <&3 >>serve.log &
  exec 3<&-
  rm -f serve.out
  [ -n "$ok" ] || { fail "tilecast serve $* did not render its first frame: $(cat serve.log)"; return 1; }
}
stop_server() {
  kill "$server_pid" 2>/dev/null
  wait "$server_pid" 2>/dev/null
  server_pid=""
}

azimuth=20
check_views() {  # LABEL VIEW-ARGS...: one camera change per delivery
  local label=$1
  shift
  for delivery in fetch stream auto; do
    azimuth=$((azimuth + 10))
    local dir="rec-$label-$delivery"
    local out
    out=$(in_ns timeout 90 "$tc" view --headless "tcp://127.0.0.1:$port" --azimuth "$azimuth" --delivery "$delivery" \
          --timeout 60 --record "$dir" "$@" 2>&1)
    local rc=$?
    [ "$rc" -eq 0 ] || { fail "$label, $delivery: view exited $rc: $out"; continue; }
    grep -q '"complete":true' <<<"$out" || { fail "$label, $delivery: the frame did not complete: $out"; continue; }
    local frames=("$dir"/frame-*-100.png)
    [ -f "${frames[0]}" ] || { fail "$label, $delivery: no complete frame saved in $dir: $(ls "$dir" 2>&1)"; continue; }
    "$tc" render "${scene[@]}" --azimuth "$azimuth" -q -o "offline-$azimuth.png" || { fail "offline render failed"; continue; }
    local diff
    diff=$("$tc" diff "${frames[0]}" "offline-$azimuth.png" 2>&1)
    grep -Eq '"identical": ?true' <<<"$diff" || fail "$label, $delivery: the served frame differs from the offline render: $diff"
    echo "$label, $delivery: azimuth $azimuth complete and identical to the offline render" \
         "($(grep -Eo '"(complete_ms|fetches|round_trip_ms|fetches_at_once)":[0-9.]*' <<<"$out" | tr '\n' ' '))"
  done
}

serve --insecure && check_views "plain TCP"
stop_server
serve --key server.key --allow allow && check_views "CURVE" --key viewer.key --server-key server.pub
stop_server

[ "$failures" -eq 0 ] || { echo "$failures failure(s)"; cat serve.log; exit 1; }
echo "all views through the shaped namespace complete and equal the offline render"
