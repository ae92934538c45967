#!/usr/bin/env bash
# Bad rig files and bad usage, through the real binaries: each error is one line on stderr that
# names the file, the key and the value, and the exit status is 2.
source "$(dirname "$0")/common.bash"
w=$(workdir config_errors)
good=$here/config/probe-r1.yaml

expect_error() {   # expect_error WHAT PROGRAM FILE PATTERN... : exit 2, one line, every pattern in it
  local what=$1 prog=$2 file=$3; shift 3
  "$bin/$prog" --config "$file" --print-config > /dev/null 2> "$w/err.txt"; local rc=$?
  local lines; lines=$(wc -l < "$w/err.txt")
  local missing=""
  for p in "$@"; do grep -qF -- "$p" "$w/err.txt" || missing+=" '$p'"; done
  echo "# $prog: $(cat "$w/err.txt")"
  check "$what: $prog exits 2 ($rc), one line ($lines), names$*${missing:+ (missing$missing)}" \
    test "$rc" = 2 -a "$lines" = 1 -a -z "$missing"
}

sed 's/^    resistance: 4.1 /    resistnce: 4.1 /' "$good" > "$w/typo.yaml"
sed '/^    inductance:/d' "$good" > "$w/missing.yaml"
sed 's/^  watchdog_us: 5000 /  watchdog_us: five /' "$good" > "$w/wrongtype.yaml"
sed 's/^  watchdog_us: 5000 /  watchdog_us: 500 /' "$good" > "$w/shortwatchdog.yaml"
sed 's/^    supply_voltage: 24.0 /    supply_voltage: -24 /' "$good" > "$w/range.yaml"
sed 's/^  start_enabled: false /  start_enabled: maybe /' "$good" > "$w/bool.yaml"
printf 'rig:\n  name: "probe\n  joint: R1\n' > "$w/broken.yaml"
sed 's/^  lead_us: 10000$/  lead_us: 999000/' "$good" > "$w/longlead.yaml"
sed 's/^\(  watchdog_us: 5000 .*\)$/\1\n  max_force: -5/' "$good" > "$w/negforce.yaml"

for prog in rig-plant rig-controller rig-teleop; do
  expect_error "typo'd key" $prog "$w/typo.yaml" "$w/typo.yaml:" "model.motor.resistnce" "4.1" "did you mean 'model.motor.resistance'"
done
expect_error "missing key" rig-plant "$w/missing.yaml" "$w/missing.yaml" "model.motor.inductance" "(missing)"
expect_error "wrong-typed value" rig-plant "$w/wrongtype.yaml" "$w/wrongtype.yaml:" "plant.watchdog_us" "five" "not an integer"
for prog in rig-plant rig-controller; do
  expect_error "watchdog under the tick" $prog "$w/shortwatchdog.yaml" "$w/shortwatchdog.yaml:" "plant.watchdog_us = 500" \
    "below the tick (rig.period_us = 1000)"
done
for prog in rig-plant rig-controller rig-teleop; do
  expect_error "target lead bound under the stream's lead" $prog "$w/longlead.yaml" "$w/longlead.yaml:" \
    "controller.max_lead_us = 1000000" "teleop.lead_us = 999000"
done
expect_error "force bound not positive" rig-plant "$w/negforce.yaml" "$w/negforce.yaml:" "plant.max_force" "-5" "out of range"
# the plant's limits on a lost controller (issue 12, W6, W7): not under what they must outlast
sed 's/^  watchdog_us: 5000 /  controller_timeout_us: 4000\n  watchdog_us: 5000 /' "$good" > "$w/earlylatch.yaml"
sed 's/^  lockstep_resend_us: 100000/  lockstep_timeout_us: 1000000\n  lockstep_resend_us: 100000/' "$good" > "$w/impatient.yaml"
for prog in rig-plant rig-controller; do
  expect_error "controller timeout under the watchdog" $prog "$w/earlylatch.yaml" "$w/earlylatch.yaml:" \
    "plant.controller_timeout_us = 4000" "below plant.watchdog_us = 5000"
done
expect_error "lockstep timeout not over the controller's wait" rig-plant "$w/impatient.yaml" "$w/impatient.yaml:" \
  "plant.lockstep_timeout_us = 1000000" "not over controller.lockstep_wait_us = 1000000"
expect_error "out of range" rig-controller "$w/range.yaml" "$w/range.yaml:" "model.motor.supply_voltage" "-24" "out of range"
# the flexarm's number of modes (nu, make bench's scale rows): 1 .. FLEXARM_MAX_MODES = 8
sed 's/^  modes: 3 /  modes: 9 /' "$here/config/flexarm.yaml" > "$w/modes.yaml"
expect_error "flexarm modes out of range" rig-plant "$w/modes.yaml" "$w/modes.yaml:" "model.modes" "9" "out of range [1, 8]"
expect_error "not a boolean" rig-controller "$w/bool.yaml" "$w/bool.yaml:" "controller.start_enabled" "maybe"
expect_error "invalid YAML" rig-plant "$w/broken.yaml" "$w/broken.yaml:" "not valid YAML"
expect_error "no such file" rig-plant "$w/nope.yaml" "$w/nope.yaml" "cannot open"

