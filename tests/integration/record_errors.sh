#!/usr/bin/env bash
# What is lost on a full disk is said when it happens, with its reason (issue 12, D12):
#  - the plant's --record: the first failed write named with errno and the state number, and
#    the run stops there with exit 1 (a lockstep run's record is its product: it is not gone on
#    without); what is on disk is every state before it;
#  - the logger of scripts/launch.sh: its errors on launch's stderr as they come (its own log is
#    on the full disk too), and the launch exits 1 — also when lcm-logger goes on after a failed
#    write (a file size limit: EFBIG) and would have ended "cleanly" on our SIGTERM.
source "$(dirname "$0")/common.bash"
w=$(workdir record_errors)
url=$(bus_url 7773)
plant() {   # plant RECORD: a 2 s open-loop lockstep run of probe-r1
  "$bin/rig-plant" --config "$here/config/probe-r1.yaml" --lockstep --open-loop --lcm-url "$url" \
    --set plant.duration_s=2 --record "$1" 2> "$w/plant.err"
}

plant /dev/full; rc=$?
echo "# $(grep -- --record "$w/plant.err")"
check "--record on a full disk: exit 1 ($rc), said at state 0 with errno" \
  bash -c "[ $rc = 1 ] && grep -q 'rig-plant: --record /dev/full: state 0: write failed: No space left on device; stopping' '$w/plant.err'"
check "--record on a full disk: the run stops there (1 tick, not 2001)" grep -q "rig-plant: 1 ticks" "$w/plant.err"

# a file size limit of 16 KiB: the write that crosses it fails (EFBIG; SIGXFSZ ignored)
(trap '' XFSZ; ulimit -f 16; plant "$w/states.lcm"); rc=$?
n=$(sed -n 's/.*--record .*: state \([0-9]*\): write failed: File too large; stopping/\1/p' "$w/plant.err")
kept=$("$bin/rig-logcsv" "$w/states.lcm" RIG_STATE 2> "$w/logcsv.err" | tail -n +2 | wc -l)
echo "# $(grep -- --record "$w/plant.err"); the record holds $kept states"
check "--record past a file size limit: exit 1 ($rc), said at the state that failed (${n:-none}) with errno" \
  bash -c "[ $rc = 1 ] && [ '${n:-0}' -gt 10 ]"
check "--record past a file size limit: the record holds every state before it ($kept of ${n:-?})" test "$kept" = "${n:-x}"

launch() {   # launch OUT: 2 s of probe-r1 in real time, the logger included
  bash "$here/scripts/launch.sh" probe-r1 --out "$1" --lcm-url "$url" --duration 2 --no-teleop \
    --set controller.start_enabled=true
}
(trap '' XFSZ; ulimit -f 40; launch "$w/efbig") 2> "$w/efbig.err"; rc=$?
sed 's/^/# /' "$w/efbig.err" | head -3
check "logger past a file size limit: launch exits 1 ($rc)" test "$rc" = 1
check "logger past a file size limit: its reason on launch's stderr" \
  grep -q "launch: logger: lcm_eventlog_write_event: File too large" "$w/efbig.err"
check "logger past a file size limit: launch says the log may miss events" grep -q "launch: logger failed" "$w/efbig.err"

# a full disk: a 64 KiB tmpfs where the system lets us mount one
mkdir -p "$w/small"
if mount -t tmpfs -o size=64k tmpfs "$w/small" 2> /dev/null; then
  trap 'umount "$w/small" 2>/dev/null' EXIT
  launch "$w/small/run" 2> "$w/full.err"; rc=$?
  umount "$w/small"
  sed 's/^/# /' "$w/full.err" | head -3
  check "logger on a full disk: launch exits 1 ($rc), the logger's reason on its stderr" \
    bash -c "[ $rc = 1 ] && grep -q 'launch: logger: lcm_eventlog_write_event: No space left on device' '$w/full.err'"
  check "logger on a full disk: its exit status named" grep -q "launch: logger (pid [0-9]*) failed with status 1" "$w/full.err"
else
  skip "logger on a full disk" "cannot mount a small tmpfs here (not root)"
fi
finish
