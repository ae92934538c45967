#!/usr/bin/env bash
# rig-export (issue 13, item 3): a short lockstep run of probe-r1 as MCAP and CSV, read back with
# the mcap package's reader and with Foxglove's own (@mcap/core, in node: what Foxglove and
# Lichtblick open a file with), compared with the LCM log decoded here (export_check.py): channel
# names, schema names, message counts per channel, every 100th message's fields. A log with a
# prefixed SHADOW_ channel carrying NaN and inf, a channel whose CSV columns change, and an event
# of a foreign type. Bad input (a
# missing file, random bytes, a truncated log, an empty file, a folder without log.lcm, a
# message that does not decode): one line naming the file, exit 1, no output left behind.
source "$(dirname "$0")/common.bash"
w=$(workdir export)
py=$here/build/venv/bin/python
export_tool=$bin/rig-export
[ -e "$export_tool" ] || export_tool=$here/tools/export/rig-export.py
if ! "$py" -c 'import mcap' 2> /dev/null; then
  skip "rig-export MCAP" "build/venv has no mcap package (scripts/install-deps.sh installs it)"
  finish
fi
url=$(bus_url 7781)
run=$w/run
launch_complete "$run" probe-r1 --lockstep --duration 1 --lcm-url "$url" > "$w/launch.out" 2>&1 ||
  { notok "launch probe-r1 --lockstep: $(tail -1 "$w/launch.out")"; finish; }

# --- a run folder ---------------------------------------------------------------------------
start=$(date +%s%N)
"$py" "$export_tool" "$run" --mcap "$w/run.mcap" --csv "$w/csv" > "$w/export.out" 2> "$w/export.err"; rc=$?
ms=$((($(date +%s%N) - start) / 1000000))
echo "# $(cat "$w/export.out") in $ms ms; $(wc -c < "$w/run.mcap") bytes of MCAP for $(wc -c < "$run/log.lcm") of log"
check "rig-export RUN --mcap --csv: exit 0 ($rc)" test $rc = 0
# launch.sh's logger takes only the rig's channels (prefix + RIG_*): its own self test is not in
# the log, so nothing is skipped here (a foreign type is, below)
check "nothing skipped: the run's log holds only the rig's channels" bash -c "! grep -q skipped '$w/export.err'"
check_export() { PYTHONPATH=$here/tests/integration "$py" "$here/tests/integration/export_check.py" "$@"; }
# Foxglove's own reader (@mcap/core; scripts/install-deps.sh puts it in build/node)
fox=()
if NODE_PATH=$here/build/node/node_modules node "$here/tests/integration/foxglove/mcap_check.js" "$w/run.mcap" \
  > "$w/foxglove.json" 2> "$w/foxglove.err"; then
  fox=("$w/foxglove.json")
  echo "# Foxglove's reader: $(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print(d["stream_records"], "records,", d["stream_messages"], "messages, every CRC checked")' "$w/foxglove.json")"
else
  notok "Foxglove's MCAP reader (@mcap/core) reads the file: $(head -c 300 "$w/foxglove.err")"
fi
check_export "$run/log.lcm" "$w/run.mcap" "$w/csv" "${fox[@]}" || fails=$((fails + 1))
check "the MCAP file is readable by others (umask, not mkstemp's 0600)" test "$(stat -c %a "$w/run.mcap")" = 644
check "build/bin/rig-export runs the venv's python for --mcap" \
  bash -c "[ ! -e '$bin/rig-export' ] || '$bin/rig-export' '$run' --mcap '$w/again.mcap' > /dev/null 2>&1"
check "the same log gives the same MCAP, byte for byte" cmp -s "$w/run.mcap" "$w/again.mcap"

# --- prefixed SHADOW_ channel (NaN, inf, no seal) and a foreign event -------------------------
PYTHONPATH=$here/build/gen/python "$py" - "$run/log.lcm" "$w/shadow.lcm" <<'EOF'
import math, struct, sys
from rig import force_t, joint_target_t
src, dst = sys.argv[1:3]
blob = open(src, "rb").read()
def event(number, stamp, channel, data):
    return struct.pack(">IqqII", 0xEDA1DA01, number, stamp, len(channel), len(data)) + channel.encode() + data
t = joint_target_t()
t.utime, t.seq, t.next_utime, t.num_joints = 5000, 7, 6000, 1
t.position, t.velocity, t.acceleration = [1.25], [math.nan], [math.inf]
extra = event(1 << 40, 1797000000000000, "EXPERT_SHADOW_RIG_JOINT_TARGET", t.encode())
extra += event((1 << 40) + 1, 1797000000000001, "OTHER_TOOL", bytes(range(40)))
for k, names in enumerate((["tip_x"], ["tip_x", "tip_y"])):  # the CSV's columns change
    f = force_t()
    f.utime, f.seq, f.num_values, f.name, f.value = 7000 + k, k, len(names), names, [0.5 + k] * len(names)
    extra += event((1 << 40) + 2 + k, 1797000000000002 + k, "EXPERT_RIG_FORCE", f.encode())
