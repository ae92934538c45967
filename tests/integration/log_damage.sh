#!/usr/bin/env bash
# One policy for a damaged LCM log (lib/core/logread.h): rig-logcsv, rig-summary and
# rig-logmerge print the same line for the same damage: where it starts (byte offset, worked
# out here by walking the log's headers) and how many events were read before it. A torn last
# event leaves the events before it in use; a file damaged from its first byte is not a log.
source "$(dirname "$0")/common.bash"
w=$(workdir log_damage)
url=$(bus_url 7718)

bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/run" --lcm-url "$url" --duration 0.5 \
     --set controller.start_enabled=true > "$w/run.out" 2>&1 || notok "the run ($(tail -1 "$w/run.out"))"
log=$w/run/log.lcm
# the log's size, its last event's offset and the count of events before it, from the format
read -r size last before <<< "$(python3 - "$log" <<'PY'
import struct, sys
b = open(sys.argv[1], "rb").read()
off, n, starts = 0, 0, []
while off + 28 <= len(b):
    sync, _, _, clen, dlen = struct.unpack(">IqqII", b[off:off + 28])
    assert sync == 0xEDA1DA01
    starts.append(off)
    off += 28 + clen + dlen
print(len(b), starts[-1], len(starts) - 1)
PY
)"
echo "# $log: $size bytes, last event at byte $last after $before events"
head -c $((size - 5)) "$log" > "$w/torn.lcm"
head -c 20000 /dev/urandom > "$w/noise.lcm"
printf '\x12\x34\x56\x78' | dd of="$w/noise.lcm" conv=notrunc status=none   # never the sync word by chance

damage() { sed -n "s/^rig-$1: \(.*damaged at.*\)/\1/p" "$w/$1.err"; }   # damage TOOL: its line, unprefixed
lines() {   # lines FILE: per tool, its exit status and damage line
  "$bin/rig-logcsv" "$1" RIG_STATE > "$w/csv.out" 2> "$w/logcsv.err"; echo "logcsv $? $(damage logcsv)"
  "$bin/rig-summary" --log "$1" > /dev/null 2> "$w/summary.err"; echo "summary $? $(damage summary)"
  "$bin/rig-logmerge" "$1" "$w/merged.lcm" 2> "$w/logmerge.err"; echo "logmerge $? $(damage logmerge)"
}
same() { test "$(cut -d' ' -f"$2"- "$1" | sort -u | wc -l)" = 1; }   # same FILE FIELD: one line from FIELD on
lines "$w/torn.lcm" > "$w/torn.txt"
sed 's/^/# /' "$w/torn.txt"
want="$w/torn.lcm: damaged at byte $last after $before events: truncated:"
check "a torn last event: the three tools print the same line, at byte $last after $before events" \
  bash -c "$(declare -f same); same '$w/torn.txt' 3 && cut -d' ' -f3- '$w/torn.txt' | head -1 | grep -qF '$want'"
"$bin/rig-logcsv" "$log" RIG_STATE > "$w/full.csv"
check "a torn last event: the events before it are used (logcsv and logmerge exit 0, the states but the torn one)" \
  bash -c "grep -q '^logcsv 0 ' '$w/torn.txt' && grep -q '^logmerge 0 ' '$w/torn.txt' &&
           head -n \$(wc -l < '$w/csv.out') '$w/full.csv' | cmp -s - '$w/csv.out' &&
           test \$(wc -l < '$w/csv.out') -ge \$((\$(wc -l < '$w/full.csv') - 1))"
check "a torn last event: rig-summary reads the run (exit 0)" grep -q '^summary 0 ' "$w/torn.txt"

lines "$w/noise.lcm" > "$w/noise.txt"
sed 's/^/# /' "$w/noise.txt"
want="$w/noise.lcm: damaged at byte 0 after 0 events: bad sync word 0x12345678 (not an LCM log?)"
check "noise: the three tools print the same line, at byte 0 after 0 events, and exit 1" \
  bash -c "$(declare -f same); same '$w/noise.txt' 2 && cut -d' ' -f2- '$w/noise.txt' | head -1 | grep -qxF '1 $want'"
