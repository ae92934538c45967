#!/usr/bin/env bash
# Lockstep across hosts (issue 15): a lockstep run must publish the same states whatever the
# network between its processes does to each message. On one machine: the plant, the controller
# and teleop each on a bus of its own (three udpm ports, ttl=0), joined by `rig-relay --hub` with
# 2 ms +- 2 ms per message and destination (the jitter reorders), as a switch between three
# hosts would. First the hub itself: ten distinct messages published on bus 1 each heard once on
# every bus (never a second time on bus 1), and a burst of 1000 identical ones 1000 times on each.
# Then every run of scripts/digests.sh (its names, rigs and settings), each once on one host
# (launch.sh --lockstep --no-logger) and once through the hub, its processes started directly in
# launch.sh's order (controller, teleop when the rig has a stream, the plant last); the probe law
# with its scan (probe-law) also with teleop first and with the plant first, as a user on three
# hosts may start them. Each hub run's plant state digest (its --stats JSON) must be the
# single-host run's. The runs go 8 at a time (lockstep through the hub takes ~5 ms a tick).
# Ports: BASE (7861) for the hub check and the single-host runs, BASE+1 .. BASE+24 for the 8
# lanes' three buses each (7861-7885).
source "$(dirname "$0")/common.bash"
source "$here/scripts/rig-lib.sh"
w=$(workdir lockstep_links)
base=7861 lanes=8
big='&recv_buf_size=4194304' # the hub's sockets: a switch does not drop a burst
pids=()
trap 'kill -TERM "${pids[@]}" 2>/dev/null; wait 2>/dev/null' EXIT

wait_log() { wait_for_log "$1" "$2" "$3" 20; } # until FILE holds PATTERN, PID ends, or 20 s pass

# --- the hub alone ------------------------------------------------------------------------------
h=$w/hub
mkdir -p "$h"
python3 - "$h/in.lcm" <<'PY'
import struct, sys
# ten distinct messages 10 ms apart, then 1000 identical ones 200 us apart (a lockstep plant's
# resends are identical too)
out, n = open(sys.argv[1], "wb"), 0
def event(t, channel, data):
    global n
    out.write(struct.pack(">IqqII", 0xEDA1DA01, n, t, len(channel), len(data)) + channel.encode() + data)
    n += 1
for i in range(10): event(1000000 + 10000 * i, "HUB_ONE", b"distinct message %d" % i)
for i in range(1000): event(1200000 + 200 * i, "HUB_SAME", b"the same bytes every time" * 8)
PY
hub_urls=() hub_loggers=()
# the loggers must lose nothing (LCM drops past 30 queued messages): first on the machine when allowed
prio=()
chrt -f 20 true 2>/dev/null && prio=(chrt -f 20)
for i in 1 2 3; do
  hub_urls+=("$(bus_url $((base + i)))")
  "${prio[@]}" lcm-logger --lcm-url="${hub_urls[-1]}$big" --quiet --force "$h/bus$i.lcm" > /dev/null 2>&1 & hub_loggers+=($!)
  pids+=($!)
  bus_listening "${hub_urls[-1]}" $! || notok "lcm-logger listens on bus $i"
done
"$bin/rig-relay" --hub "${hub_urls[0]}$big,${hub_urls[1]}$big,${hub_urls[2]}$big" --delay-ms 2 --jitter-ms 2 \
  2> "$h/relay.log" & relay=$!
pids+=($relay)
wait_log "$h/relay.log" "ready" $relay || notok "the hub starts: $(cat "$h/relay.log")"
lcm-logplayer --lcm-url="${hub_urls[0]}" "$h/in.lcm" > /dev/null 2>&1
sleep 0.5
kill -TERM $relay; wait $relay
for i in 0 1 2; do file_settled "$h/bus$((i + 1)).lcm"; kill -TERM "${hub_loggers[$i]}"; done
wait "${hub_loggers[@]}" 2>/dev/null
sed 's/^/# /' "$h/relay.log" | tail -n 3
check "hub: each of 10 messages published on bus 1 heard once on buses 1, 2 and 3 (never again on 1); of 1000 identical, 1000 on each" \
  python3 - "$h" <<'PY'
