#!/usr/bin/env bash
# bench-scale.sh - make bench section (i): how the 1 kHz path grows with joints and modes.
# A benchmark, never a pass/fail test: it prints numbers and ratios and exits 0 unless it could
# not run at all. Rows: probe-r1 (1 axis), probe (4 axes), the shipped flexarm (nu = 3, 4
# gauges), the flexarm with nu = 1, 3, 5, 8 modes on the same 8 gauges and alpha = 0.6 (below
# alpha_c of every nu: 0.6736 at nu = 8) so that only nu changes, and the other shipped rigs.
# Per row:
#   off the bus (rig-lawbench, 10 000 closed-loop ticks): the law's compute per tick and the
#       integration of each tick with the law's inputs as the plant does it (saturate, CVODE to
#       the next tick, measure), p50/p99, and the model's state variables nx;
#   on the bus (rig-plant + rig-controller, 3 s, law enabled, --rt when SCHED_FIFO is allowed):
#       the controller's wake-up lateness (after the plant's tick time: it holds the plant's
#       integration before publishing), its compute histogram (wake-up to command sent) and the
#       plant-measured state -> command latency, p50/p99, from their --stats files.
# Then the growth: each p50 and p99 as a ratio to the smallest row's (fewest state variables).
#
# Usage: scripts/bench-scale.sh (bench.sh runs it last, section (i)), from the repo root after make
# Environment: BENCH_PORT (as bench.sh: this uses BENCH_PORT + 4), HILRIG_BIN, BENCH_SCALE_S=3
# Output: a table on stdout; build/bench/scale.json, and the same under "scale" in
# build/bench/bench.json when that exists (bench.sh's own sections write it first).
set -u

cd "$(dirname "$0")/.." || exit 1
OUT=build/bench
BIN=${HILRIG_BIN:-build/bin}
PORT=${BENCH_PORT:-7790}
SCALE_URL="udpm://239.255.76.67:$((PORT + 4))?ttl=0"
PRIO=80
RUN_S=${BENCH_SCALE_S:-3}

say() { echo "bench: $*"; }
mkdir -p "$OUT" || exit 1
for b in rig-lawbench rig-plant rig-controller; do
    [ -x "$BIN/$b" ] || { say "(i) scale not measured: $BIN/$b is missing (run make all)"; exit 1; }
done

# SCHED_FIFO as bench.sh decides it: the real-time runs use --rt and the off-bus runs chrt when
# allowed, so that the rest of a loaded machine does not land in their ticks.
rt=0 fifo=()
chrt -f "$PRIO" true 2>/dev/null && { rt=1; fifo=(chrt -f "$PRIO"); }

# The flexarm's modal sweep: 8 gauges spread over the beam (the alpha law needs one per mode).
sweep=(--set law.alpha.alpha=0.6 --set model.gauges=8)
g=1
for x in 0.05 0.19 0.33 0.47 0.61 0.75 0.89 1.03; do sweep+=(--set "model.gauge$g.position=$x"); g=$((g + 1)); done

# NAME CONFIG [--set ...]: one row, off the bus then on it; files $OUT/scale-NAME-*.json
scale_row() {
    local name=$1 cfg=$2; shift 2
    local base=(--config "$cfg" "$@") args
    timeout 120 "${fifo[@]}" "$BIN/rig-lawbench" "${base[@]}" > "$OUT/scale-$name-lawbench.json" \
        2> "$OUT/scale-$name-lawbench.log" || say "note: rig-lawbench on $name failed: $(tail -n 1 "$OUT/scale-$name-lawbench.log")"
    args=("${base[@]}" --lcm-url "$SCALE_URL" --set controller.start_enabled=true)
    [ "$rt" = 1 ] && args+=(--rt)
    # Controller first so that it is listening when the first state goes out; timeout caps both.
    timeout -k 3 $((RUN_S + 20)) "$BIN/rig-controller" "${args[@]}" --stats "$OUT/scale-$name-controller.json" \
        > "$OUT/scale-$name-controller.log" 2>&1 &
    local ctl=$! wait_ms=0
    # until it listens (a fixed pause lost a whole run once on a loaded machine), at most 10 s
    until grep -q "ready on" "$OUT/scale-$name-controller.log" 2>/dev/null || ! kill -0 "$ctl" 2>/dev/null ||
        [ "$wait_ms" -ge 10000 ]; do
        sleep 0.05; wait_ms=$((wait_ms + 50))
    done
    timeout -k 3 $((RUN_S + 15)) "$BIN/rig-plant" "${args[@]}" --set plant.duration_s="$RUN_S" \
        --stats "$OUT/scale-$name-plant.json" > "$OUT/scale-$name-plant.log" 2>&1 ||
        say "note: rig-plant on $name exited with $?, see $OUT/scale-$name-plant.log"
    kill -TERM "$ctl" 2>/dev/null; wait "$ctl" 2>/dev/null
}

say "(i) scale: law and integration per tick off the bus, then ${RUN_S} s on the bus$([ "$rt" = 1 ] && echo " (--rt)"), per rig and nu..."
rm -f "$OUT"/scale-*.json "$OUT"/scale-*.log "$OUT/scale.json"
rows=(probe-r1 probe flexarm)
scale_row probe-r1 config/probe-r1.yaml
scale_row probe config/probe.yaml
scale_row flexarm config/flexarm.yaml
for nu in 1 3 5 8; do
    scale_row "flexarm-nu$nu" config/flexarm.yaml "${sweep[@]}" --set "model.modes=$nu"; rows+=("flexarm-nu$nu")
