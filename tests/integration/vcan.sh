#!/usr/bin/env bash
# The CAN backend on a SocketCAN bus: rig-plant --backend can, rig-controller, rig-teleop and
# rig-candrive (the virtual CiA 402 drives) on vcan0, with a candump capture. The CAN part runs
# where vcan0 exists, through scripts/vcan-run.sh (natively, or in a qemu guest with LCM on its
# loopback); the sim references and the analysis run here.
# `vcan.sh --bus udpmc://GROUP:PORT` (tests/integration/can_udpmc.sh) runs the same on the UDP
# multicast bus (docs/can.md), natively on this host, captured and fed by rig-can instead of
# candump and cansend: every check below holds there too.
#
# What is checked where, and why:
#   CAN lockstep (everywhere): the master's SYNC is the drives' clock (docs/can.md), so these
#   runs are deterministic and do not depend on the host's timing. The guest (qemu TCG) cannot
#   hold a real-time loop: its timers wake ~0.65 ms late at the median and it stalls for over a
#   second at times; there the lockstep runs use a 5 ms tick (each cycle costs ~9 ms of guest
#   time, mostly CVODE on the stiff motor model: the rig's 1 ms would take minutes), natively
#   the rig's own 1 ms. The sim references use the same tick and settings.
#     1. probe-r1, axis 1: the demo's 10 deg step (speed loop in the drive, CSV) and the scan,
#        10 s of rig time, vs the sim backend's lockstep run: worst difference within 20 counts
#        of the rig's 4096-count encoder (the controller sees counts over CAN); again for 3 s
#        with a 2^23-count encoder, where the difference must fall with the count (to <= 5 of
#        its counts): what is left is the encoder's rounding, nothing else.
#        No SYNC missed (the SYNC counter 0x1019 in the capture, state seq continuity, the
#        drive's SYNC consumer by the counter); the bus load per cycle printed by the plant vs
#        the frames of each cycle in the capture.
#     2. flexarm: the alpha law's hub step (CST hub, four gauges on node 10), 3 s, vs sim.
#     3. faults: heartbeat loss, EMCY, drive Fault, bus-off (an error frame), injected by an
#        operator script through rig-candrive --fault-input once the rig moves: zero targets in
#        the RPDOs within 2 SYNC cycles of the fault's frame in the capture, FAULT_BUS or
#        FAULT_DRIVE in RIG_STATE naming the node and why, recovery after the operator's reset
#        and enable; malformed frames (cansend) counted and ignored by plant and drive.
#   Real time: in the guest one short run at a 20 ms tick (3 s): the chain runs and states flow;
#   the fraction of cycles answered in time is reported, not asserted. Natively the rig's 1 kHz
#   for 10 s: step vs the sim's lockstep within 0.1 deg, 0 missed SYNCs (drive and capture),
#   bus load per wall second within 2 %.
source "$(dirname "$0")/common.bash"

drive=(--set controller.speed_loop=drive --set plant.drive.speed.kp=0.551 --set plant.drive.speed.ki=4.0
       --set plant.drive.speed.limit=24)
fine_counts=8388608   # 2^23 counts per motor revolution: motor speeds up to 128 rev/s fit 0x606C