import collections, struct, sys
ok = True
for bus in (1, 2, 3):
    b, i, seen = open(f"{sys.argv[1]}/bus{bus}.lcm", "rb").read(), 0, collections.Counter()
    while i + 28 <= len(b):
        sync, num, t, cl, dl = struct.unpack(">IqqII", b[i:i + 28])
        seen[(b[i + 28:i + 28 + cl].decode(), b[i + 28 + cl:i + 28 + cl + dl])] += 1
        i += 28 + cl + dl
    one = [seen[("HUB_ONE", b"distinct message %d" % k)] for k in range(10)]
    same = seen[("HUB_SAME", b"the same bytes every time" * 8)]
    print(f"# bus {bus}: the 10 distinct heard {one} times, the identical one {same} times")
    ok &= one == [1] * 10 and same == 1000
sys.exit(not ok)
PY

# --- the lockstep runs --------------------------------------------------------------------------
# NAME RIG DURATION TELEOP SETTINGS...: scripts/digests.sh's runs (TELEOP 0: it passes --no-teleop)
cases=(
  "exo2 exo2 2.0 0"
  "flexarm flexarm 2.0 0"
  "penducobot penducobot 2.0 0"
  "probe-r1 probe-r1 2.0 1"
  "probe probe 2.0 1 --set teleop.script=scenarios/probe-scan.csv"
  "twolink twolink 2.0 0"
  "probe-r1-step probe-r1 3 1"
  "probe-scan probe 4 1 --set teleop.script=scenarios/probe-scan.csv"
  "exo2-step exo2 4 0 --set plant.scenario=scenarios/exo2-force-step.csv"
  "exo2-push exo2 4 1 --set plant.scenario=scenarios/exo2-push.csv --set teleop.script=scenarios/exo2-reach-q0.csv --set model.initial.gamma=0 --set model.initial.delta=0"
  "flexarm-step flexarm 3 1 --set teleop.script=scenarios/flexarm-step.csv --set model.dynamics=linear"
  "twolink-human twolink 5 0 --set plant.scenario=scenarios/twolink-human.csv"
  "penducobot-ccw penducobot 4 0 --set plant.scenario=scenarios/penducobot-ccw.csv --set law.rttg.V0=1.0 --set law.rttg.speed_limit=1.0 --set law.rttg.filter_hz=0"
  "probe-law probe 4 1 --set controller.law=probe --set teleop.script=scenarios/probe-scan.csv"
)
# the hub runs: case and start order (c: controller, t: teleop, p: plant)
runs=()
for c in "${cases[@]}"; do runs+=("${c%% *} ctp"); done
runs+=("probe-law tcp" "probe-law pct")
# L: the hub also loses 1 % of the messages, each way (states, commands, targets, hellos): each is
# recovered by the plant's resend (every 20 ms here), the controller's answer again, and teleop's
# sending again what is not yet in effect when it hears a state again
runs+=("probe-law ctpL" "exo2-push ctpL" "probe-r1-step ctpL")
declare -A spec
for c in "${cases[@]}"; do spec[${c%% *}]=$c; done

digest() { sed -n 's/.*"state_digest":"\([0-9a-f]*\)".*/\1/p' "$1" 2>/dev/null; }
states() { sed -n 's/.*"states":\([0-9]*\).*/\1/p' "$1" 2>/dev/null; }

single() { # single NAME: on one host, launch.sh --lockstep --no-logger, as scripts/digests.sh runs it
  local name rig duration teleop rest extra=() sets
  read -r name rig duration teleop rest <<<"${spec[$1]}"
  read -ra sets <<<"$rest"
  [ "$teleop" = 0 ] && extra=(--no-teleop)
  bash "$here/scripts/launch.sh" "$rig" --lockstep --out "$w/$name.single" --lcm-url "$(bus_url $base)" --no-logger \
    --set controller.start_enabled=true --duration "$duration" "${extra[@]}" "${sets[@]}" > "$w/$name.single.out" 2>&1
  echo "$? $(states "$w/$name.single/plant.json") $(digest "$w/$name.single/plant.json")" > "$w/$name.single.result"
}