done
for rig in exo2 twolink penducobot; do
    [ -f "config/$rig.yaml" ] && { scale_row "$rig" "config/$rig.yaml"; rows+=("$rig"); }
done

RT="$rt" PRIO="$PRIO" RUN_S="$RUN_S" python3 - "$OUT" "${rows[@]}" <<'PY'
import json, os, sys
sys.path.insert(0, "scripts")   # bench_json.py (the cwd is the repo root)
import bench_json
out, names = sys.argv[1], sys.argv[2:]
def load(name, what):
    try: return json.load(open(f"{out}/scale-{name}-{what}.json"))
    except (OSError, ValueError): return None
def pq(d, scale=1.0):   # {"p50", "p99"} in us, or None
    return {k: round(d[k] * scale, 3) for k in ("p50", "p99")} if isinstance(d, dict) and "p99" in d else None

rows = []
for name in names:
    lb, ctl, plant = load(name, "lawbench"), load(name, "controller"), load(name, "plant")
    rows.append({
        "name": name,
        "rig": (lb or {}).get("rig"), "law": (lb or {}).get("law"),
        "nx": (lb or {}).get("nx"), "nq": (lb or {}).get("nq"),
        "law_offbus_us": pq((lb or {}).get("ns"), 1e-3),
        "integrate_offbus_us": pq((lb or {}).get("integrate_ns"), 1e-3),
        "controller_compute_us": pq((ctl or {}).get("compute")),
        "controller_lateness_us": pq((ctl or {}).get("lateness")),
        "state_to_command_us": pq((plant or {}).get("command_latency")),
        "plant_lateness_us": pq((plant or {}).get("lateness")),
        "missed": {"plant_ticks": (plant or {}).get("missed"), "controller_deadlines": (ctl or {}).get("missed"),
                   "ticks": (plant or {}).get("states")},
    })

FIGS = [("law_offbus_us", "law off bus"), ("integrate_offbus_us", "integrate/tick"),
        ("controller_lateness_us", "ctl wake-up late"), ("controller_compute_us", "ctl compute rt"),
        ("state_to_command_us", "state->command")]
smallest = min((r for r in rows if r["nx"]), key=lambda r: r["nx"], default=None)
nu1 = next((r for r in rows if r["name"] == "flexarm-nu1"), None)
def ratio(a, b):
    return round(a / b, 2) if a is not None and b else None
def growth(r, base):
    return {fig: {k: ratio(r[fig][k], base[fig][k]) for k in ("p50", "p99")} if base and r[fig] and base[fig] else None
            for fig, _ in FIGS}
for r in rows:
    r["growth_over_smallest"] = growth(r, smallest)
    if r["name"].startswith("flexarm-nu"): r["growth_over_nu1"] = growth(r, nu1)

rt = os.environ["RT"] == "1"
cond = ("SCHED_FIFO %s (--rt, chrt off the bus)" % os.environ["PRIO"] if rt else "normal priority (SCHED_FIFO refused)")
print()
print(f"scale: per tick, us, p50 / p99; {cond}; off the bus 10 000 ticks, on the bus {os.environ['RUN_S']} s, law enabled")
print(f"  {'row':<15} {'nx':>3}  " + "  ".join(f"{h:>19}" for _, h in FIGS) + "   missed")
def pair(d, fmt):
    return f"{fmt(d['p50'])} / {fmt(d['p99'])}" if d else "n/a"
small = lambda v: f"{v:.2f}" if v < 10 else f"{v:.0f}"
for r in rows:
    m = r["missed"]
    print(f"  {r['name']:<15} {r['nx'] if r['nx'] is not None else '?':>3}  "
          + "  ".join(f"{pair(r[f], small):>19}" for f, _ in FIGS)
          + f"   {m['plant_ticks']}/{m['controller_deadlines']}")
def growth_table(title, key, keep):
    print(title)
    for r in rows:
        if not keep(r): continue
        g = r[key]
        print(f"  {r['name']:<15} {r['nx'] if r['nx'] is not None else '?':>3}  "
              + "  ".join(f"{pair(g[f], lambda v: 'n/a' if v is None else f'x{v}'):>19}" for f, _ in FIGS))
if smallest:
    growth_table(f"growth with joints and states, x {smallest['name']} (nx = {smallest['nx']}), p50 / p99:",
                 "growth_over_smallest", lambda r: True)
if nu1:
    growth_table(f"growth with modes, x flexarm-nu1 (nx = {nu1['nx']}), p50 / p99:", "growth_over_nu1",
                 lambda r: "growth_over_nu1" in r)
print("  (missed: plant ticks slept through / controller deadlines; flexarm-nuN: 8 gauges, alpha = 0.6,"
      " the shipped flexarm row: nu = 3, 4 gauges, alpha = 0.8)")

scale = {"unit": "us", "realtime": rt, "run_s": int(os.environ["RUN_S"]), "offbus_ticks": 10000,
         "smallest_row": smallest and smallest["name"], "rows": rows,
         "meaning": "law_offbus and integrate_offbus: rig-lawbench, closed loop off the bus (integrate: saturate, "
                    "CVODE over the tick, measure, as the plant does); controller_lateness: its wake-up after the "
                    "plant's tick time, which holds the plant's integration before it publishes; "
                    "controller_compute: the controller's own histogram, wake-up to command sent; "
                    "state_to_command: the plant's, from just before it publishes to the command's arrival"}
bench_json.save(out, "scale", "scale", scale)
PY
