#!/usr/bin/env bash
# bench-can-rt.sh - make bench section (l): the CAN cycle in real time, natively, on the bus that
# needs no kernel CAN (udpmc://, python-can's udp_multicast format: docs/can.md). A benchmark,
# never a pass/fail test: it prints numbers and exits 0 unless it could not run.
#   tests/integration/vcan.sh --bus udpmc://...: rig-plant --backend can --rt (the SYNC master),
#      rig-candrive --rt, rig-controller --rt and rig-teleop for BENCH_CAN_RT_S (60) s of the demo's
#      step and scan, then the four faults (heartbeat loss, EMCY, drive Fault, bus-off) injected
#      BENCH_CAN_RT_ROUNDS (20) times each in real time, with vcan.sh's lockstep runs before;
#      beside the real-time run, in its window, cyclictest at 1 kHz, SCHED_FIFO 80, mlockall: the
#      host's floor at the same time (a shared VM's noise comes and goes within minutes).
# Figures: missed SYNCs (the drive's counter of gaps, the capture's gaps over 1.5 periods); the
# SYNC period's jitter |gap - period| from the kernel's send stamps, p99 over cyclictest's p99 in
# this run; the cycle's steps SYNC -> TPDOs -> state -> command -> RPDOs (the plant's --stats);
# per fault kind the SYNCs and ms from the fault's frame to the disabling RPDO, over the rounds.
# Usage: scripts/bench-can-rt.sh (bench.sh runs it), from the repo root after make; as root for
# SCHED_FIFO. Environment: BENCH_PORT (the bus takes BENCH_PORT + 7), the two above.
# Output: a table on stdout; build/bench/can_rt.json, and "can_realtime" in build/bench/bench.json.
set -u
cd "$(dirname "$0")/.." || exit 1
OUT=build/bench
PORT=${BENCH_PORT:-7790}
RT_S=${BENCH_CAN_RT_S:-60} ROUNDS=${BENCH_CAN_RT_ROUNDS:-20}
say() { echo "bench: $*"; }
mkdir -p "$OUT" || exit 1
rm -f "$OUT/can_rt.json"

ct_note=""
command -v cyclictest > /dev/null || ct_note="cyclictest not found (package rt-tests)"
bus="udpmc://239.74.163.2:$((PORT + 7))?ttl=0"
say "(l) the CAN cycle in real time on $bus: $RT_S s, then each fault $ROUNDS times (with vcan.sh's lockstep runs)..."
VCAN_RT_BASELINE=1 VCAN_RT_S=$RT_S VCAN_FAULT_ROUNDS=$ROUNDS bash tests/integration/vcan.sh --bus "$bus" > "$OUT/can_rt.tap" 2>&1
say "(l) vcan.sh: $(grep -c '^ok' "$OUT/can_rt.tap") ok, $(grep -c '^not ok' "$OUT/can_rt.tap") not ok ($OUT/can_rt.tap)"

CT_NOTE=$ct_note python3 - "$OUT" build/tests/work/can_udpmc/figures.json << 'PY'
import json, os, sys
sys.path.insert(0, "scripts")   # bench_json.py
import bench_json
out, fig_path = sys.argv[1], sys.argv[2]
try: fig = json.load(open(fig_path))
except (OSError, ValueError): fig = {}
ct = bench_json.cyclictest(os.path.dirname(fig_path) + "/realtime/cyclictest.hist") or {}
ct99 = ct.get("p99")
# cyclictest's own "missed SYNCs": wake-ups more than half a period late (a SYNC gap over 1.5 periods)
ct_late, ct_samples = ct.get("late_over_500_us"), ct.get("count")
rt, faults = fig.get("real_time") or {}, (fig.get("faults_real_time") or {})
jit = rt.get("sync_jitter_us") or {}
ratio = jit["p99"] / ct99 if jit.get("p99") is not None and ct99 else None
print()
print(f"CAN cycle in real time (udpmc, SCHED_FIFO), probe-r1 at 1 kHz, {rt.get('seconds', 0):.1f} s:")
print(f"  missed SYNCs: the drive counted {rt.get('missed_syncs_drive')}, capture gaps over 1.5 periods "
      f"{rt.get('sync_gaps_over_1_5_periods')}; {rt.get('held_cycles')} of {rt.get('syncs')} cycles held (answer late)")
print(f"  cyclictest beside it: {ct_samples} wake-ups, {ct_late} of them over 500 us late (the host's own misses)")
print(f"  SYNC period jitter p50/p99/max {jit.get('p50')}/{jit.get('p99')}/{jit.get('max')} us; cyclictest p99 "
      f"{ct99} us ({os.environ['CT_NOTE'] or 'beside the run'}); ratio p99/p99 {ratio:.2f}" if ratio is not None else
      f"  SYNC period jitter {jit}; cyclictest p99 {ct99} ({os.environ['CT_NOTE']})")
print(f"  {'step':<34} {'p50':>7} {'p99':>7} {'max':>7}  (us)")
for k, label in (("sync_to_tpdos", "SYNC out -> last TPDO in"), ("tpdos_to_publish", "last TPDO in -> state published"),
                 ("publish_to_command", "state published -> command in"), ("command_to_rpdos", "command in -> RPDOs out"),
                 ("sync_to_rpdos", "SYNC out -> RPDOs out (the whole)")):
    h = (rt.get("steps_us") or {}).get(k) or {}
    print(f"  {label:<34} {h.get('p50', '-'):>7} {h.get('p99', '-'):>7} {h.get('max', '-'):>7}")
print(f"  {'fault':<12} {'rounds':>6} {'answered':>8} {'SYNCs max':>9} {'ms p50':>7} {'ms max':>7}")
for kind, syncs in (faults.get("syncs_to_answer") or {}).items():
    ms = sorted(faults["ms_to_answer"].get(kind) or [])
    got = [s for s in syncs if s is not None]
    print(f"  {kind:<12} {len(syncs):>6} {len(got):>8} {max(got, default='-'):>9} "
          f"{ms[len(ms) // 2] if ms else float('nan'):>7.1f} {ms[-1] if ms else float('nan'):>7.1f}")
result = {"unit": "us", "rig": "probe-r1", "bus": "udpmc", "cyclictest_p99_us": ct99, "cyclictest_late_over_500_us": ct_late,
          "cyclictest_samples": ct_samples, "sync_jitter_p99_over_cyclictest_p99": ratio,
          "real_time": rt, "faults_real_time": faults, "cyclictest_note": os.environ["CT_NOTE"] or None,
          "meaning": "rig-plant --backend can --rt on udpmc with rig-candrive --rt: SYNC gaps from the capture's kernel "
                     "send stamps; faults: SYNCs and ms from the fault's frame to the first disabling zero RPDO"}
bench_json.save(out, "can_rt", "can_realtime", result)
PY