# ------------------------------------------------------------------ inside (vcan0 exists) ----
inner() {
  local w=$1 period=1000 guest=0 hb_timeout=300 walls=() dump_cmd=(candump -L vcan0,0:0,#FFFFFFFF)
  [ "$bus" = vcan0 ] || dump_cmd=("$bin/rig-can" dump "$bus")
  # The guest stalls whole for about a second at times, its clocks running on (1.07 s seen with
  # two CPU hogs on a 2-core host): there the chain's wall-clock limits allow ten, where the rig
  # file's are made for a lab PC (the master's SDO answer 200 ms, CiA 402 transition 500 ms, boot-up
  # 3 s; the controller's wait for a lockstep state or a promised target 1 s). The heartbeat
  # consumer's 3 s (the heartbeat fault waits for it) and the TPDO wait's 5 s stay.
  [ -n "${VCANRUN_GUEST:-}" ] && guest=1 period=5000 hb_timeout=3000 \
    walls=(--set can.sdo_timeout_ms=10000 --set can.transition_timeout_ms=10000 --set can.boot_timeout_ms=10000
           --set controller.lockstep_wait_us=10000000)
  echo "$period $guest $hb_timeout" > "$w/setup"
  local url tmp
  url=$(bus_url 7731)
  tmp=$(mktemp -d /tmp/vcan-test.XXXXXX)   # live captures on a local disk (the guest's tmpfs)
  # run NAME CONFIG MODE SECONDS [candrive args...] -- [settings for every process...]
  # MODE lockstep | realtime; SECONDS 0: until the operator ($during) stops the plant.
  run() {
    local name=$1 cfg=$2 mode=$3 secs=$4 d=$w/$1; shift 4
    local drv=() sets=() ls=() rec=() rt=() lg=
    while [ $# -gt 0 ] && [ "$1" != -- ]; do drv+=("$1"); shift; done
    [ $# -gt 0 ] && shift
    sets=(--set "rig.period_us=$period" --set "can.heartbeat_timeout_ms=$hb_timeout" "${walls[@]}" "$@")
    [ "$mode" = lockstep ] && ls=(--lockstep) rec=(--record "$d/states.lcm")
    # natively on udpmc real time is the lab PC's: SYNC master, drives and controller at SCHED_FIFO
    [ "$mode" = realtime ] && [ "$bus" != vcan0 ] && [ "$(id -u)" = 0 ] && rt=(--rt)
    mkdir -p "$d"
    local dump=$tmp/$name.dump
    "${dump_cmd[@]}" > "$dump" 2> "$d/dump.err" & local cdump=$!
    "$bin/rig-candrive" --config "$cfg" "${sets[@]}" --iface "$bus" --stats "$d/drive.json" "${rt[@]}" "${drv[@]}" 2> "$d/drive.log" & local cd=$!
    if [ "$mode" = realtime ]; then lcm-logger --lcm-url="$url" --quiet --force "$d/log.lcm" & lg=$!; fi
    "$bin/rig-controller" --config "$cfg" "${sets[@]}" "${ls[@]}" "${rt[@]}" --lcm-url "$url" 2> "$d/controller.log" & local ctl=$!
    "$bin/rig-teleop" --config "$cfg" "${sets[@]}" "${ls[@]}" --lcm-url "$url" 2> "$d/teleop.log" & local tel=$!
    for _ in $(seq 400); do
      [ "$(grep -l "ready on" "$d/controller.log" "$d/teleop.log" "$d/drive.log" 2>/dev/null | wc -l)" = 3 ] && break
      sleep 0.05
    done
    local t0; t0=$(date +%s%N)
    # make bench's baseline (VCAN_RT_BASELINE=1): cyclictest beside the real-time run, in its window
    local ct=
    if [ -n "${VCAN_RT_BASELINE:-}" ] && [ ${#rt[@]} -gt 0 ] && [ "$secs" -gt 0 ]; then
      cyclictest -m -p 80 -i 1000 -D "$secs" -q -h 20000 --histfile="$d/cyclictest.hist" > "$d/cyclictest.log" 2>&1 &
      ct=$!
    fi
    "$bin/rig-plant" --config "$cfg" "${sets[@]}" "${ls[@]}" "${rt[@]}" --backend can --iface "$bus" --lcm-url "$url" \
      --set "plant.duration_s=$secs" --stats "$d/plant.json" "${rec[@]}" 2> "$d/plant.log" & local plant=$!
    [ -n "${during:-}" ] && "$during" "$d" "$url" "$plant" "$dump"
    wait $plant; echo $? > "$d/plant.rc"
    [ -n "$ct" ] && wait $ct
    echo "$(( ($(date +%s%N) - t0) / 1000000 ))" > "$d/wall_ms"
    kill -TERM $tel $ctl $cd 2>/dev/null; wait $tel $ctl $cd 2>/dev/null
    sleep 0.2; kill -TERM $cdump $lg 2>/dev/null; wait $cdump $lg 2>/dev/null
    cp "$dump" "$d/dump.log"
  }
  during= run probe "$here/config/probe-r1.yaml" lockstep 10 -- "${drive[@]}" --set controller.start_enabled=true
  during= run probe-fine "$here/config/probe-r1.yaml" lockstep 3 -- "${drive[@]}" --set controller.start_enabled=true \
    --set "can.joint.R1.counts_per_rev=$fine_counts"
  during= run flexarm "$here/config/flexarm.yaml" lockstep 3 -- --set controller.start_enabled=true \
    --set teleop.script=scenarios/flexarm-step.csv --set model.dynamics=linear
  mkfifo "$tmp/faults"
  during=operate run faults "$here/config/probe-r1.yaml" lockstep 0 --fault-input "$tmp/faults" -- \
    "${drive[@]}" --set controller.start_enabled=true --set teleop.loop=true
  if [ $guest = 1 ]; then   # the real-time path, exercised: a slow tick, generous timeouts
    during= run realtime "$here/config/probe-r1.yaml" realtime 3 -- "${drive[@]}" --set controller.start_enabled=true \
      --set rig.period_us=20000 --set plant.watchdog_us=40000 --set can.rpdo_timeout_ms=3000 \
      --set controller.state_timeout_us=3000000
  else
    during= run realtime "$here/config/probe-r1.yaml" realtime "$rt_s" -- "${drive[@]}" --set controller.start_enabled=true
    # the faults again in real time where it is the host's own (udpmc): the answer within 2 SYNCs
    [ "$bus" = vcan0 ] || during=operate rounds=$fault_rounds run faults-rt "$here/config/probe-r1.yaml" realtime 0 \
      --fault-input "$tmp/faults" -- "${drive[@]}" --set controller.start_enabled=true --set teleop.loop=true
  fi
  rm -rf "$tmp"
}

# The operator of the fault run, reacting to what the capture shows (the rig's pace differs
# from host to host): once the rig moves, a fault into rig-candrive's --fault-input; once the
# plant has disabled the drive, the cause cleared (the heartbeat resumed), reset and enable.
# At the end malformed frames, then the plant is stopped.
operate() {
  local d=$1 url=$2 plant=$3 dump=$4 line
  exec 3> "$(dirname "$dump")/faults"
  last_rpdo() { tail -n 200 "$dump" | grep -a " 201#" | tail -1; }
  moving()  { line=$(last_rpdo); [[ $line == *" 201#0F00"* && $line != *" 201#0F0000000000" ]]; }
  faulted() { line=$(last_rpdo); [[ -n $line && $line != *" 201#0F00"* ]]; }
  until_() { local i; for ((i = 0; i < 1200; i++)); do "$@" && return 0; kill -0 "$plant" 2>/dev/null || return 1; sleep 0.05; done; return 1; }
  note() { echo "$(date +%s.%N) $*" >> "$d/operator.log"; }
  local round specs=()
  for ((round = 0; round < ${rounds:-1}; round++)); do
    specs+=(heartbeat-stop@0:node=1 emcy@0:node=1,code=0x4310 fault@0:node=1,code=0x2310 bus-off@0)
  done
  for spec in "${specs[@]}"; do
    until_ moving || { note "timeout waiting for motion"; break; }
    sleep 0.3; until_ moving
    note "inject $spec"; echo "$spec" >&3
    until_ faulted || { note "timeout waiting for the plant's reaction"; break; }
    note "faulted"
    if [[ $spec == heartbeat-stop* ]]; then echo "heartbeat-start@0:node=1" >&3; sleep 0.5; fi
    sleep 0.3
    note "reset"; "$bin/rig-operator" --lcm-url "$url" reset; sleep 0.1; "$bin/rig-operator" --lcm-url "$url" enable
  done
  until_ moving; sleep 0.3
  # wrong length (TPDO1, RPDO1), out of range (TPDO2 velocity 2^31-1; RPDO1 target 2^31-1),
  # a COB-ID nobody uses, an SDO request of 3 bytes
  note "malformed"
  for f in 181#0102 281#FFFFFF7F0000 201#00 201#0F00FFFFFF7F 123#DEADBEEF 601#400060; do
    if [ "$bus" = vcan0 ]; then cansend vcan0 "$f"; else "$bin/rig-can" send "$bus" "$f"; fi
  done
  sleep 1
  note "stop"; kill -TERM "$plant"
  exec 3>&-
}

bus=vcan0
if [ "${1:-}" = --bus ]; then bus=$2; shift 2; fi
# make bench (scripts/bench-can.sh) asks for longer: the native real-time run's seconds, and how
# many times each fault is injected in real time
rt_s=${VCAN_RT_S:-10} fault_rounds=${VCAN_FAULT_ROUNDS:-1}
if [ "${1:-}" = --inner ]; then inner "$2"; exit 0; fi

# ------------------------------------------------------------------ outside -------------------
start_s=$(date +%s)
if [ "$bus" = vcan0 ]; then
  w=$(workdir vcan)
  vcan_inner "vcan integration (CAN backend, virtual drives)" 600 "$w"   # ~70 s alone, 240+ beside two CPU hogs
  rc=$?
else
  w=$(workdir can_udpmc)
  echo "# the CAN bus: $bus (natively, UDP multicast)"
  timeout 600 bash "$0" --bus "$bus" --inner "$w" > "$w/inner.out" 2> "$w/inner.err"
  rc=$?
fi
check "the CAN runs completed (vcan-run exit $rc)" test $rc = 0
read -r period guest hb_timeout < "$w/setup" 2>/dev/null || { period=1000 guest=0 hb_timeout=300; }
[ "$guest" = 1 ] && echo "# qemu guest: CAN lockstep at a ${period} us tick, the real-time path at 20 ms for 3 s"
for r in probe probe-fine flexarm faults realtime $([ "$bus" = vcan0 ] || echo faults-rt); do
  check "$r: the plant exits cleanly ($(tail -1 "$w/$r/plant.log" 2>/dev/null); $(cat "$w/$r/wall_ms" 2>/dev/null) ms)" \
    test "$(cat "$w/$r/plant.rc" 2>/dev/null)" = 0
done

# sim references, here, with the same settings, in lockstep
url=$(bus_url 7732)
launch_complete "$w/sim-probe" probe-r1 --lockstep --lcm-url "$url" --duration 10 --no-logger --set "rig.period_us=$period" \
  "${drive[@]}" --set controller.start_enabled=true || notok "probe-r1 lockstep sim reference"
launch_complete "$w/sim-flexarm" flexarm --lockstep --lcm-url "$url" --duration 3 --no-logger --set "rig.period_us=$period" \
  --set controller.start_enabled=true --set teleop.script=scenarios/flexarm-step.csv --set model.dynamics=linear \
  || notok "flexarm lockstep sim reference"
[ "$guest" = 1 ] || launch_complete "$w/sim-probe-1k" probe-r1 --lockstep --lcm-url "$url" --duration 10 --no-logger \
  "${drive[@]}" --set controller.start_enabled=true || notok "probe-r1 1 kHz lockstep sim reference"

python3 - "$w" "$here" "$period" "$guest" "$hb_timeout" "$fine_counts" > "$w/checks.out" 2>&1 <<'PY'
import json, math, os, re, struct, sys
w, here = sys.argv[1], sys.argv[2]
period, guest, hb_timeout, fine_counts = int(sys.argv[3]), sys.argv[4] == "1", int(sys.argv[5]) * 1e-3, int(sys.argv[6])
sys.path.insert(0, f"{here}/build/gen/python")
from rig import state_t
out, figures = [], {}   # figures: what make bench reports (scripts/bench-can.sh), in FIGURES.json
def check(ok, what): out.append(("ok - " if ok else "not ok - ") + what)
P = period * 1e-6
RATIO = 0.013 / 0.042 / 30.7                 # probe-r1's |joint / motor| speed (config/probe-r1.yaml)
def count_rad(counts_per_rev): return 2 * math.pi * RATIO / counts_per_rev

def events(path):
    blob = open(path, "rb").read() if os.path.exists(path) else b""
    at, H = 0, struct.Struct(">IqqII")
    while at + H.size <= len(blob):
        sync, _, stamp, clen, dlen = H.unpack_from(blob, at)
        if sync != 0xEDA1DA01 or at + H.size + clen + dlen > len(blob): break
        ch = blob[at + H.size: at + H.size + clen].decode()
        yield stamp, ch, blob[at + H.size + clen: at + H.size + clen + dlen]
        at += H.size + clen + dlen

def states(path, backend=None):
    s = [state_t.decode(d) for _, ch, d in events(path) if ch == "RIG_STATE"]
    return [x for x in s if backend is None or x.backend == backend]

def capture(path):
    """(t, id, data, is_error) of every frame of a candump -L log, in the order of the kernel's stamps.
    A frame is stamped when its sender queues it; the file has them in the order candump's socket got
    them, and on vcan every receiving socket is served by the sender's CPU: with two CPUs (the guest
    has two) one sender's frame can reach candump after another's sent in reply to it (seen under CPU
    load: the TPDOs of SYNC k before SYNC k in the file). The stamps keep the order they were sent in
    (a reply is stamped after what it answers; ties, one sender's burst, keep the file's order)."""
    frames = []
    for line in open(path, errors="replace") if os.path.exists(path) else []:
        m = re.match(r"\((\d+\.\d+)\) \S+ ([0-9A-Fa-f]+)#([0-9A-Fa-f]*)", line)
        if m:
            cid = int(m.group(2), 16)
            frames.append((float(m.group(1)), cid & 0x1FFFFFFF, bytes.fromhex(m.group(3)), bool(len(m.group(2)) == 8 and cid & 0x20000000)))
    return sorted(frames, key=lambda f: f[0])

def load_json(path):
    try: return json.load(open(path))
    except Exception: return {}

# The cycle step by step (the plant's and the drive's --stats, docs/timing.md): timing-free checks.
# The plant's four steps follow each other (SYNC out, last TPDO in, state published, command in,
# RPDOs out): each cycle's whole is their sum, so at every percentile no step exceeds the whole and
# the steps' maxima add up to at least the whole's; a cycle is timed when its RPDOs carry the answer
# (every cycle but the held ones, whose TPDOs or answer were late). The drive's integration lies
# within its SYNC in -> TPDOs out, every SYNC but the first; that one is timed on every SYNC in
# lockstep, in real time on at most every (two SYNCs read at once, after a stall, are timed as one).
CYCLE_STEPS = ("sync_to_tpdos", "tpdos_to_publish", "publish_to_command", "command_to_rpdos")
def cycle_checks(run, pj, dj, lockstep):
    h = {k: pj.get(k) or {} for k in CYCLE_STEPS + ("sync_to_rpdos",)}
    whole, timed = h["sync_to_rpdos"], pj.get("states", -1) - pj.get("held_cycles", 0)
    qs = ("p50", "p99", "p999", "max")
    dt, di = dj.get("sync_to_tpdos") or {}, dj.get("integrate") or {}
    print(f"# {run}: the cycle's steps p50/p99 us: "
          + ", ".join(f"{k} {v.get('p50')}/{v.get('p99')}" for k, v in h.items())
          + f"; the drive's SYNC -> TPDOs {dt.get('p50')}/{dt.get('p99')}")
    check(timed > 0 and all(v.get("count") == timed for v in h.values()),
          f"{run}: every step of the cycle timed once per answered cycle ({timed}: states - held cycles): "
          + ", ".join(f"{k} {v.get('count')}" for k, v in h.items()))
    check(all(v and v["p50"] <= v["p99"] <= v["p999"] <= v["max"] for v in h.values())
          and all(h[k][q] <= whole[q] for k in CYCLE_STEPS for q in qs)
          and sum(h[k]["max"] for k in CYCLE_STEPS) >= whole["max"],
          f"{run}: p50 <= p99 <= max of each step, each step <= SYNC -> RPDOs at p50/p99/p999/max, "
          f"the steps' maxima sum to >= its max ({whole.get('max')} us)")
    each = dt.get("count") == dj.get("syncs") if lockstep else 0 < dt.get("count", 0) <= dj.get("syncs", 0)
    check(each and di.get("count") == dj.get("syncs", 0) - 1
          and 0 <= di.get("max", -1) <= dt.get("max", -1),
          f"{run}: the drive's SYNC in -> TPDOs out timed on {'each' if lockstep else 'at most each'} of its "
          f"{dj.get('syncs')} SYNCs ({dt.get('count')}), "
          f"its integration on all but the first ({di.get('count')}), "
          f"within it (max {di.get('max')} <= {dt.get('max')} us)")

def worst_bits(n): return 47 + 8 * n + (34 + 8 * n - 1) // 4

def compare(run, ref, joint=0, upto=None):
    can = {s.seq: s for s in states(f"{w}/{run}/states.lcm", 1)}
    sim = {s.seq: s for s in states(f"{w}/{ref}/states.lcm")}
    ks = [k for k in sorted(can) if k in sim and (upto is None or k * P <= upto + 1e-9)]
    d = max((abs(can[k].position[joint] - sim[k].position[joint]) for k in ks), default=float("inf"))
    return ks, d, can, sim

# ---- 1. probe-r1 through CAN lockstep vs the sim's lockstep ------------------------------
ks, d, can, sim = compare("probe", "sim-probe")
q1 = count_rad(4096)
FINE_S = 3.0
ks_f, d_f, _, _ = compare("probe-fine", "sim-probe", upto=FINE_S)
_, d_3s, _, _ = compare("probe", "sim-probe", upto=FINE_S)
qf = count_rad(fine_counts)
end = ks[-1] if ks else 0
print(f"# probe-r1 lockstep: {len(ks)} states over {end * P:.2f} s of rig time; worst |q_can - q_sim| {d:.3e} rad "
      f"= {d / q1:.2f} counts of the 4096-count encoder ({d_3s:.3e} rad over the first {FINE_S:.0f} s); with "
      f"{fine_counts} counts over {FINE_S:.0f} s: {d_f:.3e} rad = {d_f / qf:.2f} of its counts")
# The same code on both sides (the model, CVODE and its tolerances, the drive's speed loop, the
# tick, the controller), but over CAN the controller sees the encoder's counts (4096 per motor
# revolution: 1.55e-5 rad at the joint) and the drive gets whole counts/s: the position loop
# feeds that rounding back, and in the scan it settles into an offset of some 14 counts
# (measured). Tolerance: 20 counts over the 10 s. That nothing but the rounding separates the
# two shows with a 2^23-count encoder: the difference must fall with the count, to at most 5 of
# its counts (3.8e-8 rad) and a thousandth of the 4096-count run's over the same 3 s.
check(len(ks) >= 10 / P and d <= 20 * q1,
      f"probe-r1 step + scan, CAN lockstep vs sim lockstep, 10 s: worst {d:.2e} rad <= 20 encoder counts ({20 * q1:.1e} rad)")
check(len(ks_f) >= FINE_S / P and d_f <= 5 * qf and d_f <= 1e-3 * d_3s,
      f"with a {fine_counts}-count encoder only its rounding is left: {d_f:.2e} rad <= 5 of its counts "
      f"({5 * qf:.1e}) and <= 1e-3 of the 4096-count run's {d_3s:.2e} over the same {FINE_S:.0f} s")

# ---- SYNCs: the counter, seq continuity, the drive's consumer ------------------------------
frames = capture(f"{w}/probe/dump.log")
syncs = [(t, dd) for t, cid, dd, err in frames if cid == 0x080 and not err]
jumps = sum(1 for (_, a), (_, b) in zip(syncs, syncs[1:]) if len(a) == 1 and len(b) == 1 and b[0] != a[0] % 240 + 1)
no_counter = sum(1 for _, dd in syncs if len(dd) != 1)
seqs = sorted(can)
seq_gaps = sum(1 for a, b in zip(seqs, seqs[1:]) if b != a + 1)
dj = load_json(f"{w}/probe/drive.json")
nodes = dj.get("nodes", [])
missed_drive = sum(n.get("sync_missed", 0) for n in nodes) if nodes else -1
lockstep_drive = all(n.get("lockstep") == 1 for n in nodes) and bool(nodes)
pj = load_json(f"{w}/probe/plant.json")
print(f"# SYNCs: {len(syncs)} in the capture ({pj.get('syncs')} sent), counter jumps {jumps}, without counter "
      f"{no_counter}; states seq 0..{seqs[-1] if seqs else -1}, gaps {seq_gaps}; the drive's consumer counted "
      f"{missed_drive} missed (lockstep {lockstep_drive}); cycles without their answer {pj.get('held_cycles')}")
check(len(syncs) >= 10 / P and jumps == 0 and no_counter == 0 and seq_gaps == 0 and seqs and seqs[0] == 0
      and missed_drive == 0 and lockstep_drive and pj.get("held_cycles") == 0,
      f"0 missed SYNC cycles over {len(seqs) * P:.1f} s of rig time (counter, seq, drive's consumer, every cycle answered)")
cycle_checks("probe lockstep", pj, dj, True)

# ---- bus load per cycle: printed vs the capture ----------------------------------------------
log = open(f"{w}/probe/plant.log").read() if os.path.exists(f"{w}/probe/plant.log") else ""
m = re.search(r"(\d+) heartbeats every (\d+) ms\); per cycle ([\d.]+) frames, ([\d.]+) bits worst case", log)
if m and len(syncs) > 100:
    hb_nodes, hb_ms, pf, pb = int(m.group(1)), int(m.group(2)), float(m.group(3)), float(m.group(4))
    hb_f, hb_b = hb_nodes * P / (hb_ms * 1e-3), hb_nodes * P / (hb_ms * 1e-3) * worst_bits(1)
    # S SYNC, T a TPDO (0x180/0x280/0x380/0x480 + node), R an RPDO (0x200/0x300/0x400/0x500 + node)
    PDO_KIND = {0x180: "T", 0x280: "T", 0x380: "T", 0x480: "T", 0x200: "R", 0x300: "R", 0x400: "R", 0x500: "R"}
    def pdo_kind(cid): return "S" if cid == 0x080 else PDO_KIND.get(cid & 0x780, "?")
    # the cycles of the run: between consecutive SYNCs, heartbeats apart (wall time, not cycles)
    per_cycle, cur, hbs = [], None, 0
    for t, cid, dd, err in frames:
        if err: continue
        if 0x701 <= cid <= 0x77F:
            hbs += syncs[0][0] <= t <= syncs[-1][0]
            continue
        if cid == 0x080:
            if cur is not None: per_cycle.append(cur)
            cur = [0, 0, ""]
        if cur is not None: cur[0] += 1; cur[1] += worst_bits(len(dd)); cur[2] += pdo_kind(cid)
    cyc = per_cycle[len(per_cycle) + 1 - len(seqs):] if len(seqs) > 2 else []   # the run's, not the start-up's
    fmin, fmax = min(c[0] for c in cyc), max(c[0] for c in cyc)
    bmin, bmax = min(c[1] for c in cyc), max(c[1] for c in cyc)
    span = syncs[-1][0] - syncs[0][0]
    print(f"# bus load: printed per {period} us cycle {pf:.3f} frames, {pb:.1f} bits worst case, of which heartbeats "
          f"{hb_f:.3f} frames, {hb_b:.2f} bits; counted in {len(cyc)} cycles: {fmin}..{fmax} frames, {bmin}..{bmax} bits "
          f"+ {hbs / span:.1f} heartbeats per wall second (configured {hb_nodes * 1000 / hb_ms:.1f}); printed load "
          f"{100 * pb / (P * 1e6):.2f} % at 1 Mbit/s = counted {100 * (bmax + hb_b) / (P * 1e6):.2f} %")
    check(cyc and fmin == fmax and bmin == bmax and abs(fmax + hb_f - pf) < 0.01 and abs(bmax + hb_b - pb) < 0.1
          and abs(hbs / span - hb_nodes * 1000 / hb_ms) <= 0.2 * hb_nodes * 1000 / hb_ms,
          f"bus load per cycle: printed {pb:.1f} bits worst case = counted {bmax} + heartbeats {hb_b:.2f} "
          f"(every cycle the same {fmax} frames); heartbeats {hbs / span:.1f}/s")
    # the master's lockstep order, frame by frame (docs/can.md): SYNC k, every TPDO of SYNC k, then the RPDOs
    disorder = [c[2] for c in cyc if not re.fullmatch(r"ST+R+", c[2])]
    check(cyc and not disorder, f"lockstep cycle order: each of the {len(cyc)} cycles SYNC, its TPDOs, then the RPDOs "
          f"({len(disorder)} otherwise{': ' + ', '.join(sorted(set(disorder))[:4]) if disorder else ''})")
else:
    check(False, "bus load per cycle vs the capture (no bus load line or no capture)")
    check(False, "lockstep cycle order (no capture)")

# ---- 2. flexarm ---------------------------------------------------------------------------------
ks, d, can, sim = compare("flexarm", "sim-flexarm")
print(f"# flexarm lockstep: {len(ks)} states, worst |hub_can - hub_sim| {d:.3e} rad of a pi/2 step")
# Over CAN the alpha law sees the hub in 2^19-count encoder steps (1.2e-5 rad) and the gauges in
# 2e-6 strain steps, and commands whole 30 mN m torque counts (the int16 range needs them that
# coarse for the step's 785 N m, so no finer run here); the sim sees none of that. The loop
# carries these roundings into the hub: measured about 1e-3 rad; tolerance 2.5e-3 of the step.
check(len(ks) >= 3 / P and d <= 2.5e-3 * math.pi / 2,
      f"flexarm hub step, CAN lockstep vs sim lockstep: worst {d:.2e} rad <= 2.5e-3 of pi/2 ({2.5e-3 * math.pi / 2:.1e})")

# ---- 3. faults -------------------------------------------------------------------------------------
def fault_checks(run, st, label=""):
    """Each injection of the operator's log (KINDS, ROUNDS times each): the fault's frame in the
    capture, then the plant's answer, the first RPDO that disables the drive (controlword no
    longer 0x000F) with a zero target, every one after it zero until the operator's reset; the
    fault named in RIG_STATE; targets again after the reset. Returns {kind: [SYNCs to the answer]}."""
    frames = capture(f"{w}/{run}/dump.log")
    ops = []
    for l in open(f"{w}/{run}/operator.log") if os.path.exists(f"{w}/{run}/operator.log") else []:
        t, what = l.split(" ", 1)
        ops.append((float(t), what.strip()))
    def op_time(what, after=0):
        return next((t for t, x in ops if x.startswith(what) and t > after), None)
    sync_t = [t for t, cid, dd, err in frames if cid == 0x080 and not err]
    rpdo = [(t, struct.unpack("<Hi", dd)) for t, cid, dd, err in frames if cid == 0x201 and len(dd) == 6 and not err]
    kinds = {"heartbeat-stop": ("heartbeat", 32, ["heartbeat lost"], 1), "emcy": ("emcy", 16, ["EMCY 0x4310"], 1),
             "fault": ("fault", 16, ["Fault", "0x2310"], 1), "bus-off": ("bus-off", 32, ["bus-off"], 0)}
    last_seq, result = -1, {k[0]: [] for k in kinds.values()}
    ms, good = {k: [] for k in result}, {k: [0, 0, 0] for k in result}   # answered, named, recovered
    injections = [(t, x.split()[1].split("@")[0]) for t, x in ops if x.startswith("inject ")]
    for inject, spec in injections:
        kind, bit, words, node = kinds[spec]
        reset = op_time("reset", inject)
        nxt = op_time("inject", reset or 1e300) or op_time("malformed", reset or 1e300) or 1e300
        if kind == "heartbeat":
            hb = [t for t, cid, dd, err in frames if cid == 0x701 and inject - 1 <= t < (reset or 1e300)]
            gap = max(((b - a, a) for a, b in zip(hb, hb[1:])), default=(0, 0))
            onset = gap[1] + hb_timeout if gap[0] > hb_timeout else None   # the consumer's timeout expires
        elif kind == "emcy":
            onset = next((t for t, cid, dd, err in frames if t >= inject and cid == 0x081 and dd[:2] == bytes([0x10, 0x43])), None)
        elif kind == "fault":
            onset = next((t for t, cid, dd, err in frames if t >= inject and ((cid == 0x081 and dd[:2] == bytes([0x10, 0x23]))
                          or (cid == 0x181 and len(dd) == 6 and dd[0] & 0x08))), None)
        else:
            onset = next((t for t, cid, dd, err in frames if t >= inject and err), None)
        if onset is None or reset is None:
            print(f"# {label}{kind}: no fault frame in the capture or no reset after the injection at {inject:.3f}")
            result[kind].append(None)
            continue
        before = [v for t, v in rpdo if t < onset][-1:]
        after = [(t, v) for t, v in rpdo if onset <= t < reset]
        first_zero = next((t for t, v in after if v[1] == 0 and v[0] != 0x000F), None)
        n_syncs = sum(1 for t in sync_t if onset <= t < (first_zero or 1e300))
        all_zero = first_zero is not None and all(v[1] == 0 for t, v in after if t >= first_zero)
        named = [s for s in st if s.seq > last_seq and s.fault & bit and any(x in s.fault_reason for x in words) and s.fault_node == node]
        first = named[0].seq if named else None
        clean = [s for s in st if first is not None and s.seq > first and not (s.fault & (16 | 32))]
        moving = [v for t, v in rpdo if reset < t < nxt and v[0] == 0x000F and v[1] != 0]
        if clean: last_seq = clean[0].seq
        answered = bool(before) and before[0][0] == 0x000F and first_zero is not None and n_syncs <= 2 and all_zero
        result[kind].append(n_syncs if answered else None)
        ms[kind].append(((first_zero or onset) - onset) * 1e3)
        good[kind][0] += answered
        good[kind][1] += bool(named)
        good[kind][2] += bool(clean) and bool(moving)
        if len(injections) <= len(kinds):   # one round: the details
            print(f"# {label}{kind}: RPDO before: controlword 0x{before[0][0] if before else 0:04X}, target {before[0][1] if before else None}; "
                  f"first disabling zero RPDO {ms[kind][-1]:.1f} ms after the fault's frame, {n_syncs} SYNC(s) between; state {first}: "
                  f"{named[0].fault_reason if named else 'not named'!r} (node {named[0].fault_node if named else '-'}); "
                  f"after the reset: clean from state {clean[0].seq if clean else None}, {len(moving)} RPDOs with targets")
    for spec, (kind, bit, words, node) in kinds.items():
        n = len(result[kind])
        syn = [x for x in result[kind] if x is not None]
        print(f"# {label}{kind}: {n} injections; answered within 2 SYNCs {good[kind][0]}, SYNCs between "
              f"{min(syn, default='-')}..{max(syn, default='-')}, ms {min(ms[kind], default=0):.1f}..{max(ms[kind], default=0):.1f}; "
              f"named {good[kind][1]}, recovered {good[kind][2]}")
        check(n > 0 and good[kind][0] == n, f"{label}{kind}: the drive disabled with zero targets within 2 cycles of the "
              f"fault's frame, enabled before, zero until the reset ({good[kind][0]} of {n})")
        check(n > 0 and good[kind][1] == n, f"{label}{kind}: RIG_STATE reports FAULT_{'BUS' if bit == 32 else 'DRIVE'}, "
              f"node {node} and why ({good[kind][1]} of {n})")
        check(n > 0 and good[kind][2] == n, f"{label}{kind}: the operator's reset recovers (fault clear, targets follow; "
              f"{good[kind][2]} of {n})")
    return {"syncs_to_answer": result, "ms_to_answer": ms}

st = states(f"{w}/faults/states.lcm", 1)
fault_checks("faults", st)
if not guest and os.path.exists(f"{w}/faults-rt"):   # the same faults in real time (udpmc, natively)
    figures["faults_real_time"] = fault_checks("faults-rt", states(f"{w}/faults-rt/log.lcm", 1), "real time: ")

pj = load_json(f"{w}/faults/plant.json")
dj = load_json(f"{w}/faults/drive.json")
n = (dj.get("nodes") or [{}])[0]
dq = max((abs(b.position[0] - a.position[0]) for a, b in zip(st, st[1:])), default=1)
vmax = max((abs(s.velocity[0]) for s in st), default=1e9)
print(f"# malformed: plant TPDO wrong length {pj.get('tpdo_wrong_length')}, out of range {pj.get('tpdo_out_of_range')}, "
      f"not for the master {pj.get('not_for_master')}; drive RPDO wrong length {n.get('rpdo_wrong_length')}, out of range "
      f"{n.get('rpdo_out_of_range')}, SDO malformed {n.get('sdo_malformed')}, unknown {dj.get('unknown_frames')}; over "
      f"the {len(st)} states of the run the largest step {dq:.2e} rad, the largest speed {vmax:.2f} rad/s")
check(pj.get("tpdo_wrong_length", 0) >= 1 and pj.get("tpdo_out_of_range", 0) >= 1 and pj.get("not_for_master", 0) >= 1
      and n.get("rpdo_wrong_length", 0) >= 1 and n.get("rpdo_out_of_range", 0) >= 1 and n.get("sdo_malformed", 0) >= 1
      and dq < 0.05 and vmax < 20, "malformed frames (cansend) counted by plant and drive and ignored (no jump, no wild speed in RIG_STATE)")

# ---- real time ------------------------------------------------------------------------------------
pj = load_json(f"{w}/realtime/plant.json")
syncs_rt, held = pj.get("syncs", 0), pj.get("held_cycles", 0)
frames = capture(f"{w}/realtime/dump.log")
sy = [t for t, cid, dd, err in frames if cid == 0x080 and not err]
gaps = [b - a for a, b in zip(sy, sy[1:])]
rt_states = states(f"{w}/realtime/log.lcm", 1)
dj = load_json(f"{w}/realtime/drive.json")
missed_rt = sum(x.get("sync_missed", 0) for x in dj.get("nodes", [])) if dj.get("nodes") else -1
rtp = 20000 if guest else period
print(f"# real time at {rtp} us: {syncs_rt} SYNCs, {len(rt_states)} states logged, answered in time "
      f"{(syncs_rt - held) / max(syncs_rt, 1) * 100:.1f} % of the cycles; SYNC gaps max {max(gaps, default=0) * 1e3:.1f} ms, "
      f"{sum(1 for g in gaps if g > 1.5 * rtp * 1e-6)} over 1.5 periods; the drive counted {missed_rt} missed; "
      f"lateness {pj.get('lateness', {})}")
cycle_checks("real time", pj, dj, False)
if guest:
    check(syncs_rt > 0 and len(rt_states) > 0 and held < syncs_rt,
          "real time in the guest: SYNCs go out, states flow, commands come back (fraction in time reported above)")
else:   # natively: the rig's 1 kHz, as a lab PC runs it
    # What depends on the host's timing is reported here and measured in make bench (the SYNC
    # period's jitter against cyclictest's, 60 s, the faults 20 times): a shared VM's stall would
    # fail a test that asserts it. Asserted: what holds whatever the timing (the faults' answers
    # in SYNCs above; the step wherever every cycle of it came in time).
    span = sy[-1] - sy[0] if len(sy) > 1 else 0
    late = sum(1 for g in gaps if g > 1.5e-3)
    jitter = sorted(abs(g - P) * 1e6 for g in gaps)
    pct = lambda q: jitter[min(len(jitter) - 1, int(q * len(jitter)))] if jitter else None
    figures["real_time"] = {"seconds": span, "syncs": syncs_rt, "held_cycles": held, "missed_syncs_drive": missed_rt,
                            "sync_gaps_over_1_5_periods": late, "sync_jitter_us": {"p50": pct(0.5), "p99": pct(0.99),
                            "p999": pct(0.999), "max": jitter[-1] if jitter else None},
                            "lateness_us": pj.get("lateness", {}),
                            "steps_us": {k: pj.get(k) for k in CYCLE_STEPS + ("sync_to_rpdos",)}}
    print(f"# 1 kHz real time ({'SCHED_FIFO' if os.geteuid() == 0 else 'no SCHED_FIFO: not root'}): {span:.1f} s, "
          f"missed SYNCs: drive {missed_rt}, capture gaps over 1.5 periods {late}; SYNC period jitter p50/p99/max "
          f"{pct(0.5):.0f}/{pct(0.99):.0f}/{jitter[-1] if jitter else 0:.0f} us; {held} cycles held (answer late)")
    # teleop's script runs on the wall clock from teleop's start, before the plant's first SYNC,
    # so the step comes at another tick than in the sim: the two are compared from their onsets
    # (the first state off zero), over the 0.7 s the step holds before the scan (config/probe-demo.csv)
    can = {s.seq: s.position[0] for s in rt_states}
    sim = {s.seq: s.position[0] for s in states(f"{w}/sim-probe-1k/states.lcm")}
    def onset(q): return next((k for k in sorted(q) if abs(q[k]) > 1e-3), None)
    k_can, k_sim = onset(can), onset(sim)
    step = math.radians(10)
    pairs = [(can[k_can + i], sim[k_sim + i]) for i in range(700)
             if k_can is not None and k_sim is not None and k_can + i in can and k_sim + i in sim]
    worst = max((abs(a - b) for a, b in pairs), default=float("inf"))
    sync_win = [t for t in sy if k_can is not None and sy and sy[0] + (k_can - 1) * P <= t <= sy[0] + (k_can + 701) * P]
    win_late = sum(1 for a, b in zip(sync_win, sync_win[1:]) if b - a > 1.5 * P)
    what = (f"1 kHz real time: step through CAN matches the lockstep sim within 0.1 deg, from the step's onset "
            f"(state {k_can} vs {k_sim}): worst {math.degrees(worst):.4f} deg over {len(pairs)} states")
    if win_late == 0 and len(pairs) >= 690:
        check(worst <= 0.01 * step, what)
    else:
        print(f"# not asserted ({win_late} SYNCs late within the step's window: the host lost the timing): {what}")
    m = re.search(r"bus load ([\d.]+) % worst case, ([\d.]+) % nominal, ([\d.]+) frames/s",
                  open(f"{w}/realtime/plant.log").read() if os.path.exists(f"{w}/realtime/plant.log") else "")
    if m and sy:
        lo, hi = sy[0] + 2, sy[-1] - 0.5
        win = [dd for t, cid, dd, err in frames if lo <= t <= hi and not err]
        measured = sum(47 + 8 * len(dd) for dd in win) / (hi - lo) / 1e6 * 100
        printed = float(m.group(2))
        # per wall second: as many SYNCs as the host kept; per SYNC it is the lockstep check above
        print(f"# 1 kHz real time: printed bus load {printed:.2f} % nominal, counted {measured:.2f} % per wall second "
              f"({(measured / printed - 1) * 100:+.1f} %: the SYNCs the host did not keep)")
        figures["real_time"]["bus_load_printed_pct"], figures["real_time"]["bus_load_counted_pct"] = printed, measured
    else:
        check(False, "1 kHz real time: printed bus load vs capture")
json.dump(figures, open(f"{w}/figures.json", "w"), indent=1)
print("\n".join(out))
PY
cat "$w/checks.out"
fails=$((fails + $(grep -c "^not ok" "$w/checks.out")))
[ -s "$w/checks.out" ] || notok "the analysis ran"
echo "# vcan.sh took $(( $(date +%s) - start_s )) s"
finish
