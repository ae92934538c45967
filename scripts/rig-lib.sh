# rig-lib.sh - what scripts/launch.sh and scripts/replay.sh share (sourced; installed beside
# rig-launch as share/hilrig/rig-lib.sh).
# shellcheck shell=bash

# bus_listening URL PID: until PID has a UDP socket on URL's port (lcm-logger says nothing when
# it is ready; it subscribes right after binding), it dies (1), or 10 s pass (1).
bus_listening() {
  local port i
  port=$(sed -n 's|^udpm://[^:/]*:\([0-9]*\).*|\1|p' <<<"$1")
  if [ -z "$port" ] || ! command -v ss >/dev/null; then sleep 0.5; return 0; fi
  for ((i = 0; i < 200; i++)); do
    ss -uanp "sport = :$port" 2>/dev/null | grep -q "pid=$2," && return 0
    kill -0 "$2" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}

# file_settled FILE: until FILE stops growing over 0.3 s (lcm-logger flushes every 100 ms; on
# SIGTERM it drops what it has not written), or 30 s pass.
file_settled() {
  local size=-1 now n
  for ((n = 0; n < 100; n++)); do
    now=$(stat -c %s "$1" 2>/dev/null || echo 0)
    [ "$now" = "$size" ] && return 0
    size=$now
    sleep 0.3
  done
}
