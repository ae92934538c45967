#!/usr/bin/env bash
# bench.sh - hilrig timing against two baselines measured in the same run. A benchmark, never a
# pass/fail test: it prints numbers and ratios and exits 0 unless it could not run at all.
#
#   (a) cyclictest at 1 kHz, SCHED_FIFO 80, mlockall, 10 s: the wake-up floor of this kernel
#   (b) rig-plant + rig-controller, config/probe-r1.yaml, --rt, 10 s: tick / wake-up lateness,
#       controller compute and the plant-measured state -> command latency (--stats files)
#   (c) rig-pingpong: raw LCM round trips of 200 bytes, the floor of the bus, two ways: 20000 back
#       to back (both ends hot), then paced at the rig's period (--period-us 1000, as many as
#       (b) has ticks: both ends sleep and wake cold, as every hop of the rig does). The paced
#       RTT is the floor of the issue's table; the back-to-back one is printed beside it, and is
#       the floor of lockstep (h), which runs back to back too
#   then the critical path of (b) step by step (docs/timing.md), from the processes' own clocks
#   (h) after (d) and (e): a closed-loop lockstep run of every rig (scripts/launch.sh --lockstep:
#       plant, controller, teleop, logger) against ping-pong + integration + law per tick, and
#       the issue's table (issue 14): each figure, its floor, the ratio, the goal, met or not
#   (d) integrators, (e) control laws, (f) the seal and a flood, (g) the cost of recording
#   (i) scale (scripts/bench-scale.sh): law, integration and critical path per rig and nu modes
#   (j) the CAN backend's cycle, lockstep in the qemu guest (scripts/bench-can.sh): SYNC -> TPDOs
#       -> state -> command -> RPDOs step by step, and natively where vcan exists
#   (k) across hosts (issue 15), two network namespaces on a bridge standing for two hosts
#       (tests/integration/netns.bash): the paced ping-pong between them, then the plant in one and
#       the controller in the other (probe-r1, real time, BENCH_DURATION_S): the state -> command
#       latency over the round trip of the same link, p50 and p99 (goal <= 1.2), BENCH_ROUNDS
#       rounds, the median; skipped with one line where namespaces cannot be made (not root)
#   (l) the CAN cycle in real time natively, on the UDP multicast bus (scripts/bench-can-rt.sh):
#       60 s at 1 kHz with SCHED_FIFO, missed SYNCs, the SYNC period's jitter p99 over cyclictest's,
#       the cycle's steps, and each fault kind's answer in SYNCs over 20 injections
#
# Usage: make bench   (or scripts/bench.sh from the repo root, after make)
# Environment:
#   BENCH_PORT=7790    first of two udpm ports (rig, ping-pong), ttl=0
#   BENCH_DURATION_S=10 the length of (a) and (b); BENCH_LOCKSTEP_S=8 each lockstep run of (h)
#   BENCH_ROUNDS=3     rounds of (a) to (c) and of (k), each ratio taken within a round
#   BENCH_ONLY=k|l     run section (k) or (l) alone, into the bench.json already there (else a new one)
#   BENCH_PM_QOS=1     hold /dev/cpu_dma_latency at 0 us during all three runs (what cyclictest
#                      does on its own by default); unset, all three run on the untuned system,
#                      which is what the rig processes get in normal use.
# Output: a table on stdout; build/bench/bench.json plus the raw files beside it.
set -u

cd "$(dirname "$0")/.." || exit 1
OUT=build/bench
BIN=${HILRIG_BIN:-build/bin}   # make bench: the build being benched
PORT=${BENCH_PORT:-7790}
RIG_URL="udpm://239.255.76.67:$PORT?ttl=0"
PP_URL="udpm://239.255.76.67:$((PORT + 1))?ttl=0"
PRIO=80
DURATION_S=${BENCH_DURATION_S:-10}   # shorter while iterating; quote 10 s runs
LOCKSTEP_S=${BENCH_LOCKSTEP_S:-8}
ROUNDS=${BENCH_ROUNDS:-3}
PP_COUNT=20000
PP_SIZE=200
PP_PERIOD_US=1000                                     # the rig's period (config/probe-r1.yaml)
PP_PACED_COUNT=$((DURATION_S * 1000000 / PP_PERIOD_US))   # as long as (b): as many samples

say() { echo "bench: $*"; }

# --- children: remember every one, kill them all on any exit ------------------------------------
children=()
cleanup() {
    local pids=("${children[@]}") pid
    for pid in "${pids[@]}"; do kill -TERM "$pid" 2>/dev/null; done
    for pid in "${pids[@]}"; do wait_or_kill "$pid" 5; done   # > timeout -k 3
}
trap cleanup EXIT
trap 'say "interrupted"; exit 130' INT TERM

# Waits up to $2 seconds for child $1, SIGKILL after that; sets WAIT_RC and forgets the pid so
# that cleanup never signals a number the system may have handed to someone else.
wait_or_kill() {
    local pid=$1 left=$(( $2 * 10 )) keep=() p
    while kill -0 "$pid" 2>/dev/null && [ "$left" -gt 0 ]; do sleep 0.1; left=$((left - 1)); done
    kill -0 "$pid" 2>/dev/null && { say "pid $pid did not exit, killing it"; kill -KILL "$pid" 2>/dev/null; }
    wait "$pid" 2>/dev/null; WAIT_RC=$?
    for p in "${children[@]}"; do [ "$p" != "$pid" ] && keep+=("$p"); done
    children=("${keep[@]}")
}

mkdir -p "$OUT" || exit 1