hub_run() { # hub_run NAME ORDER LANE: through the hub, each process on its own bus, started in ORDER
  local name=$1 order=$2 lane=$3 rig duration teleop rest sets peers
  read -r name rig duration teleop rest <<<"${spec[$1]}"
  read -ra sets <<<"$rest"
  local d=$w/$name.$order port=$((base + 1 + 3 * lane)) lossy=()
  mkdir -p "$d"
  local common=(--lockstep --set controller.start_enabled=true --set "plant.duration_s=$duration" "${sets[@]}"
    --config "$here/config/$rig.yaml")
  case $order in *L) order=${order%L} lossy=(--loss 0.01) common+=(--set plant.lockstep_resend_us=20000) ;; esac
  local uc ut up relay p plant=
  uc=$(bus_url $port) ut=$(bus_url $((port + 1))) up=$(bus_url $((port + 2)))
  local mine=()
  "$bin/rig-relay" --hub "$uc$big,$ut$big,$up$big" --delay-ms 2 --jitter-ms 2 --seed $((lane + 1)) "${lossy[@]}" 2> "$d/relay.log" &
  relay=$!
  wait_log "$d/relay.log" ready $relay || echo "hub did not start" >> "$d/errors"
  for ((k = 0; k < 3; k++)); do
    case ${order:$k:1} in
    c)
      "$bin/rig-controller" "${common[@]}" --lcm-url "$uc" --stats "$d/controller.json" --record "$d/controller.lcm" \
        > "$d/controller.log" 2>&1 &
      mine+=($!)
      wait_log "$d/controller.log" ": ready on" $! || echo "controller did not start" >> "$d/errors" ;;
    t)
      [ "$teleop" = 1 ] || continue
      "$bin/rig-teleop" "${common[@]}" --lcm-url "$ut" --optional --record "$d/teleop.lcm" > "$d/teleop.log" 2>&1 &
      mine+=($!)
      wait_log "$d/teleop.log" ": ready on\|nothing to stream" $! || echo "teleop did not start" >> "$d/errors" ;;
    p)
      # as launch.sh: the clock starts once its peers have heard each other (rig/peers.h)
      peers=controller; [ "$teleop" = 1 ] && peers=controller,teleop
      timeout 120 "$bin/rig-plant" "${common[@]}" --lcm-url "$up" --stats "$d/plant.json" --record "$d/states.lcm" \
        --wait-peers $peers > "$d/plant.log" 2>&1 &
      plant=$!
      wait_log "$d/plant.log" ": ready on" $plant || echo "plant did not start" >> "$d/errors" ;;
    esac
  done
  wait $plant
  local rc=$?
  kill -TERM "${mine[@]}" 2>/dev/null
  wait "${mine[@]}" 2>/dev/null
  kill -TERM $relay
  wait $relay
  local tick
  tick=$(sed -n 's/.*"lockstep_tick":{[^}]*"p50":\([0-9]*\).*/\1/p' "$d/plant.json" 2>/dev/null)
  echo "$rc $(states "$d/plant.json") $(digest "$d/plant.json") ${tick:-?}" > "$d/result"
}

# the longest runs first, each to the lane with the least sim time so far
mapfile -t sorted < <(for r in "${runs[@]}"; do read -r n o <<<"$r"; read -r _ _ s _ <<<"${spec[$n]}"; echo "$s $n $o"; done |
  sort -k1,1 -rn -s)
declare -a load lane_runs
for ((l = 0; l < lanes; l++)); do load[l]=0 lane_runs[l]=""; done
for r in "${sorted[@]}"; do
  read -r s n o <<<"$r"
  best=0
  for ((l = 1; l < lanes; l++)); do (($(awk "BEGIN { print (${load[l]} < ${load[best]}) }"))) && best=$l; done
  load[best]=$(awk "BEGIN { print ${load[best]} + $s }")
  lane_runs[best]+="$n:$o "
done
started=$SECONDS
# each lane a subshell; stopped, it stops what it started
lane_trap='trap - EXIT; trap "kill -TERM \$(jobs -p) 2>/dev/null; exit 1" TERM INT'
lane_pids=()
( eval "$lane_trap"; for c in "${cases[@]}"; do single "${c%% *}"; done ) & lane_pids+=($!)
for ((l = 0; l < lanes; l++)); do
  ( eval "$lane_trap"; for r in ${lane_runs[l]}; do hub_run "${r%%:*}" "${r##*:}" $l; done ) & lane_pids+=($!)
done
pids+=("${lane_pids[@]}")
wait "${lane_pids[@]}"
echo "# $((SECONDS - started)) s for ${#cases[@]} single-host and ${#runs[@]} hub runs, $lanes at a time"

