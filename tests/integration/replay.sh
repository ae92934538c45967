#!/usr/bin/env bash
# Shadow-mode replay (scripts/replay.sh --shadow): the controller, fed a run's log through
# lcm-logplayer on a private bus, answers on SHADOW_RIG_COMMAND; each answer is compared with the
# command recorded for the same state. Reference: the run's own recorded commands (log.lcm).
#  (i)   lockstep, probe-r1 demo scenario (cascade: PI integrators), flexarm alpha law (filters
#        with state), exo2 with operator actions mid-run (law switch, enable, disable, enable):
#        largest difference exactly 0, every command compared, none missing. The plant's
#        states.lcm is merged in (rig-logmerge): with states dropped from log.lcm and no
#        states.lcm the alpha replay differs and fails; with it, 0 again.
#  (ii)  real time, probe-r1: the shadow gets the states the run's controller took
#        (rig-logmerge --answered-only) -> tolerance 0. Why 0 and not more: every input the
#        controller consumes is in the log in the order it was received, and the law depends on
#        nothing else but dt, which follows from the states taken (docs/replay.md). The two things
#        that do differ are measured: playing every state (--all-states) differs by the integrator
#        step of each state the run's controller skipped (non-zero iff it skipped one), and the
#        wall-clock stale-state watchdog, which shadow mode runs on the states' clock instead.
#        A run whose logger lost states or commands (no states.lcm in real time), or whose
#        controller faulted on a stale state it alone saw (starved), is run again.
#  (iii) failure paths: an altered gain (--set controller.speed.kp) gives a non-zero difference
#        and exit 1; a missing log, a corrupt log, a states.lcm of another run: a message naming
#        the file, exit 2.
source "$(dirname "$0")/common.bash"
w=$(workdir replay)
url=$(bus_url 7760)
replay_url=$(bus_url 7761)
replay() { bash "$here/scripts/replay.sh" "$@" --lcm-url "$replay_url"; }
# shadow NAME ARGS...: replay ARGS --shadow, its output in NAME.out, its files in NAME-replay/.
# Again (up to 3 times) when lcm-logger, recording the shadow's commands, lost some: like the
# run's logger it can drop a burst on a loaded machine, and then nothing can be compared.
shadow() {
  local name=$1 try rc; shift
  for try in 1 2 3; do
    replay "$@" --shadow --out "$w/$name-replay" > "$w/$name.out" 2>&1; rc=$?
    grep -q "the shadow logger missed" "$w/$name.out" || break
    echo "# $name: the shadow's logger lost commands; replaying again"
  done
  return $rc
}
# largest ... FILE: "N D" from the result line, N commands compared, D the largest difference
result() { sed -n 's/^replay: \([0-9]*\) commands compared, largest difference \([^ ]*\) .*/\1 \2/p' "$1"; }
distinct() { tail -n +2 "$1" | cut -d, -f"$2" | sort -un | wc -l; }
# exact NAME: every recorded command compared, difference 0, the same mode, and every state
# played answered (the run's logger may have lost a command: then there is one answer more)
exact() {
  local d=$w/$1-replay
  [ "$(result "$w/$1.out")" = "$(distinct "$d/recorded.csv" 3) 0" ] &&
    [ "$(distinct "$d/shadow.csv" 3)" = "$(grep '^[0-9]' "$d/played_seq.csv" | sort -un | wc -l)" ] &&
    ! grep -q "no shadow counterpart\|another mode" "$w/$1.out"
}
# launch_inputs OUT ARGS...: launch_complete, again (up to 3 times) while log.lcm misses joint
# targets: the plant's states.lcm puts lost states back, but lost targets are gone for a replay
launch_inputs() {
  local out=$1 try lost; shift
  for try in 1 2 3; do
    launch_complete "$out" "$@" || return 1
    lost=$("$bin/rig-logcsv" "$out/log.lcm" RIG_JOINT_TARGET 2>/dev/null |
           awk -F, 'NR > 2 && $2 > p + 1 { g += $2 - p - 1 } { p = $2 } END { print g + 0 }')
    [ "$lost" = 0 ] && return 0
    echo "# $out: the logger lost $lost targets; running again"
  done
  return 1
}
states_of() { "$bin/rig-logcsv" "$1" RIG_STATE | tail -n +2 | wc -l; }

