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
finish