"$bin/rig-plant" --config "$good" --set plant.watchdog_us=abc --print-config > /dev/null 2> "$w/err.txt"; rc=$?
check "--set with a bad value: exit 2 and names --set, key, value" \
  bash -c "test $rc = 2 && grep -q -- '--set: plant.watchdog_us = abc' '$w/err.txt'"
"$bin/rig-plant" --config "$good" --set plant.nothing=1 > /dev/null 2> "$w/err.txt"; rc=$?
check "--set of an unknown key: exit 2" bash -c "test $rc = 2 && grep -q 'plant.nothing = 1: unknown key' '$w/err.txt'"
"$bin/rig-plant" --config "$good" --set model.motor.supply_voltage=48 --print-config > "$w/out.txt"; rc=$?
check "--set overrides a value" bash -c "test $rc = 0 && grep -qx 'model.motor.supply_voltage = 48' '$w/out.txt'"

"$bin/rig-controller" --bogus > /dev/null 2> "$w/err.txt"; rc=$?
check "unknown option: exit 2, names it" bash -c "test $rc = 2 && grep -q -- '--bogus' '$w/err.txt'"
"$bin/rig-plant" > /dev/null 2> "$w/err.txt"; rc=$?
check "no --config: exit 2" bash -c "test $rc = 2 && grep -q -- '--config' '$w/err.txt'"
for prog in rig-plant rig-controller rig-teleop; do
  "$bin/$prog" --help > "$w/help.txt"; rc=$?
  check "$prog --help: exit 0 with usage" bash -c "test $rc = 0 && grep -q '^usage: $prog' '$w/help.txt'"
done

printf '# a script with a bad row\ntime,R1\n0,0\n0.5,abc\n' > "$w/bad.csv"
"$bin/rig-teleop" --config "$good" --script "$w/bad.csv" > /dev/null 2> "$w/err.txt"; rc=$?
check "teleop: bad script row names file:line, exit 2" bash -c "test $rc = 2 && grep -q '$w/bad.csv:4:' '$w/err.txt'"
printf 'time,R2\n0,0\n' > "$w/joint.csv"
"$bin/rig-teleop" --config "$good" --script "$w/joint.csv" > /dev/null 2> "$w/err.txt"; rc=$?
check "teleop: script for another joint, exit 2" bash -c "test $rc = 2 && grep -q \"'time,R1'\" '$w/err.txt'"

"$bin/rig-plant" --config "$good" --lcm-url "bogus://nowhere" > /dev/null 2> "$w/err.txt"; rc=$?
echo "# $(cat "$w/err.txt" | head -1)"
check "unknown LCM provider: exit 1, names the URL" bash -c "test $rc = 1 && grep -q \"cannot open LCM bus 'bogus://nowhere'\" '$w/err.txt'"
"$bin/rig-plant" --config "$here/config/exo2.yaml" --scenario "$here/config/scenarios/exo2-force-step.yaml" \
  --set plant.duration_s=1.5 --print-config > "$w/out.txt"; rc=$?
check "--scenario overlays its keys; --set still wins" bash -c "test $rc = 0 && grep -qx 'plant.duration_s = 1.5' '$w/out.txt' && grep -q 'plant.scenario = .*exo2-force-step.csv' '$w/out.txt'"
printf 'plant.duraton_s: 3\n' > "$w/bad-scenario.yaml"
"$bin/rig-plant" --config "$here/config/exo2.yaml" --scenario "$w/bad-scenario.yaml" --print-config > /dev/null 2> "$w/err.txt"; rc=$?
check "a scenario with a typo: exit 2, names the key" bash -c "test $rc = 2 && grep -q 'plant.duraton_s = 3: unknown key' '$w/err.txt'"
"$bin/rig-plant" --config "$here/config/exo2.yaml" --scenario "$w/none.yaml" > /dev/null 2> "$w/err.txt"; rc=$?
check "a missing scenario file: exit 2, names it" bash -c "test $rc = 2 && grep -q 'none.yaml: cannot open' '$w/err.txt'"
# --record in real time (issue 13: the loop only copies into the record's ring): a ring under
# RECORD_MIN_RING is refused naming the key and value; a record in a folder that is not there,
# naming the file
"$bin/rig-plant" --config "$good" --set record.ring_bytes=100 --record "$w/x.lcm" > /dev/null 2> "$w/err.txt"; rc=$?
check "--record: record.ring_bytes = 100 refused: exit 2, names key and value" bash -c "test $rc = 2 && grep -q 'record.ring_bytes = 100: value is out of range' '$w/err.txt'"
"$bin/rig-plant" --config "$good" --record "$w/no/x.lcm" > /dev/null 2> "$w/err.txt"; rc=$?
check "--record in a missing folder: exit 1, names the file" bash -c "test $rc = 1 && grep -q -- '--record $w/no/x.lcm: cannot create: No such file' '$w/err.txt'"
finish
