#!/usr/bin/env bash
# The rig across hosts (issue 15), the hosts being three network namespaces on one bridge
# (netns.bash): the plant in the first, the controller in the second, teleop in the third, each
# started directly (ip netns exec) with the arguments and in the order scripts/launch.sh gives them
# (controller, teleop, plant last, each once the one before says "ready on"), over
# udpm://239.255.76.67:PORT?ttl=1: every datagram crosses a veth and the bridge.
#  a. lockstep, the probe scan (config/probe.yaml, controller.law=probe, scenarios/probe-scan.csv,
#     4 s), 3 times: the plant's state digest (its --stats JSON) equals the single-host run's
#     (scripts/launch.sh probe --lockstep --no-logger, the same settings): the same states, bit for
#     bit, whichever host each process is on;
#  b. the other rigs of scripts/digests.sh at rest (2 s; exo2, flexarm, penducobot, twolink
#     without teleop, probe-r1 with its stream), once each: the digest equals the single-host run's;
#  c. real time (--rt when allowed), probe-r1 for 10 s: no watchdog fault: no state after the
#     first command carries FAULT_COMMAND_STALE or FAULT_CONTROLLER_LOST, no RIG_STATUS of the run
#     says FAULT or a fault bit, neither process says one on stderr. The state -> command latency
#     across the namespaces (the plant's command_latency, docs/timing.md) and its two hops are
#     printed as comments beside a single-host run's; never asserted;
#  d. scripts/launch.sh --only: a bad part exits 2 with one line; then the probe scan with one
#     launch.sh --only a namespace (plant, teleop, controller, and the logger in a fourth), started
#     in the worst order, plant first: each part waits for its peers (--wait-peers), each launch
#     ends well, each writes its part's files, the digest equals the single host's;
#  e. bad setups (a peer on another port, no multicast route, ttl=0 and no peer heard): each ends
#     within bus.peer_timeout_us with a message naming the URL and the likely cause.
# Skips (ok # SKIP, exit 77) where namespaces cannot be made (not root, no netns support); with
# CI=true as root that is a failure.
source "$(dirname "$0")/common.bash"
source "$(dirname "$0")/netns.bash"
port=$((7851 + ${HILRIG_TEST_PORT_OFFSET:-0}))
xurl="udpm://239.255.76.67:$port?ttl=1"   # inside the namespaces: their own stacks, their own bridge
ref_url=$(bus_url 7852)                    # the single-host references, on this host's stack
ns_pids=()
cleanup() {
  local p
  for p in "${ns_pids[@]}"; do kill -TERM "$p" 2> /dev/null; done
  wait 2> /dev/null
  netns_down
}
trap cleanup EXIT
netns_need "mh$$" 4 "$port" "multihost: the rig across network namespaces"
w=$(workdir multihost)
echo "# namespaces $NETNS_PREFIX-1..4 ($(netns_addr 1), $(netns_addr 2), $(netns_addr 3), $(netns_addr 4)):" \
  "plant, controller, teleop, logger; $xurl"

digest() { sed -n 's/.*"state_digest":"\([0-9a-f]*\)".*/\1/p' "$1/plant.json" 2> /dev/null; }
states() { sed -n 's/.*"states":\([0-9]*\).*/\1/p' "$1/plant.json" 2> /dev/null; }

# wait_ready LOG PID: until LOG says "ready on" (as launch.sh's wait_ready), PID dies, or 10 s pass
wait_ready() { wait_for_log "$1" ": ready on" "$2"; }

