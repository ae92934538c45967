#!/usr/bin/env bash
# Nothing lost in real time (issue 13): every process records what it publishes (--record,
# lib/core/record.h) and launch.sh merges the records into the run's log.lcm.
#  - 20 s of probe-r1 in real time, teleop looping its script, beside two CPU hogs: the merged
#    log holds every state the plant published (its seq gaps are the ticks it slept through, as
#    its stats count them), every command (no gap) and every target teleop sent; lcm-logger's
#    own count beside it;
#  - the records on a full disk (a 2 MB tmpfs): each process says the write error once with what
#    is lost (stderr, and RIG_STATUS.records: the controller's own and the plant's), the loop goes
#    on to the end, the record is readable up to the error and record.json says where it ends;
#  - bad input to rig-logmerge --records: one line naming the file, exit 1, nothing left behind
#    (a record of another run among them: none of its events in this run's bus log); a record of
#    this run cut short passes.
source "$(dirname "$0")/common.bash"
w=$(workdir record_rt)
url=$(bus_url 7781)
hogs=()
stop_hogs() { for p in "${hogs[@]}"; do kill "$p" 2> /dev/null; done; hogs=(); }
trap 'stop_hogs; umount "$w/small" 2>/dev/null' EXIT
# a run before this one (its records are another run's to this one's bus log)
bash "$here/scripts/launch.sh" probe-r1 --lockstep --duration 1 --no-logger --no-teleop --out "$w/previous" \
  --lcm-url "$url" --set controller.start_enabled=true > "$w/previous.out" 2>&1 ||
  notok "a lockstep run before: $(tail -1 "$w/previous.out")"
for _ in 1 2; do sh -c 'while :; do :; done' & hogs+=($!); done

run() { # run OUT [launch options]: 20 s of probe-r1 in real time, the scan looped
  local out=$1; shift
  bash "$here/scripts/launch.sh" probe-r1 --out "$out" --lcm-url "$url" --duration 20 \
    --set controller.start_enabled=true --set teleop.loop=true "$@"
}
channel() { # channel RECORD_JSON CHANNEL FIELD
  python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["channels"].get(sys.argv[2],{}).get(sys.argv[3],0))' "$@"
}
plant_json() { sed -n "s/.*\"$2\":\([0-9]*\).*/\1/p" "$1/plant.json" | head -1; }

run "$w/rt" 2> "$w/rt.err"; rc=$?
r=$w/rt
states=$(plant_json "$r" states) missed=$(plant_json "$r" missed)
published=$((states - missed))
commands=$(sed -n 's/^rig-controller: \([0-9]*\) commands.*/\1/p' "$r/controller.log")
targets=$(sed -n 's/^rig-teleop: .* after \([0-9]*\) targets/\1/p' "$r/teleop.log")
n_state=$(channel "$r/record.json" RIG_STATE events) gap_state=$(channel "$r/record.json" RIG_STATE seq_missing)
n_cmd=$(channel "$r/record.json" RIG_COMMAND events) gap_cmd=$(channel "$r/record.json" RIG_COMMAND seq_gaps)
n_tgt=$(channel "$r/record.json" RIG_JOINT_TARGET events)
logger_states=$(python3 - "$r/bus.lcm" << 'EOF'
import struct, sys
b = open(sys.argv[1], "rb").read(); i = 0; n = {}
while i + 28 <= len(b):
    sync, num, ts, cl, dl = struct.unpack(">IqqII", b[i:i + 28])
    if sync != 0xEDA1DA01 or i + 28 + cl + dl > len(b): break
    ch = b[i + 28:i + 28 + cl].decode(); n[ch] = n.get(ch, 0) + 1; i += 28 + cl + dl
print(n.get("RIG_STATE", 0), n.get("RIG_COMMAND", 0), n.get("RIG_JOINT_TARGET", 0))
EOF
)
high=$(sed -n 's/.*"high_water":\([0-9]*\).*/\1/p' "$r/plant.json")
echo "# 20 s, 2 hogs: plant $states ticks, $missed slept through, $published published; merged log: $n_state states" \
  "($gap_state seq missing), $n_cmd commands ($gap_cmd gaps), $n_tgt targets of $targets; lcm-logger's log" \
  "(states commands targets): $logger_states; the plant's ring high-water mark $high bytes"
check "real time: launch exit 0 ($rc)" test "$rc" = 0
check "real time: every state the plant published is in log.lcm ($n_state of $published)" test "$n_state" = "$published"
check "real time: the states' seq gaps are the ticks the plant slept through ($gap_state, $missed)" \
  test "$gap_state" = "$missed"
check "real time: every command ($n_cmd of $commands), without a gap ($gap_cmd)" \
  bash -c "[ '$n_cmd' = '$commands' ] && [ '$gap_cmd' = 0 ]"
