#!/usr/bin/env bash
# rig-pingpong --period-us (issue 14): a bad period is a usage error (exit 2, one line naming the
# option and the value) before anything opens the bus; a paced run gets every pong back, says its
# period and counts its missed deadlines in the JSON. Facts only: nothing here depends on timing
# (a period of 1 us cannot be kept by any round trip, so every deadline after the first is missed).
source "$(dirname "$0")/common.bash"
w=$(workdir pingpong_paced)
url=$(bus_url 7750)

for bad in 0 -5 abc 12x 1000001 99999999999999999999999 ""; do
  "$bin/rig-pingpong" --count 10 --size 64 --period-us "$bad" --lcm-url "$url" > "$w/out" 2> "$w/err"; rc=$?
  first=$(head -n 1 "$w/err")
  check "--period-us '$bad': exit 2 ($rc), first line names the option and the value: $first" \
    test "$rc" = 2 -a "$first" = "rig-pingpong: --period-us wants an integer in 1..1000000: $bad"
  check "--period-us '$bad': that is the only line naming --period-us with the value, nothing on stdout" \
    test "$(grep -c -- "--period-us wants" "$w/err")" = 1 -a ! -s "$w/out"
done
"$bin/rig-pingpong" --echo --period-us 1000 --lcm-url "$url" > /dev/null 2> "$w/err"; rc=$?
check "--echo --period-us: exit 2 ($rc), says the echo takes none" \
  bash -c "[ $rc = 2 ] && [ \"\$(head -n 1 '$w/err')\" = 'rig-pingpong: --echo takes no --period-us' ]"

"$bin/rig-pingpong" --echo --idle-s 10 --lcm-url "$url" > "$w/echo.out" 2>&1 &
echo_pid=$!
# field FILE EXPR: a value of the JSON, by a Python expression on j
field() { python3 -c 'import json, sys; j = json.load(open(sys.argv[1])); print(eval(sys.argv[2]))' "$1" "$2"; }
# pinger NAME N ARGS...: N pings into NAME.json / NAME.out, its exit status in rc
pinger() {
  local name=$1 count=$2; shift 2
  "$bin/rig-pingpong" --count "$count" --lcm-url "$url" --json "$w/$name.json" "$@" > "$w/$name.out" 2>&1
  rc=$?
  echo "# $(cat "$w/$name.out")"
}

n=200
pinger paced $n --size 200 --period-us 2000
check "paced every 2000 us: exit 0 ($rc), $n pongs for $n pings, none lost" \
  test "$rc" = 0 -a "$(field "$w/paced.json" '(j["count"], j["sent"], j["lost"])')" = "($n, $n, 0)"
check "paced: the JSON holds its period, a missed count and the send lateness of every ping" \
  test "$(field "$w/paced.json" '(j["period_us"], type(j["missed"]) is int and j["missed"] >= 0, j["lateness"]["count"])')" \
    = "(2000, True, $n)"
check "paced: stdout says the period and the missed deadlines" grep -q "paced every 2000 us: missed [0-9]* deadlines" "$w/paced.out"

n=50
pinger tight $n --size 64 --period-us 1
check "paced every 1 us: exit 0 ($rc), $n pongs, every deadline after the first missed (>= $((n - 1)))" \
  test "$rc" = 0 -a "$(field "$w/tight.json" '(j["count"], j["lost"], j["missed"] >= '$((n - 1))')')" = "($n, 0, True)"

pinger b2b $n --size 64
check "back to back (no --period-us): exit 0 ($rc), $n pongs, the JSON as before (no period, no missed)" \
  test "$rc" = 0 -a "$(field "$w/b2b.json" '(j["count"], "period_us" in j, "missed" in j)')" = "($n, False, False)"
kill -TERM $echo_pid 2> /dev/null
wait $echo_pid 2> /dev/null
finish
