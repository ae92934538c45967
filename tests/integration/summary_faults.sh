#!/usr/bin/env bash
# rig-summary's faults: a clean lockstep run reports none (the first state's COMMAND_STALE is
# the start-up: no command can precede it), and a controller that stops answering in real time
# is still reported as COMMAND_STALE in the states it left unanswered.
source "$(dirname "$0")/common.bash"
w=$(workdir summary_faults)
url=$(bus_url 7717)

bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/clean" --lcm-url "$url" --duration 1.5 \
     --set controller.start_enabled=true > "$w/clean.out" 2>&1 || notok "the clean run ($(tail -1 "$w/clean.out"))"
"$bin/rig-summary" --log "$w/clean/log.lcm" --states "$w/clean/states.lcm" > "$w/clean.txt" 2>&1
echo "# $(cat "$w/clean.txt")"
check "the plant's first state is stale (what the summary must not count)" \
  bash -c "'$bin/rig-logcsv' '$w/clean/states.lcm' RIG_STATE |
           awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if (\$i == \"fault\") f = i }
                    NR == 2 { exit !(\$2 == 0 && \$f == 1) }'"
check "a clean lockstep run: no faults in the summary" bash -c "! grep -q faults '$w/clean.txt'"

# real time: the controller stopped (SIGSTOP) for 0.3 s after the step, then let go on
bash "$here/scripts/launch.sh" probe-r1 --out "$w/stale" --lcm-url "$url" --duration 1.5 \
     --set controller.start_enabled=true > "$w/stale.out" 2>&1 & launch=$!
for _ in $(seq 50); do grep -q "ready" "$w/stale/plant.log" 2>/dev/null && break; sleep 0.1; done
ctl=$(pgrep -P $launch -x rig-controller)
sleep 0.6
kill -STOP $ctl; sleep 0.3; kill -CONT $ctl   # about 300 states unanswered
wait $launch || notok "the real-time run ($(tail -1 "$w/stale.out"))"
"$bin/rig-summary" --log "$w/stale/log.lcm" > "$w/stale.txt" 2>&1
echo "# $(cat "$w/stale.txt")"
check "a controller stopped for 0.3 s: COMMAND_STALE in 100 states or more" \
  bash -c "grep -o 'faults COMMAND_STALE in [0-9]* states' '$w/stale.txt' | awk '{ exit !(\$4 >= 100) }'"
finish
