#!/usr/bin/env bash
# Authenticated tele-echography link (link.auth_key), real time, real processes, two sites: the
# genuine teleop on the expert's bus signs its stream, which two rig-relays carry over UDP
# (udp://127.0.0.1:7733, as between sites) to the robot's bus, and moves the arm; then
# rig-probeforge, on the robot's bus, sends 10 000 unsigned, forged
# (random code, another key, a field altered after signing) and replayed messages aimed 3 deg
# from the arm, engage set. None may move it: every joint stays within 1e-4 rad (T: 1e-6 m) of
# where the genuine stream left it, and the controller counts each refusal by reason.
source "$(dirname "$0")/common.bash"
w=$(workdir probe_auth)
url=$(bus_url 7728) expert=$(bus_url 7734)
head -c 32 /dev/urandom > "$w/link.key"; chmod 600 "$w/link.key"
# (a state timeout of 0.5 s: this is about the link, not timing; a loaded machine stalls the
# plant for more than the default 50 ms and the controller would rightly fault)
sets=(--set controller.start_enabled=true --set controller.law=probe --set teleop.script=scenarios/probe-auth.csv
      --set "link.auth_key=$w/link.key" --set controller.state_timeout_us=500000)

"$bin/rig-probeforge" --lcm-url "$url" --count 10000 --rate 2000 > "$w/forge.out" 2>&1 &
forger=$!
"$bin/rig-relay" --from udp://127.0.0.1:7733 --from-channel RIG_PROBE_TARGET --to "$url" --to-channel RIG_PROBE_TARGET \
  2> "$w/relay-robot.log" & relays=($!)
"$bin/rig-relay" --from "$expert" --from-channel RIG_PROBE_TARGET --to udp://127.0.0.1:7733 --to-channel RIG_PROBE_TARGET \
  2> "$w/relay-expert.log" & relays+=($!)
bash "$here/scripts/launch.sh" probe --no-teleop --lcm-url "$url" --duration 11 --out "$w/run" "${sets[@]}" & rig=$!
sleep 1.5   # the plant ticks: the expert starts
"$bin/rig-teleop" --config "$here/config/probe.yaml" --lcm-url "$expert" "${sets[@]}" > "$w/teleop.log" 2>&1
wait $rig || notok "the real-time run"
wait $forger; forge_rc=$?
kill "${relays[@]}"; wait "${relays[@]}"
echo "# expert site: $(tail -n 1 "$w/relay-expert.log"); robot site: $(tail -n 1 "$w/relay-robot.log")"
cat "$w/forge.out" | sed 's/^/# /'
check "the forger heard the genuine stream and sent 10 000 attacks" \
  bash -c "[ $forge_rc = 0 ] && grep -q 'total 10000' '$w/forge.out'"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATE > "$w/states.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATUS > "$w/status.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_PROBE_TARGET > "$w/targets.csv"
genuine=$(grep -o 'after [0-9]* targets' "$w/teleop.log" | grep -o '[0-9]*')
check "0 of the attacks moved the arm; the genuine stream, carried over UDP, did" python3 - "$w" "$genuine" <<'PY'
import csv, math, sys
w, genuine = sys.argv[1], int(sys.argv[2])
targets = list(csv.DictReader(open(f"{w}/targets.csv")))
end = max(int(t["utime"]) for t in targets[:genuine])   # the teleop's, logged before any attack
states = [r for r in csv.DictReader(open(f"{w}/states.csv"))]
cols = [c for c in states[0] if c.endswith(".position")]   # R1, R2, R3, T
q = lambda r: [float(r[c]) for c in cols]
first, hold = q(states[0]), None
moved_genuine = 0.0
drift = [0.0] * 4
for r in states:
    t = int(r["utime"])
    if t <= end:
        moved_genuine = max(moved_genuine, abs(q(r)[0] - first[0]), abs(q(r)[1] - first[1]), abs(q(r)[2] - first[2]))
    elif t > end + 300000:    # the attack starts once the stream has been quiet 300 ms
        hold = hold or q(r)
        drift = [max(d, abs(a - b)) for d, a, b in zip(drift, q(r), hold)]
s = list(csv.DictReader(open(f"{w}/status.csv")))[-1]
refused = {k: int(s[f"probe_{k}"]) for k in ("unsigned", "forged", "replayed")}
print(f"# genuine stream: {genuine} sent, {s['probe_accepted']} accepted, moved the joints up to {math.degrees(moved_genuine):.2f} deg")
print(f"# attacks refused: {refused} = {sum(refused.values())}; joint drift after the stream: "
      f"R1-R3 {max(drift[:3]):.2e} rad, T {drift[3]:.2e} m")
ok = (moved_genuine > math.radians(5) and int(s["probe_accepted"]) >= 0.95 * genuine and
      int(s["probe_accepted"]) <= genuine and max(drift[:3]) < 1e-4 and drift[3] < 1e-6 and
      refused["unsigned"] >= 1900 and refused["forged"] >= 5700 and refused["replayed"] >= 1900)
sys.exit(not ok)
PY

# a bad key file stops both ends before they listen, naming the file and the fault
head -c 16 /dev/urandom > "$w/short.key"; chmod 600 "$w/short.key"
for p in controller teleop; do
  out=$("$bin/rig-$p" --config "$here/config/probe.yaml" --lcm-url "$url" --set "link.auth_key=$w/short.key" 2>&1); rc=$?
  check "rig-$p refuses a 16-byte key: exit 2, names the file" bash -c "[ $rc = 2 ] && grep -q 'short.key: the link key has 16 bytes' <<<'$out'"
done
chmod 644 "$w/link.key"
out=$("$bin/rig-controller" --config "$here/config/probe.yaml" --lcm-url "$url" --set "link.auth_key=$w/link.key" 2>&1); rc=$?
check "rig-controller refuses a key readable by others" bash -c "[ $rc = 2 ] && grep -q 'readable by others' <<<'$out'"
finish
