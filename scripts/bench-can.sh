#!/usr/bin/env bash
# bench-can.sh - make bench section (j): the CAN backend's cycle step by step, in lockstep.
# A benchmark, never a pass/fail test: it prints numbers and exits 0 unless it could not run.
# probe-r1 (CSV, the drive's speed loop) on vcan0 for BENCH_CAN_S of rig time: rig-plant
# --backend can --lockstep, rig-candrive, rig-controller and rig-teleop in lockstep; each cycle
#   SYNC k out -> the last TPDO of SYNC k in -> state k published -> the command answering it in
#   -> the RPDOs out (the plant's --stats, its monotonic clock: docs/timing.md), and the whole;
#   within the first step the drive's own SYNC in -> TPDOs out and its integration of the cycle
#   (rig-candrive's --stats); the lockstep cycle state k -> state k+1.
# Where: in the qemu guest of scripts/vcan-run.sh (VCAN_RUN_MODE=qemu, TCG-emulated: a 5 ms tick
# and the wall-clock limits of tests/integration/vcan.sh; absolute times are not a lab's, the
# ratios between the steps are what it shows), and natively at the rig's 1 ms where
# `ip link add dev vcantest type vcan` works (elsewhere one line says it is skipped).
# The guest writes its --stats files into build/ (shared read-write with it).
#
# Usage: scripts/bench-can.sh (bench.sh runs it, section (j)), from the repo root after make
# Environment: HILRIG_BIN, BENCH_PORT (the native run uses BENCH_PORT + 5), BENCH_CAN_S=4
# Output: a table on stdout; build/bench/can.json, and the same under "can_cycle" in
# build/bench/bench.json when that exists (bench.sh's own sections write it first).
set -u