# xrun OUT TELEOP ARGS...: one rig across the namespaces into OUT (launch.sh's files: NAME.log,
# plant.json, controller.json, records/, states.lcm in lockstep); TELEOP 1: with rig-teleop
# --optional, 0: without (--no-teleop). ARGS: launch.sh's common options (--lockstep, --rt,
# --set ...). Prints why it failed and returns 1 when a process did not start or did not end well.
xrun() {
  local out=$1 teleop=$2 args rec peers plant ctl tel rc bad=0; shift 2
  rm -rf "$out"; mkdir -p "$out/records"
  args=("$@" --lcm-url "$xurl")
  rec=(--record "$out/records/plant.lcm")
  # as launch.sh in lockstep: the clock starts once its peers have heard each other (rig/peers.h)
  peers=()
  case " $* " in *" --lockstep "*)
    rec=(--record "$out/states.lcm") peers=(--wait-peers controller)
    [ $teleop = 1 ] && peers=(--wait-peers controller,teleop) ;;
  esac
  netns_spawn 2 "$out/controller.log" timeout -k 3 120 "$bin/rig-controller" "${args[@]}" \
    --stats "$out/controller.json" --record "$out/records/controller.lcm"
  ctl=$NETNS_PID; ns_pids+=($ctl)
  wait_ready "$out/controller.log" $ctl ||
    { echo "# $out: the controller did not start: $(tail -n 1 "$out/controller.log")"; bad=1; }
  if [ $teleop = 1 ] && [ $bad = 0 ]; then
    netns_spawn 3 "$out/teleop.log" timeout -k 3 120 "$bin/rig-teleop" "${args[@]}" --optional \
      --record "$out/records/teleop.lcm"
    tel=$NETNS_PID; ns_pids+=($tel)
    wait_ready "$out/teleop.log" $tel || { echo "# $out: teleop did not start: $(tail -n 1 "$out/teleop.log")"; bad=1; }
  fi
  if [ $bad = 0 ]; then
    netns_spawn 1 "$out/plant.log" timeout -k 3 120 "$bin/rig-plant" "${args[@]}" --stats "$out/plant.json" \
      "${rec[@]}" "${peers[@]}"
    plant=$NETNS_PID; ns_pids+=($plant)
    wait $plant; rc=$?
    [ $rc = 0 ] || { echo "# $out: the plant ended with $rc: $(tail -n 1 "$out/plant.log")"; bad=1; }
  fi
  for p in $ctl ${tel:-}; do
    kill -TERM "$p" 2> /dev/null; wait "$p"; rc=$?
    # 143: our SIGTERM, through timeout(1)
    [ $rc = 0 ] || [ $rc = 143 ] || { echo "# $out: pid $p ended with $rc"; bad=1; }
  done
  ns_pids=()
  return $bad
}
# single OUT ARGS...: the single-host reference, scripts/launch.sh on this host's stack
single() {
  local out=$1; shift
  bash "$here/scripts/launch.sh" "$@" --out "$out" --lcm-url "$ref_url" > "$out.out" 2>&1 ||
    { echo "# $out: launch.sh failed: $(tail -n 1 "$out.out")"; return 1; }
}

# MULTIHOST_RUNS=N: each lockstep case N times across the namespaces (default: the scan 3, the rest 1)
runs_a=${MULTIHOST_RUNS:-3} runs_b=${MULTIHOST_RUNS:-1}
# --- a. the probe scan, lockstep, 3 times across the namespaces ---------------------------------
scan=(--lockstep --config "$here/config/probe.yaml" --set controller.law=probe
  --set teleop.script=scenarios/probe-scan.csv --set controller.start_enabled=true --set plant.duration_s=4)
single "$w/scan-single" probe --lockstep --no-logger --set controller.law=probe \
  --set teleop.script=scenarios/probe-scan.csv --set controller.start_enabled=true --duration 4
ref=$(digest "$w/scan-single")
check "a. single host: the probe scan publishes 4001 states ($(states "$w/scan-single"), digest ${ref:-none})" \
  test "$(states "$w/scan-single")" = 4001 -a -n "$ref"
for ((run = 1; run <= runs_a; run++)); do
  o=$w/scan-x$run
  xrun "$o" 1 "${scan[@]}"; rc=$?
  check "a. across namespaces, run $run: every process ended well, 4001 states ($(states "$o"))" \
    test $rc = 0 -a "$(states "$o")" = 4001
  check "a. across namespaces, run $run: the state digest equals the single host's ($(digest "$o") = $ref)" \
    test -n "$ref" -a "$(digest "$o")" = "$ref"
done