explain() { # explain SINGLE HUB: where a hub run's records first part from the single-host run's, as # lines
  local f d
  for d in "$1" "$2"; do
    f=$d/states.lcm
    "$bin/rig-logcsv" "$f" RIG_STATE 2>/dev/null | awk -F, '!seen[$2]++' > "$d/states.csv"
    f=$d/controller.lcm
    [ -f "$f" ] || f=$d/records/controller.lcm
    "$bin/rig-logcsv" "$f" RIG_COMMAND > "$d/commands.csv" 2>/dev/null
    "$bin/rig-logcsv" "$f" RIG_STATUS > "$d/status.csv" 2>/dev/null
    f=$d/teleop.lcm
    [ -f "$f" ] || f=$d/records/teleop.lcm
    "$bin/rig-logcsv" "$f" RIG_PROBE_TARGET > "$d/targets.csv" 2>/dev/null ||
      "$bin/rig-logcsv" "$f" RIG_JOINT_TARGET > "$d/targets.csv" 2>/dev/null
  done
  python3 - "$1" "$2" <<'PY'
import csv, sys
def rows(d, what):
    try: return list(csv.DictReader(open(f"{d}/{what}.csv")))
    except OSError: return []
def first_diff(a, b, skip=()):
    for x, y in zip(a, b):
        cols = [k for k in x if k not in skip and x.get(k) != y.get(k)]
        if cols: return x, y, cols
    return None
single, hub = sys.argv[1:]
for what, skip in (("states", ()), ("commands", ("seq",)), ("targets", ())):
    a, b = rows(single, what), rows(hub, what)
    d = first_diff(a, b, skip)
    if d:
        x, y, cols = d
        print(f"#     first {what[:-1]} that differs: seq {x.get('seq')} (single host / hub): " +
              "; ".join(f"{k} {x[k]} / {y[k]}" for k in cols[:4]) + (" ..." if len(cols) > 4 else ""))
    elif len(a) != len(b): print(f"#     {what}: {len(a)} / {len(b)}, the same as far as both go")
again = [(int(r["seq"]), int(r["state_seq"]), int(p["state_seq"])) for p, r in zip(rows(hub, "commands"), rows(hub, "commands")[1:])
         if int(r["state_seq"]) <= int(p["state_seq"])]
for seq, s, prev in again[:3]:
    print(f"#     the controller's command {seq} answered state {s} after it had answered state {prev}")
last = [rows(d, "status")[-1:] for d in (single, hub)]
if all(last):
    keys = [k for k in ("rejected_state", "rejected_target", "probe_accepted", "missed_states") if k in last[0][0]]
    print("#     the controller's last status (single host / hub): " +
          "; ".join(f"{k} {last[0][0][k]} / {last[1][0][k]}" for k in keys))
PY
}

printf '# %-15s %-5s %-27s %-27s %s\n' run order "single host: states digest" "hub: states digest" "hub tick p50 us"
for r in "${runs[@]}"; do
  read -r n o <<<"$r"
  read -r src sstates sdigest < "$w/$n.single.result"
  read -r hrc hstates hdigest htick < "$w/$n.$o/result"
  printf '# %-15s %-5s %-27s %-27s %s\n' "$n" "$o" "${sstates:-?} ${sdigest:-none}" "${hstates:-?} ${hdigest:-none}" \
    "$htick"
  [ -s "$w/$n.$o/errors" ] && sed "s/^/#   $n $o: /" "$w/$n.$o/errors"
  case $o in *L) # what was lost and how it came back
    echo "#   $n $o: teleop: $(sed -n 's/^rig-teleop: \([0-9]*\) targets sent again.*/\1 sent again/p' "$w/$n.$o/teleop.log" 2>/dev/null);" \
      "controller: $(grep -o '"duplicate_targets":[0-9]*\|"late_states":[0-9]*' "$w/$n.$o/controller.json" | tr '\n' ' ')" ;;
  esac
  grep -h "overflowed" "$w/$n.$o/relay.log" | grep -v " 0 lost, [0-9]* echoes suppressed, 0 overflowed" |
    sed "s/^/#   $n $o: /"
  what="$n ($o): the hub run's state digest is the single-host run's ($sstates states $sdigest, single-host rc $src)"
  if test "$src" = 0 -a "$hrc" = 0 -a -n "$sdigest" -a "$sdigest" = "$hdigest" -a "$sstates" = "$hstates"; then
    ok "$what"
  else
    explain "$w/$n.single" "$w/$n.$o"
    notok "$what"
  fi
done
finish
