#!/usr/bin/env bash
# A stalled disk (issue 13): the plant's record is a FIFO that nobody reads for 2.5 s of a 4 s
# real-time run (as a hung network disk would), its ring 64 KiB. The writer blocks; the 1 kHz loop
# does not: the ring overflows and every state lost is counted, said once on stderr with the
# channel and seq, on RIG_RECORD and, through the controller, on RIG_STATUS.records. Checked
# exactly, not against timing: the states the record holds plus those counted lost are the
# states the plant published.
source "$(dirname "$0")/common.bash"
w=$(workdir record_stall)
mkdir -p "$w/records"
mkfifo "$w/records/plant.lcm"
exec 3<> "$w/records/plant.lcm" # a reader that never reads: open(2) does not block, write(2) will
(exec 3>&-; sleep 2.5; cat "$w/records/plant.lcm" > "$w/drained.lcm") &
drainer=$!
bash "$here/scripts/launch.sh" probe-r1 --out "$w/run" 3>&- --lcm-url "$(bus_url 7785)" --duration 4 \
  --record-dir "$w/records" --set record.ring_bytes=65536 --set controller.start_enabled=true 2> "$w/launch.err"
rc=$?
exec 3>&- # the run is over: the drainer sees the end of the FIFO
wait "$drainer"
r=$w/run
json() { sed -n "s/.*\"$1\":\([0-9-]*\).*/\1/p" "$r/plant.json" | head -1; }
states=$(json states) missed=$(json missed) overflows=$(json overflows) first=$(json lost_first_seq)
published=$((states - missed))
kept=$("$bin/rig-logcsv" "$w/drained.lcm" RIG_STATE 2> /dev/null | tail -n +2 | wc -l)
said=$(grep -c 'events lost from' "$r/plant.log")
grep 'ring full\|events lost' "$r/plant.log" | sed 's/^/# /'
echo "# plant: $states ticks, $missed slept through, $published published; its record holds $kept, $overflows counted lost from seq $first"
check "launch exits 1 ($rc): the record lost states" test "$rc" = 1
check "the plant ran its 4 s ($states ticks)" test "$states" = 4001
check "states lost were counted: the record's plus the lost are the published ($kept + $overflows = $published)" \
  bash -c "[ '$overflows' -gt 0 ] && [ \$(($kept + $overflows)) = '$published' ]"
check "the plant says the overflow once, with the channel and the first seq lost ($said), and the total at exit" \
  bash -c "[ '$said' = 1 ] && grep -q 'ring full (65536 bytes): events lost from RIG_STATE seq $first on' '$r/plant.log' &&
           grep -q '$overflows events lost, the ring full (65536 bytes): RIG_STATE seq $first to [0-9]* among them' '$r/plant.log'"
check "the record is a log every tool reads up to its end" bash -c "'$bin/rig-logcsv' '$w/drained.lcm' RIG_STATE > /dev/null"
status_records "$r/bus.lcm" > "$w/records.txt"
sed 's/^/# RIG_STATUS.records: /' "$w/records.txt"
check "RIG_STATUS names the plant's lost states: RIG_STATE from seq $first, as many as it counted by then" \
  awk -F'|' -v first="$first" -v total="$overflows" \
  '$1 ~ /^plant pid/ && $3 > 0 && $3 <= total && $4 == "RIG_STATE" && $5 == first && $6 >= $5 { ok = 1 } END { exit !ok }' \
  "$w/records.txt"
check "RIG_STATUS carries the controller's own record, nothing lost" grep -q '^controller|[1-9][0-9]*|0||-1|-1||' "$w/records.txt"
check "RIG_STATUS carries teleop's record" grep -q '^teleop pid [0-9]* id [0-9a-f]*|' "$w/records.txt"
finish
