# Shared by the integration scripts: TAP-style checks and a private LCM bus per test.
# shellcheck shell=bash
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=${HILRIG_BIN:-$here/build/bin}   # make test: the build being tested (tests/run.sh)
fails=0
ok()    { echo "ok - $*"; }
notok() { echo "not ok - $*"; fails=$((fails + 1)); }
skip()  { echo "ok - $1 # SKIP $2"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else notok "$what"; fi; }
# A port per test (ttl=0: never leaves the host) so parallel runs do not hear each other.
# HILRIG_TEST_PORT_OFFSET moves every test bus, for two checkouts tested side by side.
bus_url() { echo "udpm://239.255.76.67:$(($1 + ${HILRIG_TEST_PORT_OFFSET:-0}))?ttl=0"; }
workdir() { local d=$here/build/tests/work/$1; rm -rf "$d"; mkdir -p "$d"; echo "$d"; }
finish() { exit $((fails > 0)); }
# wait_for_log FILE PATTERN PID [SECONDS]: until FILE holds PATTERN (0), or PID has ended without
# it or SECONDS (10) pass (non-zero): a process started in the background says it is ready.
wait_for_log() {
  local i
  for ((i = 0; i < ${4:-10} * 20; i++)); do
    grep -q "$2" "$1" 2> /dev/null && return 0
    kill -0 "$3" 2> /dev/null || { grep -q "$2" "$1" 2> /dev/null; return; }
    sleep 0.05
  done
  return 1
}
# launch_complete OUT ARGS...: scripts/launch.sh ARGS --out OUT, again (up to 3 times) while
# its log misses states. lcm-logger is one more UDP subscriber and can drop a burst on a loaded
# machine; the tests that read trajectories need the whole of one. Says how many tries it took.
launch_complete() {
  local out=$1 try missing; shift
  for try in 1 2 3; do
    bash "$here/scripts/launch.sh" "$@" --out "$out" || return 1
    local states=$out/log.lcm
    [ -f "$out/states.lcm" ] && states=$out/states.lcm   # lockstep: the plant's own, lossless
    missing=$("$bin/rig-logcsv" "$states" RIG_STATE | awk -F, 'NR > 2 && $2 != p && $2 != p + 1 { g += $2 - p - 1 } { p = $2 } END { print g + 0 }')
    [ "$missing" = 0 ] && { [ $try -gt 1 ] && echo "# $out: complete log on try $try"; return 0; }
    echo "# $out: the logger missed $missing states; running again"
  done
  return 1
}

# vcan_inner WHAT TIMEOUT W: runs this script again with --inner W where vcan0 exists
# (scripts/vcan-run.sh: natively, or in a qemu guest), its stdout in W/inner.out; says how it
# ran. When neither way can be had, says so as a skip of WHAT and ends the test. Returns
# vcan-run's status.
vcan_inner() {
  local what=$1 timeout=$2 w=$3 rc
  bash "$here/scripts/vcan-run.sh" --timeout "$timeout" "$(realpath "$0")" --inner "$w" > "$w/inner.out" 2> "$w/vcan-run.err"
  rc=$?
  if [ $rc = 77 ]; then
    skip "$what" "$(sed -n 's/^vcan-run: skip: //p' "$w/vcan-run.err" | head -1)"
    finish
  fi
  grep -h "^vcan-run: qemu\|^vcan-run: native" "$w/vcan-run.err" | sed 's/^/# /'
  return $rc
}

# status_records LOG: the records' health (RIG_STATUS.records, issue 13) of the last RIG_STATUS in
# LOG, one line each: process|events|overflows|overflow_channel|first|last|write_error|failed_channel|failed_seq|unwritten
status_records() {
  PYTHONPATH=$here/build/gen/python python3 - "$1" << 'PY'
import struct, sys
from rig import status_t
b = open(sys.argv[1], "rb").read(); i = 0; last = None
while i + 28 <= len(b):
    sync, num, ts, cl, dl = struct.unpack(">IqqII", b[i:i + 28])
    if sync != 0xEDA1DA01 or i + 28 + cl + dl > len(b): break
    if b[i + 28:i + 28 + cl].endswith(b"RIG_STATUS"): last = b[i + 28 + cl:i + 28 + cl + dl]
    i += 28 + cl + dl
for r in (status_t.decode(last).records if last else []):
    print("|".join(str(v) for v in (r.process, r.events, r.overflows, r.overflow_channel, r.overflow_first_seq,
                                    r.overflow_last_seq, r.write_error, r.failed_channel, r.failed_seq, r.unwritten)))
PY
}