# ---- (i) lockstep ------------------------------------------------------------------------------
probe=(--set controller.start_enabled=true)
launch_inputs "$w/probe" probe-r1 --lockstep --lcm-url "$url" --duration 5 "${probe[@]}" || notok "probe-r1 lockstep run"
shadow probe "$w/probe" --config probe-r1 "${probe[@]}"; rc=$?
sed -n 's/^replay: [0-9]* commands/# probe-r1 lockstep: &/p' "$w/probe.out"
check "probe-r1 lockstep (cascade): all $(states_of "$w/probe/states.lcm") states answered, largest difference 0, exit 0" \
  test $rc = 0 -a -n "$(exact probe && echo y)"

alpha=(--set controller.start_enabled=true --set teleop.script=scenarios/flexarm-step.csv --set model.dynamics=linear)
launch_inputs "$w/alpha" flexarm --lockstep --lcm-url "$url" --duration 3 "${alpha[@]}" || notok "flexarm lockstep run"
shadow alpha "$w/alpha"; rc=$?   # no --config: the run folder's run.args gives it and the --set
sed -n 's/^replay: [0-9]* commands/# flexarm alpha lockstep: &/p' "$w/alpha.out"
check "flexarm alpha lockstep: all $(states_of "$w/alpha/states.lcm") states answered, largest difference 0, exit 0" \
  test $rc = 0 -a -n "$(exact alpha && echo y)"

# every 50th state gone from log.lcm, as a logger that dropped them
python3 - "$w/alpha/log.lcm" "$w/dropped.lcm" <<'PY'
import struct, sys
d, out, k = open(sys.argv[1], "rb").read(), open(sys.argv[2], "wb"), 0
i = 0
while i + 28 <= len(d):
    sync, num, ts, cl, dl = struct.unpack(">IqqII", d[i:i + 28])
    ev = d[i:i + 28 + cl + dl]
    i += 28 + cl + dl
    if d[i - dl - cl:i - dl] == b"RIG_STATE":
        k += 1
        if k % 50 == 25: continue
    out.write(ev)
PY
shadow dropped "$w/dropped.lcm" --config flexarm "${alpha[@]}"; rc=$?
sed -n 's/^replay: [0-9]* commands/# states dropped, no states.lcm: &/p' "$w/dropped.out"
r=$(result "$w/dropped.out")
check "states dropped from the log, no states.lcm: a difference (${r#* }), exit 1, the missing answers said" \
  test $rc = 1 -a "${r#* }" != 0 -a -n "$(grep -l "answer states not in" "$w/dropped.out")"
shadow merged "$w/dropped.lcm" --states "$w/alpha/states.lcm" --config flexarm "${alpha[@]}"; rc=$?
check "the same with the plant's states.lcm merged in: all $(states_of "$w/alpha/states.lcm") states answered, difference 0" \
  test $rc = 0 -a -n "$(exact merged && echo y)"

# operator actions at whatever state they happen to land on
exo=(--set controller.laws=cascade --set plant.scenario=scenarios/exo2-push.csv --set teleop.script=scenarios/exo2-reach-q0.csv
     --set model.initial.gamma=0 --set model.initial.delta=0)
op() { "$bin/rig-operator" --lcm-url "$url" "$@"; }
for try in 1 2 3; do
  bash "$here/scripts/launch.sh" exo2 --lockstep --out "$w/exo" --lcm-url "$url" --duration 8 "${exo[@]}" &
  launch=$!
  sleep 0.8; op law cascade; sleep 0.2; op enable; sleep 0.5; op disable; sleep 0.1; op law stiffness; op enable
  wait $launch || notok "exo2 lockstep run"
  laws=$("$bin/rig-logcsv" "$w/exo/log.lcm" RIG_STATUS | awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) h[$i] = i; next }
           { k = $h["mode"] "/" $h["law"]; if (k != p) printf "%s ", k; p = k }')
  # all five actions within the run (a loaded machine may let it end first)
  lost=$("$bin/rig-logcsv" "$w/exo/log.lcm" RIG_JOINT_TARGET | awk -F, 'NR > 2 && $2 > p + 1 { g += $2 - p - 1 } { p = $2 } END { print g + 0 }')
  [ "$laws" = "0/stiffness 0/cascade 1/cascade 0/cascade 0/stiffness 1/stiffness " ] && [ "$lost" = 0 ] && break
  echo "# exo2: mode/law sequence '$laws', $lost targets lost by the logger; running again"
done
shadow exo "$w/exo" --config exo2 "${exo[@]}"; rc=$?
sed -n 's/^replay: [0-9]* commands/# exo2 with operator actions: &/p' "$w/exo.out"
check "exo2 lockstep, law switch + enable + disable + switch + enable mid-run ($laws): difference 0, all commands" \
  test $rc = 0 -a -n "$(exact exo && echo y)"