# --- b. the other rigs at rest, as scripts/digests.sh runs them, once each ----------------------
for rig in exo2 flexarm penducobot twolink probe-r1; do
  teleop=0 no_teleop=(--no-teleop)
  [ $rig = probe-r1 ] && teleop=1 no_teleop=()
  single "$w/$rig-single" "$rig" --lockstep --no-logger --set controller.start_enabled=true --duration 2.0 \
    "${no_teleop[@]}"
  ref=$(digest "$w/$rig-single")
  for ((run = 1; run <= runs_b; run++)); do
    o=$w/$rig-x$run
    xrun "$o" $teleop --lockstep --config "$here/config/$rig.yaml" --set controller.start_enabled=true \
      --set plant.duration_s=2.0; rc=$?
    check "b. $rig$([ $teleop = 1 ] && echo " with teleop"), run $run: across namespaces, every process ended well,\
 2001 states ($(states "$o"); single host $(states "$w/$rig-single"))" \
      test $rc = 0 -a "$(states "$o")" = 2001 -a "$(states "$w/$rig-single")" = 2001
    check "b. $rig, run $run: the state digest equals the single host's ($(digest "$o") = ${ref:-none})" \
      test -n "$ref" -a "$(digest "$o")" = "$ref"
  done
done

# --- c. real time across the namespaces, probe-r1, 10 s -----------------------------------------
rt=(); chrt -f 20 true 2> /dev/null && rt=(--rt)
xrun "$w/rt-x" 1 "${rt[@]}" --config "$here/config/probe-r1.yaml" --set controller.start_enabled=true \
  --set plant.duration_s=10; rc=$?
check "c. real time${rt:+ (--rt)} across namespaces, probe-r1 10 s: every process ended well" test $rc = 0
"$bin/rig-logcsv" "$w/rt-x/records/plant.lcm" RIG_STATE > "$w/rt-x/states.csv" 2> "$w/rt-x/logcsv.err"
"$bin/rig-logcsv" "$w/rt-x/records/controller.lcm" RIG_STATUS > "$w/rt-x/status.csv" 2>> "$w/rt-x/logcsv.err"
check "c. no watchdog fault (but next to a stall of this host): no state after the first command stale or\
 controller-lost, no RIG_STATUS of the run faulted" python3 - "$here/tests/integration" "$w/rt-x" << 'PY'
import bisect, csv, sys
sys.path.insert(0, sys.argv[1])
import lcmlog
d = sys.argv[2]
STALE, LOST = 1, 128                 # state_t.FAULT_COMMAND_STALE, FAULT_CONTROLLER_LOST
MODE_FAULT = 2                       # status_t.MODE_FAULT
WATCHDOG_US, PERIOD_US = 5000, 1000  # config/probe-r1.yaml: plant.watchdog_us, rig.period_us
states = list(csv.DictReader(open(f"{d}/states.csv")))
first = next((i for i, r in enumerate(states) if int(r["command_seq"]) >= 0), None)
if first is None or len(states) < 9000:
    print(f"# {len(states)} states in the plant's record, the first answered #{first}: too few to judge")
    sys.exit(1)
# the controller's record, each RIG_STATUS at the time it was published: those up to the last
# state's tick (a fault latches, so one during the run shows in every later one); after it the
# controller rightly goes stale (the plant has ended) until it is stopped
end = int(states[-1]["utime"])
status = [(ts, data) for ts, ch, data in lcmlog.events(f"{d}/records/controller.lcm") if ch == "RIG_STATUS"]
run = [lcmlog.status(data) for ts, data in status if ts <= end]
faulty = [s for s in run if s[2] == MODE_FAULT or s[4] != 0]
# A stall of this machine (the VM's vCPU taken away, a busy neighbour) starves a process for
# milliseconds, whichever namespace it is in: the plant then sleeps through ticks (a gap in its
# seqs) or the controller misses deadlines (its RIG_STATUS counter, every 20 ms; not its missed
# states, which a datagram lost on the link would raise too),
# and the plant's watchdog rightly says COMMAND_STALE. A stale state is the rig's fault across
# the link only when neither stalled around it (the watchdog's span and a status period).
slept = [int(r["utime"]) for p, r in zip(states, states[1:]) if int(r["seq"]) != int(p["seq"]) + 1]
rows = list(csv.DictReader(open(f"{d}/status.csv")))
missed = [(int(r["utime"]), int(r["missed_deadlines"])) for r in rows]
ctl_stalls = [t for (t0, m0), (t, m) in zip(missed, missed[1:]) if m > m0]
near = lambda ts, t, before, after: bisect.bisect_left(ts, t - before) < bisect.bisect_right(ts, t + after)
bad = [r for r in states[first:] if int(r["fault"]) & (STALE | LOST)]
lone = [r for r in bad if not near(slept, int(r["utime"]), WATCHDOG_US + 2 * PERIOD_US, 0)
        and not near(ctl_stalls, int(r["utime"]), 0, 20000 + WATCHDOG_US)]