# --- (k) across hosts: two network namespaces (run at the end, or alone with BENCH_ONLY=k) ------
# The rig's state -> command path between two "hosts" against the raw round trip of the same link:
# a veth into a bridge and out of another veth, each namespace with a stack of its own, udpm with
# ttl=1 as between two hosts on one LAN. Namespaces on one machine: the link costs what the
# kernel's bridge costs, not a wire and a switch; the two ends still share CPUs.
XH_PORT=$((PORT + 6))
XH_URL="udpm://239.255.76.67:$XH_PORT?ttl=1"
cross_host() {
    local d=$OUT/cross-host round rtx=() reason=""
    rm -rf "$d"; mkdir -p "$d"
    chrt -f "$PRIO" true 2>/dev/null && rtx=(--rt)
    # shellcheck source=../tests/integration/netns.bash
    if ! source tests/integration/netns.bash 2>/dev/null; then
        reason="tests/integration/netns.bash not found"
    elif ! netns_up "bx$$" 2 "$XH_PORT"; then
        reason=$NETNS_WHY
    fi
    if [ -n "$reason" ]; then
        say "(k) across hosts: skipped: $reason"
    else
        trap 'cleanup; netns_down' EXIT
        say "(k) across hosts: namespaces $NETNS_PREFIX-1 ($(netns_addr 1)) and -2 ($(netns_addr 2)) on a bridge," \
            "$XH_URL: ping-pong paced every $PP_PERIOD_US us, then plant | controller, ${DURATION_S} s," \
            "$ROUNDS round(s)..."
        for round in $(seq 1 "$ROUNDS"); do
            local r=$d/round-$round
            mkdir -p "$r"
            # the ping-pong: the echo in the controller's namespace, the pinger in the plant's
            ip netns exec "$NETNS_PREFIX-2" "$BIN/rig-pingpong" --echo --lcm-url "$XH_URL" --idle-s 10 "${rtx[@]}" \
                >"$r/echo.log" 2>&1 & children+=($!); local echo_pid=$!
            sleep 0.3
            local name limit args
            for name in pingpong-paced pingpong; do
                if [ $name = pingpong-paced ]; then
                    limit=$((DURATION_S + 40)) args=(--count "$PP_PACED_COUNT" --period-us "$PP_PERIOD_US")
                else
                    limit=40 args=(--count 5000)
                fi
                ip netns exec "$NETNS_PREFIX-1" timeout -k 3 "$limit" "$BIN/rig-pingpong" --size "$PP_SIZE" \
                    --lcm-url "$XH_URL" "${rtx[@]}" "${args[@]}" --json "$r/$name.json" >"$r/$name.log" 2>&1 &
                children+=($!)
                wait_or_kill "${children[-1]}" $((limit + 5))
                [ "$WAIT_RC" -ne 0 ] && {
                    notes+=("(k) rig-pingpong ($name) exited with $WAIT_RC: $(tail -n 1 "$r/$name.log")")
                    say "${notes[-1]}"
                }
            done
            kill -TERM "$echo_pid" 2>/dev/null
            wait_or_kill "$echo_pid" 3
            # the rig: as (b), the controller first, the plant in the other namespace; on one
            # group, then with lanes (the loops reading their lane: no LCM receive thread between)
            local lanes sfx
            for lanes in false true; do
                sfx=""; [ $lanes = true ] && sfx=-lanes
                local common=(--config config/probe-r1.yaml --lcm-url "$XH_URL" --set plant.duration_s="$DURATION_S"
                              --set bus.lanes=$lanes "${rtx[@]}")
                ip netns exec "$NETNS_PREFIX-2" timeout -k 3 $((DURATION_S + 25)) "$BIN/rig-controller" "${common[@]}" \
                    --stats "$r/controller$sfx.json" >"$r/controller$sfx.log" 2>&1 & children+=($!); local ctl=$!
                sleep 0.5
                ip netns exec "$NETNS_PREFIX-1" timeout -k 3 $((DURATION_S + 15)) "$BIN/rig-plant" "${common[@]}" \
                    --stats "$r/plant$sfx.json" >"$r/plant$sfx.log" 2>&1 & children+=($!); local plant=$!
                wait_or_kill "$plant" $((DURATION_S + 20))
                [ "$WAIT_RC" -ne 0 ] &&
                    { notes+=("(k) rig-plant exited with $WAIT_RC, see $r/plant$sfx.log"); say "${notes[-1]}"; }
                kill -TERM "$ctl" 2>/dev/null
                wait_or_kill "$ctl" 5
                [ "$WAIT_RC" -ne 0 ] && [ "$WAIT_RC" -ne 143 ] &&
                    { notes+=("(k) rig-controller exited with $WAIT_RC, see $r/controller$sfx.log"); say "${notes[-1]}"; }
            done
        done
        netns_down
        trap cleanup EXIT
    fi
    XH_REASON=$reason XH_ROUNDS=$ROUNDS XH_URL=$XH_URL XH_SUBNET=${NETNS_SUBNET:-} XH_RT=${#rtx[@]} \
    XH_NOTES="$(printf '%s\n' "${notes[@]}" | grep '^(k)')" python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
d = f"{out}/cross-host"
def load(p):
    try: return json.load(open(p))
    except (OSError, ValueError): return None
g = lambda x, k: x.get(k) if isinstance(x, dict) else None
ratio = lambda a, b: round(a / b, 2) if a is not None and b else None
reason = os.environ["XH_REASON"]
res = {"goal": 1.2, "url": os.environ["XH_URL"],
       "where": "two network namespaces on one VM, a veth pair each into one Linux bridge: the link "
                "is the kernel's bridge, not a wire and a switch, and both ends share the VM's CPUs",
       "notes": [n for n in os.environ["XH_NOTES"].splitlines() if n]}
if reason:
    res["skipped"] = reason   # said above, in one line
else:
    sub = os.environ["XH_SUBNET"]
    res.update({"namespaces": {"plant, pinger": f"{sub}.1", "controller, echo": f"{sub}.2"},
                "realtime": os.environ["XH_RT"] != "0", "rounds": []})
    for n in range(1, int(os.environ["XH_ROUNDS"]) + 1):
        r = f"{d}/round-{n}"
        pp, b2b, p, c, pl, cl = (load(f"{r}/{f}.json") for f in ("pingpong-paced", "pingpong", "plant", "controller",
                                                                   "plant-lanes", "controller-lanes"))
        cmd, cmdl = g(p, "command_latency"), g(pl, "command_latency")
        res["rounds"].append({
            "round": n, "pingpong_paced": pp, "pingpong": b2b, "command_latency": cmd,
            "state_transit": g(c, "state_transit"), "command_transit": g(p, "command_transit"),
            "controller_lateness": g(c, "lateness"), "plant_lateness": g(p, "lateness"),
            "plant_missed": g(p, "missed"), "controller_missed": g(c, "missed"),
            "ratio": {k: ratio(g(cmd, k), g(pp, k)) for k in ("p50", "p99")},
            "ratio_back_to_back": {k: ratio(g(cmd, k), g(b2b, k)) for k in ("p50", "p99")},
            "lanes": {"command_latency": cmdl, "state_transit": g(cl, "state_transit"),
                      "command_transit": g(pl, "command_transit"), "plant_missed": g(pl, "missed"),
                      "ratio": {k: ratio(g(cmdl, k), g(pp, k)) for k in ("p50", "p99")}}})
    # each ratio: the median of the rounds' (the round it comes from beside it)
    res["ratio"], res["met"], res["median_round"] = {}, {}, {}
    res["lanes"] = {"ratio": {}, "met": {}}
    for k in ("p50", "p99"):
        for key, of in (("one group", lambda rd: rd["ratio"][k]), ("lanes", lambda rd: rd["lanes"]["ratio"][k])):
            ranked = sorted((rd for rd in res["rounds"] if of(rd) is not None), key=of)
            mid = ranked[(len(ranked) - 1) // 2] if ranked else None
            into = res if key == "one group" else res["lanes"]
            into["ratio"][k] = mid and of(mid)
            into["met"][k] = mid is not None and of(mid) <= res["goal"]
            if key == "one group": res["median_round"][k] = mid and mid["round"]
    print()
    print("across hosts (k), two namespaces      p50 us   p99 us   (the plant in one, the controller in the other)")
    for rd in res["rounds"]:
        f = lambda x, k: "n/a" if g(x, k) is None else g(x, k)
        pp, cmd, st, ct = rd["pingpong_paced"], rd["command_latency"], rd["state_transit"], rd["command_transit"]
        print(f"  round {rd['round']}: ping-pong RTT paced    {f(pp, 'p50'):>6}   {f(pp, 'p99'):>6}   "
              f"(back to back {f(rd['pingpong'], 'p50')} / {f(rd['pingpong'], 'p99')})")
        print(f"           state->command         {f(cmd, 'p50'):>6}   {f(cmd, 'p99'):>6}   "
              f"ratio {rd['ratio']['p50']} / {rd['ratio']['p99']}; hops: state {f(st, 'p50')} / {f(st, 'p99')}, "
              f"command {f(ct, 'p50')} / {f(ct, 'p99')}; missed: plant {rd['plant_missed']}, "
              f"controller {rd['controller_missed']}")
        ln = rd["lanes"]
        print(f"           with lanes             {f(ln['command_latency'], 'p50'):>6}   "
              f"{f(ln['command_latency'], 'p99'):>6}   ratio {ln['ratio']['p50']} / {ln['ratio']['p99']}; hops: state "
              f"{f(ln['state_transit'], 'p50')} / {f(ln['state_transit'], 'p99')}, command "
              f"{f(ln['command_transit'], 'p50')} / {f(ln['command_transit'], 'p99')}; missed: plant {ln['plant_missed']}")
    fmt = lambda k: ("n/a" if res["ratio"][k] is None
                     else f"{res['ratio'][k]:.2f} ({'met' if res['met'][k] else 'not met'})")
    print(f"  state->command / ping-pong RTT paced, across the link: p50 {fmt('p50')}, p99 {fmt('p99')}; goal <= 1.2"
          + (f"; median of {len(res['rounds'])} rounds" if len(res["rounds"]) > 1 else ""))
    fl = lambda k: ("n/a" if res["lanes"]["ratio"][k] is None
                    else f"{res['lanes']['ratio'][k]:.2f} ({'met' if res['lanes']['met'][k] else 'not met'})")
    print(f"  the same with lanes (bus.lanes: true): p50 {fl('p50')}, p99 {fl('p99')}")
    one = g(g(load(f"{out}/bench.json"), "issue14"), "plant state->command p50 / ping-pong RTT p50")
    if one:
        print(f"  (on one host, section (b)/(c): p50 ratio {one.get('ratio')})")
    print("  " + res["where"])
for n in res["notes"]:
    print("note: " + n)
path = f"{out}/bench.json"
bench = load(path) or {}
bench["cross_host"] = res
with open(path, "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
PY
}
if [ -n "${BENCH_ONLY:-}" ]; then
    case $BENCH_ONLY in
    k) notes=(); cross_host ;;
    l) BENCH_PORT="$PORT" bash scripts/bench-can-rt.sh ;;
    *) say "BENCH_ONLY=$BENCH_ONLY: only section k (across hosts) or l (CAN in real time) runs alone"; exit 2 ;;
    esac
    exit 0