# D8: whole events whose message is hostile (lcm-gen's decoders crashed rig-logcsv and rig-summary
# on them, and scripts/replay.sh then gave an empty reason). The fifth RIG_STATE of the log is
# altered in place (the log stays well formed): each tool names the event (number, channel) and
# the field and exits 1; replay.sh says the same and exits 2.
read -r nth_event nth_len <<< "$(python3 - "$log" "$w" <<'PY'
import struct, sys
log, w = sys.argv[1], sys.argv[2]
b = bytearray(open(log, "rb").read())
off, states = 0, []
while off + 28 <= len(b):
    _, num, _, clen, dlen = struct.unpack(">IqqII", b[off:off + 28])
    if b[off + 28:off + 28 + clen] == b"RIG_STATE":
        states.append((off + 28 + clen, num, dlen))
    off += 28 + clen + dlen
data, num, dlen = states[4]
if dlen >= 65 and b[data + dlen - 65:data + dlen - 61] == b"HRS1":
    dlen -= 65   # its seal (lib/core/seal.h), which the readers cut off before decoding
# hash 8, utime 8, seq 8, backend 1: num_joints at 25, then joint_name[0]'s length and text
name_len = struct.unpack(">i", b[data + 29:data + 33])[0]
cases = {
    "count-1": (25, struct.pack(">i", -1)),
    "count2^31-1": (25, struct.pack(">i", 2**31 - 1)),
    "name-1": (29, struct.pack(">i", -1)),
    "name2^31-1": (29, struct.pack(">i", 2**31 - 1)),
    "nameunended": (33 + name_len - 1, b"x"),
}
for name, (at, patch) in cases.items():
    c = bytearray(b)
    c[data + at:data + at + len(patch)] = patch
    open(f"{w}/{name}.lcm", "wb").write(c)
print(num, dlen)
PY
)"
declare -A want_why=(
  [count-1]="num_joints: count -1 outside 0..8 (at byte 25 of $nth_len)"
  [count2^31-1]="num_joints: count 2147483647 outside 0..8 (at byte 25 of $nth_len)"
  [name-1]="joint_name: string length -1 outside 1..16 (at byte 29 of $nth_len)"
  [name2^31-1]="joint_name: string length 2147483647 outside 1..16 (at byte 29 of $nth_len)"
  [nameunended]="joint_name: string of "
)
for c in count-1 count2^31-1 name-1 name2^31-1 nameunended; do
  f=$w/$c.lcm
  want="$f: event $nth_event on RIG_STATE does not decode as rig_state_t: ${want_why[$c]}"
  "$bin/rig-logcsv" "$f" RIG_STATE > /dev/null 2> "$w/$c.logcsv.err"; csv=$?
  "$bin/rig-summary" --log "$f" > /dev/null 2> "$w/$c.summary.err"; sum=$?
  "$bin/rig-logmerge" "$f" "$w/merged.lcm" 2> "$w/$c.logmerge.err"; merge=$?
  bash "$here/scripts/replay.sh" "$f" --lcm-url "$(bus_url 7719)" > /dev/null 2> "$w/$c.replay.err"; replay=$?
  echo "# $c: logcsv $csv, summary $sum, logmerge $merge, replay $replay: $(head -1 "$w/$c.replay.err")"
  check "a RIG_STATE with $c: rig-logcsv, rig-summary and rig-logmerge name event $nth_event, RIG_STATE and the field, exit 1" \
    bash -c "[ $csv = 1 ] && [ $sum = 1 ] && [ $merge = 1 ] &&
             grep -qF 'rig-logcsv: $want' '$w/$c.logcsv.err' && grep -qF 'rig-summary: $want' '$w/$c.summary.err' &&
             grep -qF 'rig-logmerge: $want' '$w/$c.logmerge.err'"
  check "a RIG_STATE with $c: scripts/replay.sh gives the reason, exit 2" \
    bash -c "[ $replay = 2 ] && grep -qF 'replay: $f: not a log of a run: rig-logcsv: $want' '$w/$c.replay.err'"
done
finish