print(f"# {len(states)} states, the first answered is #{first}; host stalls: the plant slept through ticks "
      f"{len(slept)} times, the controller missed deadlines in {len(ctl_stalls)} status periods; "
      f"{len(bad)} states stale or lost after the first answer, {len(lone)} of them next to no stall"
      + (f" (first #{lone[0]['seq']} fault {lone[0]['fault']})" if lone else "")
      + f"; {len(run)} RIG_STATUS in the run, {len(faulty)} with a fault"
      + (f" (first mode {faulty[0][2]} fault {faulty[0][4]})" if faulty else ""))
sys.exit(bool(lone or faulty or len(run) < 100))
PY
# on stderr: the plant says "controller lost", the controller "FAULT" (its stale-state watchdog
# after the plant's end excepted: judged from RIG_STATUS above)
said=$(grep -ih "controller lost\|fault\|stale" "$w/rt-x/plant.log"
  grep -h "FAULT" "$w/rt-x/controller.log" | grep -v "no state from the plant")
check "c. neither the plant nor the controller said a fault on stderr${said:+ (${said//$'\n'/; })}" test -z "$said"
single "$w/rt-single" probe-r1 "${rt[@]}" --no-logger --set controller.start_enabled=true --duration 10
python3 - "$w/rt-x" "$w/rt-single" << 'PY'
import json, sys
def load(d, p):
    try: return json.load(open(f"{d}/{p}.json"))
    except (OSError, ValueError): return {}
for d, where in ((sys.argv[1], "across namespaces"), (sys.argv[2], "single host      ")):
    p, c = load(d, "plant"), load(d, "controller")
    f = lambda s, k: "/".join(str((s.get(k) or {}).get(q, "?")) for q in ("p50", "p99"))
    print(f"# c. {where}: state->command {f(p, 'command_latency')} us p50/p99 (the plant's round trip); "
          f"hops: state sent->controller woken {f(c, 'state_transit')}, command sent->plant received "
          f"{f(p, 'command_transit')}; controller lateness {f(c, 'lateness')}; plant lateness {f(p, 'lateness')}; "
          f"missed: plant {p.get('missed', '?')} ticks, controller {c.get('missed', '?')}")
PY
# --- d. launch.sh --only, one part a namespace ----------------------------------------------------
bash "$here/scripts/launch.sh" probe --only plantt --out "$w/only-bad" > "$w/only-bad.out" 2>&1; rc=$?
check "d. launch.sh --only plantt: exit 2 ($rc) with one line ($(head -n 1 "$w/only-bad.out"))" \
  test $rc = 2 -a "$(wc -l < "$w/only-bad.out")" = 1
ref=$(digest "$w/scan-single")
o=$w/only
rm -rf "$o"
only=(--lockstep --lcm-url "$xurl" --set controller.law=probe --set teleop.script=scenarios/probe-scan.csv
  --set controller.start_enabled=true --duration 4)
declare -A launch_pid
for part in plant:1 teleop:3 controller:2 logger:4; do   # the worst order: the clock first
  netns_spawn "${part#*:}" "$o-${part%:*}.out" \
    bash "$here/scripts/launch.sh" probe --only "${part%:*}" "${only[@]}" --out "$o/${part%:*}"
  launch_pid[${part%:*}]=$NETNS_PID; ns_pids+=($NETNS_PID)
  sleep 0.5
done
wait "${launch_pid[plant]}"; rc_plant=$?
sleep 0.5
for part in teleop controller logger; do kill -TERM "${launch_pid[$part]}" 2> /dev/null; done
rcs=""
for part in teleop controller logger; do wait "${launch_pid[$part]}"; rcs+=" $part $?"; done
ns_pids=()
check "d. launch.sh --only: the plant's launch ends with the plant (0: $rc_plant), the others' on SIGTERM (0:$rcs)" \
  test "$rc_plant $rcs" = "0  teleop 0 controller 0 logger 0"