cd "$(dirname "$0")/.." || exit 1
here=$(pwd -P)
OUT=build/bench
BIN=${HILRIG_BIN:-build/bin}
case $BIN in /*) ;; *) BIN=$here/$BIN ;; esac
PORT=${BENCH_PORT:-7790}
RUN_S=${BENCH_CAN_S:-4}
say() { echo "bench: $*"; }

# ---- inside: vcan0 exists (vcan-run's native way or its guest) --------------------------------
# inner DIR: one lockstep run, its logs and --stats files in DIR.
inner() {
    local d=$1 period=1000 hb_timeout=300 walls=()
    # as tests/integration/vcan.sh: the guest stalls for a second at times, so its wall-clock
    # limits allow ten, and its tick is 5 ms (a cycle costs ~9 ms of guest time)
    [ -n "${VCANRUN_GUEST:-}" ] && period=5000 hb_timeout=3000 \
        walls=(--set can.sdo_timeout_ms=10000 --set can.transition_timeout_ms=10000 --set can.boot_timeout_ms=10000
               --set controller.lockstep_wait_us=10000000)
    local cfg=$here/config/probe-r1.yaml url="udpm://239.255.76.67:$((PORT + 5))?ttl=0"
    local sets=(--set "rig.period_us=$period" --set "can.heartbeat_timeout_ms=$hb_timeout" "${walls[@]}"
                --set controller.speed_loop=drive --set plant.drive.speed.kp=0.551 --set plant.drive.speed.ki=4.0
                --set plant.drive.speed.limit=24 --set controller.start_enabled=true)
    mkdir -p "$d" && rm -f "$d"/*.json "$d"/*.log
    echo "$period" > "$d/period_us"
    "$BIN/rig-candrive" --config "$cfg" "${sets[@]}" --iface vcan0 --stats "$d/drive.json" 2> "$d/drive.log" &
    local drv=$!
    "$BIN/rig-controller" --config "$cfg" "${sets[@]}" --lockstep --lcm-url "$url" 2> "$d/controller.log" &
    local ctl=$!
    "$BIN/rig-teleop" --config "$cfg" "${sets[@]}" --lockstep --lcm-url "$url" 2> "$d/teleop.log" &
    local tel=$!
    for _ in $(seq 400); do
        [ "$(grep -l "ready on" "$d/controller.log" "$d/teleop.log" "$d/drive.log" 2>/dev/null | wc -l)" = 3 ] && break
        sleep 0.05
    done
    local t0 rc; t0=$(date +%s%N)
    "$BIN/rig-plant" --config "$cfg" "${sets[@]}" --lockstep --backend can --iface vcan0 --lcm-url "$url" \
        --set "plant.duration_s=$RUN_S" --stats "$d/plant.json" 2> "$d/plant.log"
    rc=$?
    echo "$(( ($(date +%s%N) - t0) / 1000000 ))" > "$d/wall_ms"
    kill -TERM $tel $ctl $drv 2>/dev/null; wait $tel $ctl $drv 2>/dev/null
    return $rc
}
if [ "${1:-}" = --inner ]; then inner "$2"; exit $?; fi

# ---- outside ----------------------------------------------------------------------------------
mkdir -p "$OUT" || exit 1
for b in rig-plant rig-candrive rig-controller rig-teleop; do
    [ -x "$BIN/$b" ] || { say "(j) the CAN cycle not measured: $BIN/$b is missing (run make all)"; exit 1; }
done
rm -f "$OUT/can.json"
self=$here/scripts/bench-can.sh
# run WAY: the lockstep run the vcan-run way WAY (qemu | native) says, in build/bench/can-WAY
# (its --stats files, logs, vcan-run's console).
run() {
    local way=$1 d=$here/$OUT/can-$1 rc
    mkdir -p "$d"
    VCAN_RUN_MODE=$way bash scripts/vcan-run.sh --timeout $((RUN_S * 15 + 60)) "$self" --inner "$d" \
        > "$d/vcan-run.out" 2> "$d/vcan-run.err"
    rc=$?
    grep -h "^vcan-run: qemu\|^vcan-run: native\|^vcan-run: skip" "$d/vcan-run.err" | sed 's/^/  /'
    [ $rc = 0 ] || say "(j) $way: vcan-run exit $rc (see $d/vcan-run.err, $d/plant.log)"
    return $rc
}
say "(j) the CAN backend's cycle: probe-r1 in lockstep, $RUN_S s of rig time, in the qemu guest..."
run qemu
native_skip=""
if err=$(ip link add dev vcantest type vcan 2>&1); then
    ip link del dev vcantest 2>/dev/null
    say "(j) natively, vcan here: the same at 1 ms..."
    run native || native_skip="the native run failed (see $OUT/can-native)"
else
    native_skip="no native vcan (ip link add dev vcantest type vcan: ${err//$'\n'/ })"
    say "(j) natively: skipped, $native_skip"
fi

NATIVE_SKIP=$native_skip RUN_S=$RUN_S python3 - "$OUT" <<'PY'
import json, os, sys
sys.path.insert(0, "scripts")   # bench_json.py (the cwd is the repo root)
import bench_json
out = sys.argv[1]
def load(path):
    try: return json.load(open(path))
    except (OSError, ValueError): return None
# (key, where, label): the plant's steps (its monotonic clock), the drive's within the first
STEPS = [("sync_to_tpdos", "plant", "SYNC out -> last TPDO in"),
         ("sync_to_tpdos", "drive", "  drive: SYNC in -> TPDOs out"),
         ("integrate", "drive", "    of which its integration"),
         ("tpdos_to_publish", "plant", "last TPDO in -> state published"),
         ("publish_to_command", "plant", "state published -> its command in"),
         ("command_to_rpdos", "plant", "command in -> RPDOs out"),
         ("sync_to_rpdos", "plant", "SYNC out -> RPDOs out (the whole)"),
         ("lockstep_tick", "plant", "state k -> state k+1 (the cycle)")]
runs = {}
for way in ("qemu", "native"):
    d = f"{out}/can-{way}"
    plant, drive = load(f"{d}/plant.json"), load(f"{d}/drive.json")
    if not plant or "sync_to_rpdos" not in plant: continue
    src = {"plant": plant, "drive": drive or {}}
    steps = {}
    for key, where, label in STEPS:
        h = src[where].get(key)
        if h: steps[f"{where}.{key}"] = dict(h, label=label.strip())
    period = plant.get("period_us")
    wall_ms = int(open(f"{d}/wall_ms").read()) if os.path.exists(f"{d}/wall_ms") else None
    runs[way] = {"period_us": period, "states": plant.get("states"), "syncs": plant.get("syncs"),
                 "held_cycles": plant.get("held_cycles"), "wall_ms": wall_ms, "steps": steps}
    title = {"qemu": "in the qemu guest (TCG-emulated)", "native": "natively"}[way]
    print()
    print(f"CAN cycle, lockstep {title}: {plant.get('states')} states at a {period} us tick, "
          f"{plant.get('held_cycles')} cycles without their answer, "
          f"rig-plant ran {wall_ms} ms of wall time with its CAN start-up")
    print(f"  {'step':<38} {'p50':>7} {'p99':>7} {'max':>7}  count  (us)")
    for key, where, label in STEPS:
        h = src[where].get(key)
        if not h: print(f"  {label:<38} {'-':>7} {'-':>7} {'-':>7}  (no {where} stats)"); continue
        print(f"  {label:<38} {h['p50']:>7} {h['p99']:>7} {h['max']:>7}  {h['count']}")
if not runs:
    print("bench: (j) no CAN stats (see build/bench/can-qemu/vcan-run.err)")
can = {"unit": "us", "rig": "probe-r1", "rig_s": int(os.environ["RUN_S"]), "runs": runs,
       "native_skipped": os.environ["NATIVE_SKIP"] or None,
       "meaning": "plant.*: rig-plant --backend can --lockstep, its monotonic clock: SYNC k written -> the last "
                  "TPDO of SYNC k read -> state k handed to LCM -> the command answering it read -> the RPDOs "
                  "written, and the whole; drive.*: rig-candrive, woken with the SYNC -> its TPDOs written, of "
                  "which the model's integration; plant.lockstep_tick: state k -> state k+1. qemu: TCG, a 5 ms "
                  "tick; absolute times are the emulator's, the ratios between steps are what it shows"}
bench_json.save(out, "can", "can_cycle", can)
PY