fi

rm -f "$OUT"/cyclictest.hist "$OUT"/cyclictest.log "$OUT"/plant.json "$OUT"/controller.json \
      "$OUT"/plant.log "$OUT"/controller.log "$OUT"/pingpong.json "$OUT"/pingpong.log \
      "$OUT"/pingpong-paced.json "$OUT"/pingpong-paced.log \
      "$OUT"/echo.log "$OUT"/bench.json "$OUT"/notes.txt
notes=()

# --- conditions -----------------------------------------------------------------------------
# SCHED_FIFO: the same answer for every process, so ask once (chrt is util-linux, always there).
if chrt -f "$PRIO" true 2>/dev/null; then
    rt=1
else
    rt=0
    notes+=("SCHED_FIFO $PRIO refused (not root / no CAP_SYS_NICE): every run is at normal priority")
    say "warning: ${notes[-1]}"
fi

pm_qos=0
ct_pm=(--default-system)          # cyclictest would otherwise hold cpu_dma_latency=0 for itself only
if [ "${BENCH_PM_QOS:-0}" = 1 ]; then
    # The request lasts while the file is open: fd 9 stays open, inherited, until this script ends.
    if [ -w /dev/cpu_dma_latency ] && exec 9>/dev/cpu_dma_latency && printf '0' >&9; then
        pm_qos=1
        ct_pm=()
        notes+=("/dev/cpu_dma_latency held at 0 us for all runs (BENCH_PM_QOS=1)")
    else
        notes+=("BENCH_PM_QOS=1 but /dev/cpu_dma_latency is not writable: untuned system")
        say "warning: ${notes[-1]}"
    fi
fi

# Multicast: LCM udpm needs a route for 239.0.0.0/8 (a host without a default route has none).
mcast=1
if command -v ip >/dev/null && ! ip route get 239.255.76.67 >/dev/null 2>&1; then
    if [ "$(id -u)" -eq 0 ]; then
        say "no multicast route: adding it (ip link set lo up; ip route add 239.0.0.0/8 dev lo)"
        if ip link set lo up && ip route add 239.0.0.0/8 dev lo; then
            notes+=("added multicast route 239.0.0.0/8 dev lo")
        else
            mcast=0
        fi
    else
        mcast=0
    fi
    if [ "$mcast" = 0 ]; then
        notes+=("no multicast route: run 'sudo ip link set lo up && sudo ip route add 239.0.0.0/8 dev lo'")
        say "error: ${notes[-1]}; skipping the rig and ping-pong runs"
    fi
fi

# --- (a) to (c), BENCH_ROUNDS times ---------------------------------------------------------------
# On a shared machine the floors move by a third from one minute to the next: each round runs the
# three back to back (round 1 into build/bench, round N into build/bench/round-N) and the issue's
# table takes each ratio within its round, then the median of the rounds.
for round in $(seq 1 "$ROUNDS"); do
    R=$OUT
    [ "$round" -gt 1 ] && { R=$OUT/round-$round; rm -rf "$R"; mkdir -p "$R"; say "round $round of $ROUNDS, into $R"; }
    # --- (a) cyclictest -----------------------------------------------------------------------------
    ct_rt=0
    if ! command -v cyclictest >/dev/null; then
        notes+=("cyclictest not found (package rt-tests; scripts/install-deps.sh)")
        say "error: ${notes[-1]}"
    else
        say "(a) cyclictest: 1 kHz for ${DURATION_S} s..."
        ct=(cyclictest -m -i 1000 -D "$DURATION_S" -q -h 10000 --histfile="$R/cyclictest.hist" "${ct_pm[@]}")
        [ "$rt" = 1 ] && { ct+=(-p "$PRIO"); ct_rt=1; }
        echo "${ct[*]}" >"$R/cyclictest.log"
        timeout -k 3 $((DURATION_S + 10)) "${ct[@]}" >>"$R/cyclictest.log" 2>&1 & children+=($!)
        wait_or_kill "${children[-1]}" $((DURATION_S + 15))
        if [ "$WAIT_RC" -ne 0 ]; then
            if grep -q "Unable to change scheduling policy" "$R/cyclictest.log"; then
                # It checks for SCHED_FIFO permission at start even without -p: no unprivileged run.
                notes+=("cyclictest not measured: it refuses to start without SCHED_FIFO permission, even without -p; run as root or raise 'ulimit -r'")
            else
                notes+=("cyclictest exited with $WAIT_RC, see $R/cyclictest.log")
            fi
            say "error: ${notes[-1]}"
        fi
    fi

    # --- (b) the rig --------------------------------------------------------------------------------
    rig_ok=1
    for f in "$BIN/rig-plant" "$BIN/rig-controller" config/probe-r1.yaml; do
        [ -e "$f" ] || { rig_ok=0; notes+=("rig not measured: $f is missing"); say "${notes[-1]}"; }
    done
    # rig_run SUFFIX [options]: plant + controller into $R/plant$SUFFIX.json, controller$SUFFIX.json
    rig_run() {
        local sfx=$1; shift
        common=(--config config/probe-r1.yaml --lcm-url "$RIG_URL" --set plant.duration_s="$DURATION_S" "$@")
        [ "$rt" = 1 ] && common+=(--rt)
        # Controller first so that it is listening when the first state goes out; timeout caps both.
        timeout -k 3 $((DURATION_S + 25)) "$BIN/rig-controller" "${common[@]}" --stats "$R/controller$sfx.json" \
            >"$R/controller$sfx.log" 2>&1 & children+=($!); ctl=$!
        sleep 0.5
        timeout -k 3 $((DURATION_S + 15)) "$BIN/rig-plant" "${common[@]}" --stats "$R/plant$sfx.json" \
            >"$R/plant$sfx.log" 2>&1 & children+=($!); plant=$!
        wait_or_kill "$plant" $((DURATION_S + 20))
        [ "$WAIT_RC" -ne 0 ] && { notes+=("rig-plant exited with $WAIT_RC, see $R/plant$sfx.log"); say "${notes[-1]}"; }
        kill -TERM "$ctl" 2>/dev/null
        wait_or_kill "$ctl" 5
        # 143 = our SIGTERM through timeout(1): expected.
        [ "$WAIT_RC" -ne 0 ] && [ "$WAIT_RC" -ne 143 ] && { notes+=("rig-controller exited with $WAIT_RC, see $R/controller$sfx.log"); say "${notes[-1]}"; }
        for p in plant controller; do
            [ -s "$R/$p$sfx.json" ] || { notes+=("no stats from rig-$p ($R/$p$sfx.json missing: does it support --stats?), see $R/$p$sfx.log"); say "${notes[-1]}"; }
        done
    }
    if [ "$rig_ok" = 1 ] && [ "$mcast" = 1 ]; then
        say "(b) rig: plant + controller$([ "$rt" = 1 ] && echo ", --rt"), ${DURATION_S} s on $RIG_URL, then with lanes..."
        rig_run ""
        rig_run -lanes --set bus.lanes=true   # the state and the command on lanes the loops read (core/lane.h)
    fi

    # --- (c) ping-pong ------------------------------------------------------------------------------
    if [ ! -x "$BIN/rig-pingpong" ]; then
        notes+=("ping-pong not measured: $BIN/rig-pingpong is missing (run make all)")
        say "${notes[-1]}"
    elif [ "$mcast" = 1 ]; then
        say "(c) ping-pong on $PP_URL, $PP_SIZE bytes: $PP_COUNT round trips back to back," \
            "then $PP_PACED_COUNT paced every $PP_PERIOD_US us..."
        pprt=(); [ "$rt" = 1 ] && pprt=(--rt)
        "$BIN/rig-pingpong" --echo --lcm-url "$PP_URL" --idle-s 10 "${pprt[@]}" >"$R/echo.log" 2>&1 & children+=($!); echo_pid=$!
        # pingpong NAME TIMEOUT_S ARGS...: one pinger run into NAME.json / NAME.log. On SIGTERM from
        # timeout it still writes what it measured.
        pingpong() {
            local name=$1 limit=$2; shift 2
            timeout -k 3 "$limit" "$BIN/rig-pingpong" --size "$PP_SIZE" --lcm-url "$PP_URL" "${pprt[@]}" "$@" \
                --json "$R/$name.json" >"$R/$name.log" 2>&1 & children+=($!)
            wait_or_kill "${children[-1]}" $((limit + 5))
            [ "$WAIT_RC" -ne 0 ] &&
                { notes+=("rig-pingpong ($name) exited with $WAIT_RC: $(tail -n 1 "$R/$name.log")"); say "${notes[-1]}"; }
        }
        pingpong pingpong 40 --count "$PP_COUNT"   # normally 2-3 s
        pingpong pingpong-paced $((DURATION_S + 40)) --count "$PP_PACED_COUNT" --period-us "$PP_PERIOD_US"
        kill -TERM "$echo_pid" 2>/dev/null
        wait_or_kill "$echo_pid" 3
    fi
    cleanup