missing=""
for f in plant/plant.log plant/plant.json plant/states.lcm controller/controller.log controller/controller.json \
  controller/records/controller.lcm teleop/teleop.log teleop/records/teleop.lcm logger/logger.log logger/log.lcm; do
  [ -s "$o/$f" ] || missing+=" $f"
done
check "d. launch.sh --only: each part's files, as launch.sh writes them${missing:+ (missing:$missing)}" test -z "$missing"
check "d. launch.sh --only, plant first: the state digest equals the single host's ($(digest "$o/plant") = $ref)" \
  test -n "$ref" -a "$(digest "$o/plant")" = "$ref"
echo "# d. the logger in the fourth namespace logged $("$bin/rig-logcsv" "$o/logger/log.lcm" RIG_STATE 2> /dev/null |
  awk -F, 'NR > 1 && !seen[$2]++' | wc -l) of 4001 states"

# --- e. bad setups: each ends within its timeout with a message naming the URL and the cause ----
r1=(--config "$here/config/probe-r1.yaml" --lockstep --set bus.peer_timeout_us=2000000)
# e1. the controller on another port than the plant's
other_url="udpm://239.255.76.67:$((port + 10))?ttl=1"
netns_spawn 2 "$w/e1-controller.log" "$bin/rig-controller" "${r1[@]}" --lcm-url "$other_url"
cpid=$NETNS_PID ns_pids+=($cpid)
wait_ready "$w/e1-controller.log" $cpid
start_s=$SECONDS
netns_exec 1 timeout 30 "$bin/rig-plant" "${r1[@]}" --lcm-url "$xurl" --wait-peers controller > "$w/e1.log" 2>&1
rc=$?
kill -TERM $cpid 2> /dev/null; wait $cpid 2> /dev/null; ns_pids=()
sed 's/^/# e1: /' "$w/e1.log" | tail -n 1
check "e. a controller on another port: the plant ends (exit $rc, after $((SECONDS - start_s)) s of a 2 s timeout) saying no controller was heard on its URL" \
  bash -c "[ $rc = 1 ] && grep -qF 'no controller heard on $xurl (RIG_HELLO) within 2.0 s' '$w/e1.log'"
# e2. no route for multicast in the plant's namespace
netns_exec 1 ip route del 224.0.0.0/4 dev eth0
netns_exec 1 timeout 30 "$bin/rig-plant" "${r1[@]}" --lcm-url "$xurl" --wait-peers controller > "$w/e2.log" 2>&1
rc=$?
netns_exec 1 ip route add 224.0.0.0/4 dev eth0
sed 's/^/# e2: /' "$w/e2.log" | tail -n 1
check "e. no multicast route: the plant ends at once (exit $rc), naming the URL and how to route it" \
  bash -c "[ $rc = 1 ] && grep -qF \"cannot open LCM bus '$xurl': multicast is not routed\" '$w/e2.log' && grep -q 'ip route add 239.0.0.0/8 dev IFACE' '$w/e2.log'"
# (e1-e3 run inside the namespaces: their ports are not the host's)
# e3. ttl=0 towards another host. This kernel carries a multicast datagram of TTL 0 over a veth
# to the other namespace (a real host's stack drops it before the wire), so a peer would be heard
# here: what is checked is that a peer not heard on a ttl=0 URL is blamed on the ttl first.
ttl0_url="udpm://239.255.76.67:$((port + 11))?ttl=0"
netns_exec 1 timeout 30 "$bin/rig-plant" "${r1[@]}" --lcm-url "$ttl0_url" --wait-peers controller > "$w/e3.log" 2>&1
rc=$?
sed 's/^/# e3: /' "$w/e3.log" | tail -n 1
check "e. ttl=0 and no peer heard: the plant ends (exit $rc), naming ttl=0 as the likely cause" \
  bash -c "[ $rc = 1 ] && grep -qF 'ttl=0 keeps every datagram on this host (ttl=1 for peers on other hosts)' '$w/e3.log'"
finish