open(dst, "wb").write(blob + extra)
EOF
"$py" "$export_tool" "$w/shadow.lcm" --mcap "$w/shadow.mcap" --csv "$w/shadow-csv" > /dev/null 2> "$w/shadow.err"; rc=$?
check "a log with EXPERT_SHADOW_RIG_JOINT_TARGET and a foreign event: exit 0 ($rc)" test $rc = 0
check "the foreign event is skipped and said" grep -q 'skipped 1 events on OTHER_TOOL' "$w/shadow.err"
echo "# the prefixed SHADOW_ channel, found by fingerprint:"
check_export "$w/shadow.lcm" "$w/shadow.mcap" "$w/shadow-csv" | sed 's/^\(not \)\{0,1\}ok - /&shadow log: /' > "$w/shadow.check"
cat "$w/shadow.check"
fails=$((fails + $(grep -c '^not ok' "$w/shadow.check")))
check "its CSV says nan and inf as such" grep -q ',1.25,nan,inf$' "$w/shadow-csv/EXPERT_SHADOW_RIG_JOINT_TARGET.csv"
printf 'log_time_us,utime,seq,num_values,tip_x.value,tip_y.value\n%s\n%s\n' 1797000000000002,7000,0,1,0.5, \
  1797000000000003,7001,1,2,1.5,1.5 > "$w/force.expected"
check "a channel whose columns change: their union, blank where a message had none" \
  cmp -s "$w/force.expected" "$w/shadow-csv/EXPERT_RIG_FORCE.csv"

# --- bad input ------------------------------------------------------------------------------
head -c 4096 /dev/urandom > "$w/random.lcm"
: > "$w/empty.lcm"
mkdir -p "$w/norun"
"$py" - "$run/log.lcm" "$w/truncated.lcm" "$w/damaged.lcm" <<'EOF'
import struct, sys
src, truncated, damaged = sys.argv[1:4]
blob = open(src, "rb").read()
at, starts = 0, []
while at < len(blob):
    starts.append(at)
    clen, dlen = struct.unpack_from(">II", blob, at + 20)
    at += 28 + clen + dlen
open(truncated, "wb").write(blob[:starts[len(starts) // 2] + 40])  # cut inside an event half way
# a RIG_STATE that ends after its seq: its fingerprint, then too few bytes
state = next(s for s in starts if blob[s + 28:s + 37] == b"RIG_STATE")
clen, dlen = struct.unpack_from(">II", blob, state + 20)
head = blob[state:state + 28 + clen + 8 + 16]
head = head[:24] + struct.pack(">I", 8 + 16) + head[28:]
open(damaged, "wb").write(blob[:state] + head + blob[state:])
EOF
bad() {  # bad WHAT INPUT PATTERN: one line naming INPUT matching PATTERN, exit 1, no output left
  local what=$1 input=$2 pattern=$3 out=$w/out-$1
  rm -rf "$out"; mkdir -p "$out"
  "$py" "$export_tool" "$input" --mcap "$out/run.mcap" --csv "$out/csv" > "$out/stdout" 2> "$out/stderr"
  local rc=$? lines
  lines=$(wc -l < "$out/stderr")
  echo "# $what: $(cat "$out/stderr")"
  check "$what: exit 1 ($rc), one line ($lines) naming the file: $pattern" \
    bash -c "[ $rc = 1 ] && [ $lines = 1 ] && grep -q -- '$input.*$pattern' '$out/stderr'"
  check "$what: no output left ($(ls -A "$out" | grep -v '^std' | tr '\n' ' '))" \
    test -z "$(ls -A "$out" | grep -v '^std')"
}
bad missing "$w/none.lcm" "No such file or directory"
bad random "$w/random.lcm" "no LCM sync word at byte 0 (not an LCM log)"
bad truncated "$w/truncated.lcm" "truncated: the event at byte [0-9]* (after [0-9]* whole events) is cut off"
bad empty "$w/empty.lcm" "empty: no LCM events"
bad norun "$w/norun" "a folder without log.lcm"
bad damaged "$w/damaged.lcm" "event [0-9]* (RIG_STATE, byte [0-9]*): does not decode as rig.state_t"

"$py" "$export_tool" "$w/truncated.lcm" --partial --csv "$w/partial" > /dev/null 2> "$w/partial.err"; rc=$?
whole=$(sed -n 's/.*exported the \([0-9]*\) before it/\1/p' "$w/partial.err")
check "--partial: a truncated log exports its ${whole:-?} whole events with a warning (exit $rc)" \
  bash -c "[ $rc = 0 ] && [ -n '$whole' ] && [ -s '$w/partial/RIG_STATE.csv' ]"
finish