done

# --- table, ratios, bench.json ------------------------------------------------------------------
BENCH_NOTES="$(printf '%s\n' "${notes[@]}")" OUT="$OUT" RT="$rt" CT_RT="$ct_rt" PM_QOS="$pm_qos" PRIO="$PRIO" DURATION_S="$DURATION_S" \
PP_COUNT="$PP_COUNT" PP_SIZE="$PP_SIZE" PP_PERIOD_US="$PP_PERIOD_US" RIG_URL="$RIG_URL" PP_URL="$PP_URL" python3 - <<'EOF'
import json, os, platform, sys
sys.path.insert(0, "scripts")   # bench_json.py (the cwd is the repo root)
import bench_json

out = os.environ["OUT"]
notes = [l for l in os.environ["BENCH_NOTES"].splitlines() if l]
KEYS = ("count", "p50", "p99", "p999", "max")

def load(name):
    path = os.path.join(out, name)
    try:
        with open(path) as f:
            return json.load(f)
    except FileNotFoundError:
        return None
    except ValueError as e:
        notes.append("%s is not valid JSON (%s)" % (path, e))
        return None

def cyclictest(path):
    """cyclictest's quantiles (bench_json.cyclictest); an empty histogram said in the notes."""
    if not os.path.exists(path):
        return None
    q = bench_json.cyclictest(path)
    if q is None:
        notes.append("cyclictest histogram %s is empty" % path)
    return q

ct = cyclictest(os.path.join(out, "cyclictest.hist"))
plant, ctl, pp = load("plant.json"), load("controller.json"), load("pingpong.json")
pp_paced = load("pingpong-paced.json")

def part(obj, key):
    d = obj.get(key) if isinstance(obj, dict) else None
    if isinstance(d, dict) and all(isinstance(d.get(k), (int, float)) for k in KEYS):
        return d
    if obj is not None:
        notes.append("%s stats have no complete '%s' (want %s)" % (obj.get("process", "?"), key, ", ".join(KEYS)))
    return None

rows = [
    ("cyclictest wake-up lateness", ct),
    ("plant tick lateness", part(plant, "lateness")),
    ("controller wake-up lateness", part(ctl, "lateness")),
    ("controller compute", part(ctl, "compute")),
    ("plant state->command latency", part(plant, "command_latency")),
    ("ping-pong RTT (%s B) paced" % os.environ["PP_SIZE"], pp_paced),
    ("  back to back", pp),
]

def ratio(a, b, k):
    if not a or not b or not b.get(k):
        return None
    return round(a[k] / b[k], 2)

plant_lat, ctl_lat, cmd_lat = rows[1][1], rows[2][1], rows[4][1]
# The floor of state->command is the paced round trip: each hop of the rig follows a period of
# sleep, as each of the paced ping-pong's does; back to back both ends stay hot (docs/timing.md).
ratios = {
    "command_latency_over_pingpong_paced_rtt": {k: ratio(cmd_lat, pp_paced, k) for k in ("p50", "p99")},
    "controller_lateness_over_cyclictest": {k: ratio(ctl_lat, ct, k) for k in ("p50", "p99", "max")},
    "plant_lateness_over_cyclictest": {k: ratio(plant_lat, ct, k) for k in ("p50", "p99", "max")},
    "command_latency_over_pingpong_rtt": {k: ratio(cmd_lat, pp, k) for k in ("p50", "p99")},
}
# What the rig processes measure (plant/main.c, controller/main.c): the controller's lateness is
# its wake-up wall time minus the state's utime, i.e. the plant's tick time; the plant's
# command latency runs from just before it publishes state k to the arrival of the command
# answering k, both on CLOCK_MONOTONIC.
wake_note = ("cyclictest and the plant's tick lateness are the same quantity (timer wake-up after "
             "an absolute deadline). The controller's wake-up lateness is counted from the plant's "
             "tick time, so it also holds the plant's own lateness, its integration step and one "
             "LCM hop: expect it above cyclictest.")
path_note = ("state->command is a round trip, not one-way: the plant times it from just before it "
             "publishes a state to the arrival of the command computed from it (plant -> "
             "controller -> plant); ping-pong is also a round trip, through a zero-work echo, paced "
             "at the rig's period so that both ends wake from sleep as the rig's do. The ratio is "
             "like for like: the excess is the controller's wake-up and compute. Back to back "
             "(both ends hot) is shown for reference.")

rt = os.environ["RT"] == "1"
cond = "%s, 1 kHz, %s s runs, %s" % (
    "SCHED_FIFO %s + mlockall" % os.environ["PRIO"] if rt else "normal priority (SCHED_FIFO refused)",
    os.environ["DURATION_S"],
    "cpu_dma_latency held at 0" if os.environ["PM_QOS"] == "1" else "untuned power management")