check "real time: every target teleop sent ($n_tgt of $targets)" test "$n_tgt" = "${targets:-x}"
check "real time: log.lcm plays with lcm-logplayer" bash -c \
  "timeout 5 lcm-logplayer --lcm-url='$(bus_url 7782)' --speed=100 '$r/log.lcm' > /dev/null 2>&1; [ \$? -ne 1 ]"
check "real time: rig-logcsv reads log.lcm whole" bash -c "'$bin/rig-logcsv' '$r/log.lcm' RIG_STATE > /dev/null"

# bad input: one line naming the file, exit 1, nothing left behind
bad() { # bad WHAT FILE PATTERN [MERGE OPTIONS...]
  local out=$w/bad.lcm
  rm -f "$out" "$out.tmp" "$w/bad.json"
  "$bin/rig-logmerge" --records "$out" --json "$w/bad.json" "${@:4}" "$2" 2> "$w/bad.err"
  local rc=$?
  echo "# $1: $(cat "$w/bad.err")"
  check "rig-logmerge, $1: exit 1, one line naming the file, nothing left" bash -c \
    "[ $rc = 1 ] && [ \$(wc -l < '$w/bad.err') = 1 ] && grep -q -- '$2' '$w/bad.err' && grep -q '$3' '$w/bad.err' &&
     ! [ -e '$out' ] && ! [ -e '$out.tmp' ] && ! [ -e '$w/bad.json' ]"
}
head -c 4000 /dev/urandom > "$w/random.lcm"
head -c 100000 "$r/records/plant.lcm" > "$w/truncated.lcm"
: > "$w/empty.lcm"
"$bin/rig-logmerge" --records "$w/other.lcm" "$w/truncated.lcm" --keep-damaged 2> /dev/null
python3 - "$w/other.lcm" "$w/other_rig.lcm" << 'EOF'
import struct, sys
b = open(sys.argv[1], "rb").read(); out = bytearray(); i = 0
while i + 28 <= len(b):   # the same events on another rig's channel (channel_prefix X_)
    sync, num, ts, cl, dl = struct.unpack(">IqqII", b[i:i + 28]); ch = b"X_" + b[i + 28:i + 28 + cl]
    out += struct.pack(">IqqII", sync, num, ts, len(ch), dl) + ch + b[i + 28 + cl:i + 28 + cl + dl]; i += 28 + cl + dl
open(sys.argv[2], "wb").write(out)
EOF
bad "a missing file" "$w/missing.lcm" "No such file"
bad "random bytes" "$w/random.lcm" "damaged at byte 0"
bad "a truncated log" "$w/truncated.lcm" "damaged at byte"
bad "a log of another rig" "$w/other_rig.lcm" "not a record of this rig"
bad "an empty file" "$w/empty.lcm" "empty\|no events\|damaged"
bad "a record of another run, with this run's bus log" "$w/previous/records/controller.lcm" \
  "none of its [0-9]* sealed events is in .*bus.lcm: a record of another run" --log "$r/bus.lcm"
bad "a plant's record of another run, with this run's bus log" "$w/previous/states.lcm" "a record of another run" \
  --log "$r/bus.lcm"
cp "$r/records/controller.lcm" "$w/controller_copy.lcm"
bad "a record given twice" "$w/controller_copy.lcm" "also in .*controller.lcm: the same record given twice" \
  --log "$r/bus.lcm" "$r/records/controller.lcm"
"$bin/rig-logmerge" --records "$w/short.lcm" --log "$r/bus.lcm" --keep-damaged "$w/truncated.lcm" \
  "$r/records/controller.lcm" 2> "$w/short.err"; rc=$?
check "rig-logmerge: a record of this run cut short (a full disk), with its bus log, passes" \
  bash -c "[ $rc = 0 ] || { sed 's/^/# /' '$w/short.err'; false; }"
# the logger's log cut at half the run (its disk full) and a controller started after that (the
# last quarter of this run's controller record): none of its events can be in the log, and none
# is judged (sent after the log ends), so it passes
python3 - "$r/bus.lcm" "$r/records/controller.lcm" "$w/bus_cut.lcm" "$w/late_controller.lcm" << 'EOF'
import struct, sys
def cut(src, dst, keep):
    b = open(src, "rb").read(); spans = []; i = 0
    while i + 28 <= len(b):
        cl, dl = struct.unpack(">II", b[i + 20:i + 28]); spans.append((i, i + 28 + cl + dl)); i += 28 + cl + dl
    open(dst, "wb").write(b"".join(b[a:e] for a, e in keep(spans)))