# ---- (ii) real time ------------------------------------------------------------------------------
# (launch_complete cannot tell here: in real time the plant leaves ticks it slept through unpublished)
for try in 1 2 3; do
  bash "$here/scripts/launch.sh" probe-r1 --out "$w/rt" --lcm-url "$url" --duration 5 "${probe[@]}" || notok "probe-r1 real-time run"
  shadow rt "$w/rt" --config probe-r1 "${probe[@]}"; rc=$?
  # Again when the log cannot say what the run's controller saw: the logger lost commands where
  # the controller also skipped states (which were skipped is unknown), or lost states it
  # answered; or the controller itself faulted on a stale state (starved by the machine, it saw
  # 50 ms of silence while the states kept coming: its RIG_STATUS says so, the inputs do not).
  stale=$("$bin/rig-logcsv" "$w/rt/log.lcm" RIG_STATUS | awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "fault") f = i; next }
            $f % 2 == 1 { n++ } END { print n + 0 }')
  grep -q "(0 more unknown" "$w/rt.out" && ! grep -q "answer states not in" "$w/rt.out" && [ "$stale" = 0 ] && break
  echo "# real time: the logger lost commands or states, or the run's controller faulted on a stale state ($stale statuses); running again"
done
skipped=$(sed -n 's/.*, \([0-9]*\) states the controller skipped left out.*/\1/p' "$w/rt.out")
missed=$(sed -n 's/^rig-controller: [0-9]* commands, [0-9]* states refused, \([0-9]*\) missed/\1/p' "$w/rt/controller.log")
sed -n 's/^replay: [0-9]* commands/# real time, states the controller took: &/p' "$w/rt.out"
echo "# real time: the run's controller skipped $skipped states (its missed count $missed includes the plant's unpublished ticks)"
check "real time, the states the controller took: all $(distinct "$w/rt-replay/recorded.csv" 3) recorded commands, largest difference 0 (tolerance 0)" \
  test $rc = 0 -a -n "$(exact rt && echo y)"
replay "$w/rt" --all-states --shadow --config probe-r1 "${probe[@]}" > "$w/rt-all.out" 2>&1
r=$(result "$w/rt-all.out")
echo "# real time, every state played: $r (commands, largest difference in V)"
check "real time, every state played: a difference iff the run's controller skipped states ($skipped skipped, ${r#* } V)" \
  test "$([ "$skipped" -gt 0 ] && echo y)" = "$([ "${r#* }" != 0 ] && echo y)"

# ---- (iii) failure paths ------------------------------------------------------------------------
shadow gain "$w/probe" --config probe-r1 "${probe[@]}" --set controller.speed.kp=0.56; rc=$?
r=$(result "$w/gain.out")
echo "# speed kp 0.551 -> 0.56: largest difference ${r#* } V"
check "an altered gain: non-zero difference (${r#* } V), exit 1" test $rc = 1 -a -n "$r" -a "${r#* }" != 0
shadow tolerance "$w/probe" --config probe-r1 "${probe[@]}" --tolerance 1 --set controller.speed.kp=0.56
check "... and exit 0 with --tolerance 1 V above it" test $? = 0
replay "$w/nothing.lcm" --shadow --config probe-r1 > "$w/missing.out" 2>&1; rc=$?
check "a missing log: exit 2, a message naming it" test $rc = 2 -a -n "$(grep -l "$w/nothing.lcm" "$w/missing.out")"
head -c 20000 /dev/urandom > "$w/corrupt.lcm"
replay "$w/corrupt.lcm" --shadow --config probe-r1 > "$w/corrupt.out" 2>&1; rc=$?
check "a corrupt log: exit 2, a message naming it" test $rc = 2 -a -n "$(grep -l "$w/corrupt.lcm.*not an LCM log" "$w/corrupt.out")"
replay "$w/probe" --states "$w/alpha/states.lcm" --shadow --config probe-r1 "${probe[@]}" > "$w/other.out" 2>&1; rc=$?
check "states.lcm of another run: exit 2, 'not the same run'" test $rc = 2 -a -n "$(grep -l "not the same run" "$w/other.out")"
"$bin/rig-controller" --config "$here/config/probe-r1.yaml" --shadow-channel RIG_COMMAND > /dev/null 2> "$w/ch.err"; rc=$?
check "rig-controller --shadow-channel RIG_COMMAND refused: exit 2" test $rc = 2 -a -n "$(grep -l "needs --shadow\|live channel" "$w/ch.err")"
finish