print()
print("bench: " + cond)
print("%-32s %8s %7s %7s %7s %7s  (us)" % ("", "count", "p50", "p99", "p99.9", "max"))
for name, d in rows:
    if d:
        print("%-32s %8d %7d %7d %7d %7d" % ((name,) + tuple(int(d[k]) for k in KEYS)))
    else:
        print("%-32s %8s" % (name, "not measured"))
if plant or ctl:
    print("missed: plant %s ticks, controller %s deadlines (wake-up lateness + compute > period)"
          % ((plant or {}).get("missed", "?"), (ctl or {}).get("missed", "?")))
if pp:
    print("ping-pong lost: %s of %s back to back" % (pp.get("lost"), pp.get("sent", pp.get("count"))))
if pp_paced:
    print("ping-pong paced every %s us: lost %s of %s, missed %s deadlines, send lateness p50 %s p99 %s us"
          % (pp_paced.get("period_us"), pp_paced.get("lost"), pp_paced.get("sent"), pp_paced.get("missed"),
             (pp_paced.get("lateness") or {}).get("p50"), (pp_paced.get("lateness") or {}).get("p99")))

def fmt(r):
    return "  ".join("%s x%s" % (k, "n/a" if v is None else v) for k, v in r.items())
print()
print("controller wake-up lateness / cyclictest:    " + fmt(ratios["controller_lateness_over_cyclictest"]))
print("  (plant tick lateness / cyclictest:          " + fmt(ratios["plant_lateness_over_cyclictest"]) + ")")
print("  " + wake_note)
print("plant state->command / ping-pong RTT paced:  " + fmt(ratios["command_latency_over_pingpong_paced_rtt"]))
print("  (/ ping-pong RTT back to back:              " + fmt(ratios["command_latency_over_pingpong_rtt"]) + ")")
print("  " + path_note)

# The critical path of one tick, step by step, from timestamps the processes take themselves
# (docs/timing.md): monotonic within a process, wall clock (the seal's sent_us) across two.
steps = [
    ("plant: tick deadline -> woken", part(plant, "lateness")),
    ("plant: woken -> state published", part(plant, "wake_to_publish")),
    ("  of which integration", part(plant, "integrate_after_wake")),
    ("bus: state sent -> controller woken", part(ctl, "state_transit")),
    ("controller: woken -> command published", part(ctl, "wake_to_command")),
    ("bus: command sent -> plant received", part(plant, "command_transit")),
]
print()
print("critical path, one tick          %8s %7s %7s %7s %7s  (us)" % ("count", "p50", "p99", "p99.9", "max"))
for name, d in steps:
    if d:
        print("%-38s %2s %7d %7d %7d %7d" % ((name, "") + tuple(int(d[k]) for k in KEYS[1:])))
    else:
        print("%-38s not measured" % name)
path_steps = [d for n, d in steps if not n.startswith(" ")]
if all(path_steps):
    print("  sum of the p50s %d us, of the p99s %d us (percentiles do not add: a bound, not a figure)"
          % (sum(d["p50"] for d in path_steps), sum(d["p99"] for d in path_steps)))
for n in notes:
    print("note: " + n)

# Every round's figures for the issue's table (section (h)): round 1 is the one above.
rounds = []
for n, sub in enumerate([""] + sorted((d + "/" for d in os.listdir(out) if d.startswith("round-")),
                                      key=lambda d: int(d[6:-1]))):
    pl, cl = load(sub + "plant.json") or {}, load(sub + "controller.json") or {}
    ll, lc = load(sub + "plant-lanes.json") or {}, load(sub + "controller-lanes.json") or {}
    rounds.append({"round": n + 1, "cyclictest": cyclictest(os.path.join(out, sub + "cyclictest.hist")),
                   "plant_lateness": pl.get("lateness"), "controller_lateness": cl.get("lateness"),
                   "command_latency": pl.get("command_latency"), "plant_missed": pl.get("missed"),
                   "controller_missed": cl.get("missed"),
                   "lanes": {"plant_lateness": ll.get("lateness"), "controller_lateness": lc.get("lateness"),
                             "command_latency": ll.get("command_latency"), "state_transit": lc.get("state_transit"),
                             "command_transit": ll.get("command_transit")},
                   "pingpong": load(sub + "pingpong.json"), "pingpong_paced": load(sub + "pingpong-paced.json")})