cut(sys.argv[1], sys.argv[3], lambda s: s[:len(s) // 2] + [(s[len(s) // 2][0], s[len(s) // 2][0] + 20)])  # torn
cut(sys.argv[2], sys.argv[4], lambda s: s[3 * len(s) // 4:])
EOF
"$bin/rig-logmerge" --records "$w/late.lcm" --log "$w/bus_cut.lcm" --keep-damaged "$w/late_controller.lcm" \
  2> "$w/late.err"; rc=$?
check "rig-logmerge: a record wholly after the end of a damaged bus log passes ($rc: $(tail -1 "$w/late.err"))" \
  test $rc = 0

# the records on a full disk
mkdir -p "$w/small"
if mount -t tmpfs -o size=2m tmpfs "$w/small" 2> /dev/null; then
  run "$w/full" --record-dir "$w/small" 2> "$w/full.err"; rc=$?
  f=$w/full
  cp -r "$w/small" "$w/small.copy"; umount "$w/small"
  full_missed=$(plant_json "$f" missed)
  said=$(cat "$f"/plant.log "$f"/controller.log "$f"/teleop.log | grep -c 'write failed at event')
  grep -h 'write failed at event' "$f"/*.log | sed 's/^/# /'
  check "full disk: launch exits 1 ($rc): what is lost is not silent" test "$rc" = 1
  check "full disk: the plant and the controller each say the write error once ($said lines)" \
    bash -c "[ \$(grep -c 'write failed at event' '$f/plant.log') = 1 ] && [ \$(grep -c 'write failed at event' '$f/controller.log') = 1 ]"
  # After the write error the loop goes on: states published through to the end of the run. The
  # writer thread takes the error and the loop only copies into the ring, so nothing on the loop
  # waits for the disk. Checked without timing: a count of ticks slept through against another
  # run failed on a loaded machine (both counts are the machine's load, not the disk's); the
  # counts are printed beside it.
  at=$(sed -n 's/.*write failed at event [0-9]* (RIG_STATE seq \([0-9]*\)).*/\1/p' "$f/plant.log")
  after=$(python3 - "$f/log.lcm" "${at:-0}" << 'EOF'
import struct, sys
b = open(sys.argv[1], "rb").read(); i = 0; at = int(sys.argv[2]); seqs = set()
while i + 28 <= len(b):
    sync, num, ts, cl, dl = struct.unpack(">IqqII", b[i:i + 28])
    if sync != 0xEDA1DA01 or i + 28 + cl + dl > len(b): break
    if b[i + 28:i + 28 + cl] == b"RIG_STATE": seqs.add(struct.unpack(">q", b[i + 28 + cl + 16:i + 28 + cl + 24])[0])
    i += 28 + cl + dl
after = [k for k in seqs if k >= at]
print(len(after), max(after) if after else -1)
EOF
  )
  read -r published last <<< "$after"
  ticks_after=$((20001 - ${at:-20001}))
  echo "# full disk: from the error at state ${at:-?}: $published of $ticks_after ticks published, the last state seq $last; ticks slept through over the run $full_missed, $missed in the run without"
  check "full disk: the loop goes on after the write error (${published:-0} of $ticks_after states published from seq ${at:-?}, the last $last)" \
    bash -c "[ -n '$at' ] && [ '${published:-0}' -gt $((ticks_after / 2)) ] && [ '${last:--1}' -ge 19900 ]"
  check "full disk: the plant ran its 20 s (states $(plant_json "$f" states))" test "$(plant_json "$f" states)" = 20001
  kept=$("$bin/rig-logcsv" "$w/small.copy/plant.lcm" RIG_STATE 2> /dev/null | tail -n +2 | wc -l)
  written=$(python3 -c 'import json,sys; d=json.load(open(sys.argv[1])); print([x["events"] for x in d["files"] if x["path"].endswith("plant.lcm")][0])' "$f/record.json")
  check "full disk: the plant's record is readable up to the error ($kept states; the merge read $written)" \
    bash -c "[ '$kept' -gt 1000 ] && [ '$kept' = '$written' ]"
  status_records "$f/log.lcm" > "$w/full.records"
  sed 's/^/# RIG_STATUS.records: /' "$w/full.records"
  check "full disk: RIG_STATUS names the plant's write error and the state it ends before (seq ${at:-?})" \
    grep -q "^plant pid [0-9]* id [0-9a-f]*|[0-9]*|0||-1|-1|No space left on device|RIG_STATE|${at:-x}|[1-9]" "$w/full.records"
  check "full disk: RIG_STATUS names the controller's own write error" \
    grep -q "^controller|[0-9]*|0||-1|-1|No space left on device|RIG_\(COMMAND\|STATUS\)|[0-9]*|[0-9]" "$w/full.records"
  check "full disk: record.json says where the records end" grep -q '"ends":"[^"]*damaged at byte\|"ends":"whole"' "$f/record.json"
else
  skip "records on a full disk" "cannot mount a small tmpfs here (not root?)"
fi
stop_hogs
finish
