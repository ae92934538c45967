#!/usr/bin/env bash
# The checks of tests/integration/vcan_smoke.sh, run inside scripts/vcan-run.sh (natively or in
# the guest): vcan0 carries a 1000-frame burst without loss, LCM udpm works on loopback,
# python-can reads vcan0. One "ok - ..." / "not ok - ..." line per check.
#   smoke_checks.sh WORKDIR
source "$(dirname "$0")/../integration/common.bash"
work=$1
ms() { echo $(( $(date +%s%N) / 1000000 )); }
# wait_for FILE PATTERN TRIES [CMD...]: until FILE has a line matching PATTERN, run CMD (if any)
# and sleep 0.1 s, up to TRIES times.
wait_for() {
  local file=$1 pattern=$2 tries=$3; shift 3
  while ! grep -q -- "$pattern" "$file" 2>/dev/null; do
    [ $((tries -= 1)) -ge 0 ] || return 1
    [ $# -gt 0 ] && "$@"
    sleep 0.1
  done
}

# 3. python-can (socketcan) receives the frame cansend puts on vcan0, bytes unchanged. Started
#    first: importing can takes seconds under TCG, time the other checks use.
py_t0=$(ms)
pyout=$work/python-can.out
"$here/build/venv/bin/python" -c '
import can
with can.Bus(interface="socketcan", channel="vcan0") as bus:
    print("ready", flush=True)
    msg = bus.recv(timeout=20)
    while msg is not None and msg.arbitration_id != 0x5A1:
        msg = bus.recv(timeout=20)
    print("got none" if msg is None else "got %03X %s" % (msg.arbitration_id, msg.data.hex()), flush=True)
' >"$pyout" 2>&1 &
py_pid=$!

# 1. A burst of 1000 frames (ID 123, 8 bytes, an incrementing counter) from cangen, captured by
#    candump with a 4 MB receive buffer (vcan drops bursts silently past a small one). Frames
#    7FF (capture is up) and 7FE (burst is over) bracket it.
t0=$(ms)
sysctl -q -w net.core.rmem_max=8388608 2>/dev/null
dump=$work/burst.log
stdbuf -oL candump -L -r 4194304 vcan0 >"$dump" 2>"$work/candump.err" &
candump_pid=$!
burst_ok=0
if wait_for "$dump" ' vcan0 7FF#' 100 cansend vcan0 7FF#00 &&
   cangen vcan0 -I 123 -L 8 -D i -g 0 -p 100 -n 1000 &&
   cansend vcan0 7FE#00 && wait_for "$dump" ' vcan0 7FE#' 50; then
  burst_ok=1
fi
kill $candump_pid 2>/dev/null; wait $candump_pid 2>/dev/null
# cangen -D i puts a frame counter in the payload, little-endian: frame k carries k.
frames=0 bad=0
while read -r _ _ frame; do
  [[ $frame == 123#* ]] || continue
  data=${frame#123#}
  [ $(( 16#${data:2:2}${data:0:2} )) = $frames ] || bad=$((bad + 1))
  frames=$((frames + 1))
done <"$dump"
if [ $burst_ok = 1 ] && [ "$frames" = 1000 ] && [ "$bad" = 0 ]; then
  ok "vcan0: 1000-frame burst cangen -> candump, 1000 received in order, none lost ($(( $(ms) - t0 )) ms)"
else
  notok "vcan0: 1000-frame burst: sent=$burst_ok received $frames, $bad out of sequence (capture $dump)"
  head -3 "$dump"; cat "$work/candump.err"
fi

# 2. LCM over udpm on loopback: rig-pingpong's echo and pinger, 1000 round trips of 200 bytes.
t0=$(ms)
url=$(bus_url 7750)
"$bin/rig-pingpong" --echo --idle-s 20 --lcm-url "$url" >"$work/echo.out" 2>&1 &
echo_pid=$!
"$bin/rig-pingpong" --count 1000 --size 200 --lcm-url "$url" --json "$work/pingpong.json" \
  >"$work/ping.out" 2>&1
ping_rc=$?
kill $echo_pid 2>/dev/null; wait $echo_pid 2>/dev/null
stats=$(cat "$work/pingpong.json" 2>/dev/null)
if [ $ping_rc = 0 ] && grep -q '"count": *1000' <<<"$stats" && grep -q '"lost": *0[,}]' <<<"$stats"; then
  ok "LCM udpm on lo: 1000 rig-pingpong round trips, none lost ($stats, $(( $(ms) - t0 )) ms)"
else
  notok "LCM udpm on lo: rig-pingpong exit $ping_rc, stats: ${stats:-none}"
  tail -5 "$work/ping.out" "$work/echo.out"
fi

# 3, continued: python is up (or gives up) now.
wait_for "$pyout" '^ready' 600 && cansend vcan0 5A1#1122334455667788
wait $py_pid
if grep -qx 'got 5A1 1122334455667788' "$pyout"; then
  ok "python-can socketcan on vcan0 received cansend's 5A1#1122334455667788 ($(( $(ms) - py_t0 )) ms from python's start)"
else
  notok "python-can socketcan on vcan0: $(tr '\n' ' ' <"$pyout")"
fi
finish