bench = {
    "rounds": rounds,
    "conditions": {"realtime": rt, "priority": int(os.environ["PRIO"]) if rt else None,
                   "cyclictest_realtime": os.environ["CT_RT"] == "1",
                   "cpu_dma_latency_0": os.environ["PM_QOS"] == "1",
                   "duration_s": int(os.environ["DURATION_S"]),
                   "kernel": platform.release(), "cpus": os.cpu_count(),
                   "rig_url": os.environ["RIG_URL"], "pingpong_url": os.environ["PP_URL"]},
    "unit": "us",
    "cyclictest": ct,
    "plant": plant,
    "controller": ctl,
    "pingpong": pp,
    "pingpong_paced": pp_paced,
    "ratios": ratios,
    "critical_path": {n.strip(): d for n, d in steps},
    "lateness_meaning": wake_note,
    "command_latency_path": path_note,
    "notes": notes,
}
with open(os.path.join(out, "bench.json"), "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
print("bench: wrote %s (raw files beside it)" % os.path.join(out, "bench.json"))
EOF

# --- (d) the integrators: CVODE beside a fixed-step RK4, per rig, open loop ---------------------
# Simulated seconds per wall second without a controller in the loop, and the cost of the same
# accuracy with RK4 (rig-simbench measures both against a tight-tolerance reference run).
say "(d) integrators: CVODE vs RK4 on every rig's model, 2 s open loop..."
sims=()
for cfg in config/*.yaml; do
    rig=$(basename "$cfg" .yaml)
    sets=()
    [ -f "config/scenarios/$rig-open-loop.csv" ] && sets=(--set "plant.scenario=scenarios/$rig-open-loop.csv")
    if timeout 120 "$BIN/rig-simbench" --config "$cfg" "${sets[@]}" > "$OUT/simbench-$rig.json" 2> "$OUT/simbench-$rig.log"; then
        sims+=("$OUT/simbench-$rig.json")
    else
        say "note: rig-simbench on $rig failed: $(tail -n 1 "$OUT/simbench-$rig.log")"
    fi
done
python3 - "$OUT/bench.json" "${sims[@]}" <<'PY'
import json, sys
path, files = sys.argv[1], sys.argv[2:]
rows = [json.load(open(f)) for f in files]
print()
print("integrators, 2 s open loop      CVODE x real time   RK4 step    RK4 x real time   RK4/CVODE wall   RK4/CVODE rhs evals   (error CVODE / RK4)")
for r in rows:
    c, k = r["cvode"], r["rk4"]
    print(f"  {r['rig']:<12} {r['model']:<10} {c['realtime_factor']:>10.1f}   {k['step_s']*1e6:>8.3g} us  {k['realtime_factor']:>12.1f}   "
          f"{r['wall_ratio_rk4_over_cvode']:>12.3g}   {r['rhs_ratio_rk4_over_cvode']:>14.3g}        ({c['error']:.2g} / {k['error']:.2g})")
bench = json.load(open(path)) if files is not None else {}
bench["integrators"] = rows
with open(path, "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
PY

# --- (e) the control laws: compute per tick, off the bus, and instructions per tick -------------
say "(e) control laws: time per tick (10 000 ticks) and callgrind instructions per tick..."
laws=()
# each rig with its own law, and the probe holder with the tele-echography law on an expert's
# stream (tools/law_trial.h: its interpolation on SO(3) and two inverse models a tick)
for cfg in config/*.yaml config/probe.yaml:probe; do
    rig=$(basename "${cfg%%:*}" .yaml) law_set=()
    case $cfg in *:*) rig=$rig-${cfg##*:} law_set=(--set "controller.law=${cfg##*:}") cfg=${cfg%%:*} ;; esac
    "$BIN/rig-lawbench" --config "$cfg" "${law_set[@]}" > "$OUT/lawbench-$rig.json" 2> "$OUT/lawbench-$rig.log" || { say "note: rig-lawbench on $rig failed"; continue; }
    ir=""
    if command -v valgrind >/dev/null && command -v callgrind_annotate >/dev/null; then
        timeout 120 valgrind --tool=callgrind --callgrind-out-file="$OUT/callgrind-$rig.out" --toggle-collect=law_step \
            "$BIN/rig-lawbench" --config "$cfg" "${law_set[@]}" --ticks 1000 > /dev/null 2>&1 \
          && ir=$(callgrind_annotate "$OUT/callgrind-$rig.out" 2>/dev/null | sed -n 's/^ *\([0-9,]*\) .*PROGRAM TOTALS.*/\1/p' | tr -d ,)
    fi
    echo "{\"file\":\"$OUT/lawbench-$rig.json\",\"instructions_1000_ticks\":${ir:-null}}" > "$OUT/callgrind-$rig.json"
    laws+=("$rig")
done
python3 - "$OUT" "${laws[@]}" <<'PY'
import json, sys
out, rigs = sys.argv[1], sys.argv[2:]
print()
print("control laws, per tick           p50 ns   p99 ns   max ns   p99 share of 1 ms   instructions/tick")
rows = []
for rig in rigs:
    r = json.load(open(f"{out}/lawbench-{rig}.json"))
    ir = json.load(open(f"{out}/callgrind-{rig}.json"))["instructions_1000_ticks"]
    r["instructions_per_tick"] = ir / 1000 if ir else None
    rows.append(r)
    n = r["ns"]
    print(f"  {rig:<12} {r['law']:<12} {n['p50']:>8} {n['p99']:>8} {n['max']:>8}   {r['share_of_period']['p99']:>16.2e}   "
          f"{r['instructions_per_tick'] if r['instructions_per_tick'] is not None else 'n/a':>10}")
path = f"{out}/bench.json"
bench = json.load(open(path))
bench["laws"] = rows
with open(path, "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
PY

# --- (h) lockstep per rig, and the issue's table (issue 14) ---------------------------------------
# A closed-loop lockstep run of every rig (scripts/launch.sh --lockstep: plant, controller, teleop,
# logger; LOCKSTEP_S of rig time): the wall time per tick from the plant's own clock (its first
# state published to its last, per tick: a mean), beside its floor: the mean back-to-back
# ping-pong round trip (3000, just before the run) + the plant's integration of one tick (d,
# CVODE) + the law's compute (e); the p50 tick against the p50 round trip beside it. Then the
# issue's table: each figure of this run, its floor from this run, the ratio and the goal.
say "(h) lockstep: every rig, ${LOCKSTEP_S} s of rig time closed loop (plant, controller, teleop, logger), one group and lanes..."
LS_URL="udpm://239.255.76.67:$((PORT + 4))?ttl=0"
# lockstep NAME CONFIG [launch options]: one run into $OUT/lockstep-NAME, its floor's round trip
# measured just before it (3000 back to back into lockstep-NAME.pingpong.json): on a shared
# machine the floor itself moves by a third between two minutes, so each run has its own.
lockstep() {
    local name=$1 cfg=$2; shift 2
    rm -rf "$OUT/lockstep-$name"
    if [ -x "$BIN/rig-pingpong" ]; then
        "$BIN/rig-pingpong" --echo --lcm-url "$PP_URL" --idle-s 5 > /dev/null 2>&1 & local echo_pid=$!
        timeout -k 3 30 "$BIN/rig-pingpong" --size "$PP_SIZE" --lcm-url "$PP_URL" --count 3000 \
            --json "$OUT/lockstep-$name.pingpong.json" > "$OUT/lockstep-$name.pingpong.log" 2>&1 ||
            say "note: the ping-pong before $name failed: $(tail -n 1 "$OUT/lockstep-$name.pingpong.log")"
        kill -TERM "$echo_pid" 2> /dev/null; wait "$echo_pid" 2> /dev/null
    fi
    timeout -k 3 120 scripts/launch.sh "$cfg" --lockstep --duration "$LOCKSTEP_S" --lcm-url "$LS_URL" \
        --out "$OUT/lockstep-$name" "$@" > "$OUT/lockstep-$name.log" 2>&1 ||
        say "note: lockstep run of $name failed: $(tail -n 1 "$OUT/lockstep-$name.log")"
}
# Each rig on one group, then with lanes (bus.lanes: the state and the command on ports of their
# own, docs/timing.md); probe-r1 with lanes also without the logger, and without teleop too: who
# costs what.
for cfg in config/*.yaml; do
    rig=$(basename "$cfg" .yaml)
    lockstep "$rig" "$cfg"
    lockstep "$rig+lanes" "$cfg" --set bus.lanes=true
done
lockstep "probe-r1+lanes-logger" config/probe-r1.yaml --set bus.lanes=true --no-logger
lockstep "probe-r1+lanes-logger-teleop" config/probe-r1.yaml --set bus.lanes=true --no-logger --no-teleop
python3 - "$OUT" <<'PY'
import glob, json, os, sys
out = sys.argv[1]
path = f"{out}/bench.json"
bench = json.load(open(path))
def load(p):
    try: return json.load(open(p))
    except (OSError, ValueError): return None
# pp (back to back) is lockstep's floor: lockstep runs as fast as it can, without sleeping;
# pp_paced (every period, both ends waking from sleep) is the real-time rows' floor.
pp, pp_paced, ct = bench.get("pingpong"), bench.get("pingpong_paced"), bench.get("cyclictest")
plant, ctl = bench.get("plant") or {}, bench.get("controller") or {}
integ = {r["rig"]: r for r in bench.get("integrators", [])}
laws = {r["rig"]: r for r in bench.get("laws", [])}
lock = {}
print()
print("lockstep, closed loop      mean wall/tick us   floor us (mean RTT + integration + law)   ratio   goal <= 1.3")
for d in sorted(glob.glob(f"{out}/lockstep-*/")):
    name = os.path.basename(d.rstrip("/"))[len("lockstep-"):]   # RIG, RIG+lanes, probe-r1+lanes-logger...
    rig = name.split("+")[0]
    p, c = load(f"{d}plant.json"), load(f"{d}controller.json")
    pp_run = load(f"{out}/lockstep-{name}.pingpong.json") or pp   # the round trip just before this run
    if not p or p.get("states", 0) < 2 or not pp_run:
        print(f"  {name:<30} not measured (see {out}/lockstep-{name}.log)"); continue
    wall = p["published_span_us"] / (p["states"] - 1)
    i, l = integ.get(rig), laws.get(rig)
    integ_us = i["cvode"]["wall_s"] * 1e6 / (i["sim_s"] * 1e6 / p.get("period_us", 1000)) if i else None
    law_us = l["ns"]["p50"] / 1000 if l else None
    # the wall time per tick is a mean (a run's span over its ticks), so its floor is the mean
    # round trip; the p50 tick against the p50 round trip beside it
    rtt = pp_run.get("mean", pp_run["p50"])
    floor = rtt + (integ_us or 0) + (law_us or 0)
    ratio = round(wall / floor, 2)
    tick_p50 = (p.get("lockstep_tick") or {}).get("p50")
    floor_p50 = pp_run["p50"] + (integ_us or 0) + (law_us or 0)
    lock[name] = {"states": p["states"], "lanes": "+lanes" in name, "wall_us_per_tick": round(wall, 1),
                 "pingpong_rtt_mean": rtt, "pingpong_rtt_p50": pp_run["p50"], "pingpong": pp_run,
                 "integration_us_per_tick": integ_us and round(integ_us, 2), "law_us_per_tick": law_us,
                 "floor_us": round(floor, 1), "ratio": ratio, "goal": 1.3, "met": ratio <= 1.3,
                 "tick_p50": tick_p50, "floor_p50_us": round(floor_p50, 1),
                 "ratio_p50": tick_p50 and round(tick_p50 / floor_p50, 2),
                 "lockstep_wait": p.get("lockstep_wait"), "lockstep_tick": p.get("lockstep_tick"),
                 "state_transit": (c or {}).get("state_transit"), "command_transit": p.get("command_transit"),
                 "controller_compute": (c or {}).get("compute")}
    print(f"  {name:<30} {wall:>8.1f}   {floor:>8.1f} = {rtt} + {integ_us or 0:.1f} + {law_us or 0:.3f}"
          f"          {ratio:>5}   {'met' if ratio <= 1.3 else 'not met'}   (p50 tick {tick_p50} / "
          f"{floor_p50:.1f}: {lock[name]['ratio_p50']})")
    w, t = p.get("lockstep_wait") or {}, p.get("lockstep_tick") or {}
    print(f"  {'':<30} p50 tick {t.get('p50')} us: state out -> its command in {w.get('p50')}, state transit "
          f"{((c or {}).get('state_transit') or {}).get('p50')}, controller {((c or {}).get('compute') or {}).get('p50')}, "
          f"command transit {(p.get('command_transit') or {}).get('p50')}")

share = lambda meas, floor: round(meas / floor, 2) if meas is not None and floor else None
def row(name, meas, floor, goal, floor_b2b=None):
    r = {"measured": meas, "floor": floor, "goal": goal, "ratio": share(meas, floor)}
    r["met"] = r["ratio"] is not None and r["ratio"] <= goal
    if floor_b2b is not None:   # the back-to-back ping-pong's floor, for reference only
        r["floor_back_to_back"], r["ratio_back_to_back"] = floor_b2b, share(meas, floor_b2b)
    return name, r
g = lambda d, k: d.get(k) if isinstance(d, dict) else None
def realtime_rows(rd, lanes=False):
    """The issue's real-time rows of one round: each figure against the floors of the same round."""
    ct, pp, pp_paced = rd.get("cyclictest"), rd.get("pingpong"), rd.get("pingpong_paced")
    half = lambda p, k: g(ct, k) + g(p, k) / 2 if g(ct, k) is not None and g(p, k) is not None else None
    fig = (rd.get("lanes") or {}) if lanes else rd
    ctl_l, cmd_l = fig.get("controller_lateness"), fig.get("command_latency")
    rows = [
        row("plant tick lateness p99 / cyclictest p99", g(rd.get("plant_lateness"), "p99"), g(ct, "p99"), 1.1),
        row("controller wake-up lateness p50 / (cyclictest + RTT/2) p50", g(ctl_l, "p50"), half(pp_paced, "p50"),
            1.2, half(pp, "p50")),
        row("controller wake-up lateness p99 / (cyclictest + RTT/2) p99", g(ctl_l, "p99"), half(pp_paced, "p99"),
            1.2, half(pp, "p99")),
        row("plant state->command p50 / ping-pong RTT p50", g(cmd_l, "p50"), g(pp_paced, "p50"), 1.2, g(pp, "p50")),
        row("plant state->command p99 / ping-pong RTT p99", g(cmd_l, "p99"), g(pp_paced, "p99"), 1.2, g(pp, "p99")),
    ]
    return [(n + ", lanes", r) for n, r in rows[1:]] if lanes else rows
# Each row from the round whose ratio is the median of the rounds' (every round's ratio beside it);
# the rig on one group, then with lanes (bus.lanes: the loops read the state's and the command's
# lanes themselves)
per_round = [realtime_rows(rd) + realtime_rows(rd, True) for rd in bench.get("rounds") or [{}]]
rows = []
for i, (name, _) in enumerate(per_round[0]):
    runs = [rr[i][1] for rr in per_round]
    ranked = sorted((r for r in runs if r["ratio"] is not None), key=lambda r: r["ratio"])
    chosen = dict(ranked[(len(ranked) - 1) // 2] if ranked else runs[0])
    chosen["rounds"] = [r["ratio"] for r in runs]
    rows.append((name, chosen))
for name, r in lock.items():   # every rig as a lab runs it (plant, controller, teleop, logger), with lanes
    if not name.endswith("+lanes"): continue
    rows.append((f"lockstep wall/tick {name} / (mean RTT + integ. + law)",
                 {"measured": r["wall_us_per_tick"], "floor": r["floor_us"], "ratio": r["ratio"], "goal": 1.3, "met": r["met"]}))
print()
print("issue 14                                                      measured    floor   ratio   goal   met"
      "   back to back: floor, ratio")
for name, r in rows:
    fmt = lambda v, f=".1f": "n/a" if v is None else (format(v, f) if isinstance(v, float) else str(v))
    ref = ""
    if "floor_back_to_back" in r:
        ref = f"   {fmt(r['floor_back_to_back']):>8}  {fmt(r['ratio_back_to_back'], '.2f'):>5}"
    print(f"  {name:<58} {fmt(r['measured']):>8} {fmt(r['floor']):>8} {fmt(r['ratio'], '.2f'):>7} {r['goal']:>6}   "
          f"{'yes' if r['met'] else 'no':<3}{ref}".rstrip())
    if len(r.get("rounds", [])) > 1:
        print(f"  {'':<58} rounds: " + ", ".join(fmt(x, ".2f") for x in r["rounds"]) + " (the median above)")
print(f"  RTT: ping-pong paced every {g(pp_paced, 'period_us')} us (the rig's period: both ends wake from sleep, as "
      f"the rig's do); back to back beside it for reference; lockstep's floor is back to back")
print("  missed per round: " + ", ".join(f"plant {rd.get('plant_missed', '?')} ticks, controller "
                                      f"{rd.get('controller_missed', '?')} deadlines" for rd in bench.get("rounds", [])))
bench["lockstep"] = lock
bench["issue14"] = {name: r for name, r in rows}
with open(path, "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
PY

# --- (f) the bus's seal and a flood: what authentication costs, what a flood does ----------------
# The seal's own cost per RIG_STATE beside encoding and decoding it (rig-sealbench); then the rig
# (probe-r1, 6 s each, --rt when allowed) without a key, with one (bus.auth_key), and with a
# 50 000 datagrams/s flood of junk beside it (rig-busforge --flood) on a channel the rig does not
# use, on RIG_COMMAND (the plant's) and on RIG_STATE (the controller's): the plant's ticks slept
# through and its tick lateness, and the state -> command latency, each as a ratio to the plain
# run measured just before.
say "(f) the seal and a flood: rig-sealbench, then probe-r1 6 s: plain, keyed, flooded 50 000/s x 3..."
"$BIN/rig-sealbench" --config config/probe-r1.yaml > "$OUT/sealbench.json" 2> "$OUT/sealbench.log" ||
    say "note: rig-sealbench failed: $(tail -n 1 "$OUT/sealbench.log")"
head -c 32 /dev/urandom > "$OUT/bus.key"; chmod 600 "$OUT/bus.key"
FLOOD_URL="udpm://239.255.76.67:$((PORT + 2))?ttl=0"
rig_run() {   # rig_run NAME [FLOOD_CHANNEL] [--set ...]: plant + controller, 6 s, stats in NAME-*.json
    local name=$1 flood=$2; shift 2
    local args=(--config config/probe-r1.yaml --lcm-url "$FLOOD_URL" --set controller.start_enabled=true "$@")
    [ "$rt" = 1 ] && args+=(--rt)
    "$BIN/rig-controller" "${args[@]}" > "$OUT/$name-controller.log" 2>&1 & local ctl=$!
    sleep 0.5
    "$BIN/rig-plant" "${args[@]}" --set plant.duration_s=6 --stats "$OUT/$name-plant.json" > "$OUT/$name-plant.log" 2>&1 &
    local plant=$!
    [ -n "$flood" ] && "$BIN/rig-busforge" --lcm-url "$FLOOD_URL" --flood "$flood" --count 300000 --rate 50000 \
        > "$OUT/$name-flood.log" 2>&1
    wait "$plant"; kill -TERM "$ctl" 2>/dev/null; wait "$ctl" 2>/dev/null
}
rig_run plain ""; rig_run keyed "" --set "bus.auth_key=$PWD/$OUT/bus.key"
rig_run flood-foreign NOT_A_RIG_CHANNEL; rig_run flood-command RIG_COMMAND; rig_run flood-state RIG_STATE
python3 - "$OUT" <<'PY'
import json, os, sys
out = sys.argv[1]
def stats(name):
    try: return json.load(open(f"{out}/{name}-plant.json"))
    except (OSError, ValueError): return None
seal = json.load(open(f"{out}/sealbench.json")) if os.path.getsize(f"{out}/sealbench.json") else None
runs = {n: stats(n) for n in ("plain", "keyed", "flood-foreign", "flood-command", "flood-state")}
plain = runs["plain"]
ratio = lambda a, b: round(a / b, 2) if a is not None and b else None
print()
if seal:
    print(f"seal, per RIG_STATE of {seal['state_bytes']} bytes: encode+decode {seal['encode_decode_ns']:.0f} ns, "
          f"seal+open {seal['seal_open_unkeyed_ns']:.0f} ns without a key, {seal['seal_open_keyed_ns']:.0f} ns with one "
          f"(x{seal['keyed_over_codec']} the codec)")
print("rig, 6 s        ticks slept   tick lateness p99 / max us     state->command p50 / p99 us     vs plain: p99 lateness, p99 latency")
rows = {}
for name, s in runs.items():
    if not s: print(f"  {name:<15} (no stats: see {out}/{name}-plant.log)"); continue
    l, c = s["lateness"], s["command_latency"]
    rows[name] = {"missed": s["missed"], "ticks": s["states"], "lateness": l, "command_latency": c,
                  "lateness_p99_over_plain": ratio(l["p99"], plain and plain["lateness"]["p99"]),
                  "command_p99_over_plain": ratio(c["p99"], plain and plain["command_latency"]["p99"])}
    r = rows[name]
    print(f"  {name:<15} {s['missed']:>5} of {s['states']:<6} {l['p99']:>8} / {l['max']:<8}          {c['p50']:>6} / {c['p99']:<8}"
          f"               x{r['lateness_p99_over_plain']}, x{r['command_p99_over_plain']}")
path = f"{out}/bench.json"
bench = json.load(open(path))
bench["seal"] = seal
bench["flood"] = rows
with open(path, "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
PY

# --- (g) the cost of recording: each process's own record (--record, lib/core/record.h) ----------
# The rig (probe-r1, 6 s, --rt when allowed) with every process recording what it publishes and
# without, in alternating pairs (off, on, off, on): the plant's tick lateness and the controller's
# lateness, on / off as a ratio of the same run (goal: within 5 %).
say "(g) the cost of recording: probe-r1 6 s, records off / on, two pairs..."
REC_URL="udpm://239.255.76.67:$((PORT + 3))?ttl=0"
rec_run() {   # rec_run NAME on|off
    local name=$1 args=(--config config/probe-r1.yaml --lcm-url "$REC_URL" --set controller.start_enabled=true)
    local rc=() rp=()
    [ "$rt" = 1 ] && args+=(--rt)
    [ "$2" = on ] && rc=(--record "$OUT/$name-controller.lcm") rp=(--record "$OUT/$name-plant.lcm")
    "$BIN/rig-controller" "${args[@]}" --stats "$OUT/$name-controller.json" "${rc[@]}" > "$OUT/$name-controller.log" 2>&1 &
    local ctl=$!
    sleep 0.5
    "$BIN/rig-plant" "${args[@]}" --set plant.duration_s=6 --stats "$OUT/$name-plant.json" "${rp[@]}" \
        > "$OUT/$name-plant.log" 2>&1
    kill -TERM "$ctl" 2>/dev/null; wait "$ctl" 2>/dev/null
    rm -f "$OUT/$name-controller.lcm" "$OUT/$name-plant.lcm"
}
rec_run rec-off-1 off; rec_run rec-on-1 on; rec_run rec-off-2 off; rec_run rec-on-2 on
python3 - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
def load(name, p):
    try: return json.load(open(f"{out}/{name}-{p}.json"))
    except (OSError, ValueError): return None
rows = {}
print()
print("recording, 6 s x 2    plant lateness p50 / p99 / max us   controller lateness p50 / p99 / max us   ticks slept")
for state in ("off", "on"):
    for i in (1, 2):
        name = f"rec-{state}-{i}"
        p, c = load(name, "plant"), load(name, "controller")
        if not p or not c: print(f"  {name:<12} (no stats: see {out}/{name}-*.log)"); continue
        rows[name] = {"plant": p["lateness"], "controller": c["lateness"], "missed": p["missed"],
                      "high_water": p.get("record", {}).get("high_water")}
        pl, cl = p["lateness"], c["lateness"]
        print(f"  {name:<12} {pl['p50']:>10} / {pl['p99']:>5} / {pl['max']:<8}      {cl['p50']:>12} / {cl['p99']:>5} / {cl['max']:<8}"
              f"        {p['missed']}")
def mean(state, proc, key):
    v = [rows[n][proc][key] for n in rows if n.startswith(f"rec-{state}")]
    return sum(v) / len(v) if v else None
ratios = {}
for proc in ("plant", "controller"):
    for key in ("p50", "p99"):
        on, off = mean("on", proc, key), mean("off", proc, key)
        ratios[f"{proc}_{key}_on_over_off"] = round(on / off, 3) if on is not None and off else None
print("  on / off (mean of the pairs): " + ", ".join(f"{k} x{v}" for k, v in ratios.items()))
path = f"{out}/bench.json"
bench = json.load(open(path))
bench["recording"] = {"runs": rows, "ratios": ratios}
with open(path, "w") as f:
    json.dump(bench, f, indent=2)
    f.write("\n")
PY

# --- (i) scale: joints and modes (scripts/bench-scale.sh; its figures under "scale") ------------
BENCH_PORT="$PORT" HILRIG_BIN="$BIN" bash scripts/bench-scale.sh

# --- (j) the CAN backend's cycle, lockstep in the qemu guest (scripts/bench-can.sh; its figures
# under "can_cycle") -----------------------------------------------------------------------------
BENCH_PORT="$PORT" HILRIG_BIN="$BIN" bash scripts/bench-can.sh

# --- (k) across hosts: two network namespaces (above; its figures under "cross_host") ------------
cross_host

# --- (l) the CAN cycle in real time on udpmc (scripts/bench-can-rt.sh; under "can_realtime") ----
BENCH_PORT="$PORT" bash scripts/bench-can-rt.sh
