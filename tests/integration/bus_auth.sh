#!/usr/bin/env bash
# The authenticated bus (bus.auth_key, lib/core/seal.h), real time, real processes: a probe-r1
# rig holds its axis, enabled, with the rig's key. rig-busforge, which listened first (and heard
# the operator's genuine enable), sends 10 000 attacks on RIG_OPERATOR, RIG_COMMAND,
# RIG_JOINT_TARGET, RIG_STATE and RIG_FORCE: unsigned, zero or random code, another key (as the
# genuine sender), altered, replayed and re-channeled messages, each harmful if it acted (5 V
# commands, targets 0.5 rad away, states 1 rad away, enable/reset/disable, 50 N). Then a second
# controller with the key, enabled, answers the same plant; then an e-stop and a reset without
# the key, then with it. Checked from the log, keeping only the states whose seal verifies
# (keyed BLAKE2b-256 computed here, in Python: an independent check of the seal's layout):
#   the axis does not move (below 1e-6 rad), the controller's mode changes only by the genuine
#   actions and the e-stop, every attack is counted by reason by the process it was aimed at
#   (at least 95 %: LCM drops a datagram a subscription's queue cannot hold before anyone
#   sees it), the second controller is refused and named by the plant (RIG_STATE, stderr) and by
#   the first controller (RIG_STATUS), an e-stop acts from anyone, a reset only with the key.
# Then: the probe scan in lockstep gives the same state digest with and without the key, and a
# bad key file stops every process, and rig-operator, naming the file.
source "$(dirname "$0")/common.bash"
w=$(workdir bus_auth)
url=$(bus_url 7790)
head -c 32 /dev/urandom > "$w/bus.key"; chmod 600 "$w/bus.key"
# (a state timeout of 0.5 s: this is about who may act, not timing; a loaded machine stalls the
# plant for more than the default 50 ms and the controller would rightly fault)
sets=(--set "bus.auth_key=$w/bus.key" --set controller.start_enabled=true --set controller.state_timeout_us=500000)
op() { "$bin/rig-operator" --lcm-url "$url" "$@"; }

bash "$here/scripts/launch.sh" probe-r1 --no-teleop --lcm-url "$url" --duration 12 --out "$w/run" "${sets[@]}" \
  > "$w/launch.out" 2>&1 & rig=$!
sleep 1.5
"$bin/rig-busforge" --lcm-url "$url" --listen-ms 1000 --count 10000 --rate 2500 --force F > "$w/forge.out" \
  2> "$w/forge.err" &
forger=$!
for i in $(seq 50); do grep -q listening "$w/forge.err" && break; sleep 0.1; done
op --key "$w/bus.key" enable   # genuine (the controller is enabled already), heard by the forger: replayed later
wait $forger; forge_rc=$?
sleep 0.3
# past the start's check for another controller under the prefix (rig/peers.h): the runtime defence is tested here
"$bin/rig-controller" --config "$here/config/probe-r1.yaml" --lcm-url "$url" "${sets[@]}" --set bus.claim_us=0 \
  > "$w/second.log" 2>&1 &
second=$!
sleep 1.5; kill -INT $second; wait $second
second_pid=$second
sleep 0.3; op estop; sleep 0.3; op reset; sleep 0.3; op law cascade; sleep 0.3
op --key "$w/bus.key" reset
wait $rig || notok "the real-time run (launch exit $?)"
sed 's/^/# /' "$w/forge.out"
check "the forger heard the rig and sent 10 000 attacks" bash -c "[ $forge_rc = 0 ] && grep -q '^total 10000' '$w/forge.out'"

check "the plant names the second controller on stderr" \
  grep -q "a second source of RIG_COMMAND, controller pid $second_pid " "$w/run/plant.log"
check "nothing moved, every attack counted, the second controller named, e-stop from anyone, reset with the key" \
  python3 - "$w" "$here/build/gen/python" "$second_pid" <<'PY'
import hashlib, hmac, itertools, struct, sys
w, gen, second_pid = sys.argv[1], sys.argv[2], int(sys.argv[3])
sys.path.insert(0, gen)
from rig.state_t import state_t
from rig.status_t import status_t
key = open(f"{w}/bus.key", "rb").read()

def genuine(channel, data):   # the seal's layout (lib/core/seal.h), its code checked with the key: (encoding, pid)
    if len(data) < 65 or data[-65:-61] != b"HRS1": return None, None
    body, seal = data[:-65], data[-65:]
    code = hashlib.blake2b(b"hilrig.seal.1\0" + bytes([len(channel)]) + channel + body + seal[:33], key=key,
                           digest_size=32)
    if not hmac.compare_digest(code.digest(), seal[33:]): return None, None
    return body, struct.unpack(">I", seal[5:9])[0]

blob, at, states, status = open(f"{w}/run/log.lcm", "rb").read(), 0, [], []
while at + 28 <= len(blob):
    _, _, utime, clen, dlen = struct.unpack_from(">IqqII", blob, at)
    channel, data = blob[at + 28:at + 28 + clen], blob[at + 28 + clen:at + 28 + clen + dlen]
    at += 28 + clen + dlen
    body, pid = genuine(channel, data)
    if body is None: continue
    if channel == b"RIG_STATE":   # the plant's, in order (the forger's replays of genuine ones left out)
        s = state_t.decode(body)
        if not states or s.seq > states[-1].seq: states.append(s)
    if channel == b"RIG_STATUS" and pid != second_pid: status.append(status_t.decode(body))  # the first controller's
sent = dict(l.split() for l in open(f"{w}/forge.out"))
q = [s.position[0] for s in states]
moved = max(q) - min(q)
print(f"# {len(states)} genuine states (of the plant), {len(status)} statuses; the axis moved {moved:.1e} rad")
counts = lambda msg, ch: next((r for r in msg.refused if r.channel == ch), None)
ok = moved < 1e-6 and len(states) > 5000
last_state, last_status = states[-1], status[-1]
for who, msg, channels in (("plant", last_state, ("RIG_COMMAND", "RIG_OPERATOR", "RIG_FORCE")),
                           ("controller", last_status, ("RIG_STATE", "RIG_JOINT_TARGET", "RIG_OPERATOR"))):
    for ch in channels:
        r = counts(msg, ch)
        n = r.unauthenticated + r.forged + r.replayed
        print(f"# {who} refused on {ch}: unauthenticated {r.unauthenticated}, forged {r.forged}, "
              f"replayed {r.replayed} = {n} of {sent[ch]} sent; malformed {r.malformed}, foreign {r.foreign}")
        extra = 3 if ch == "RIG_OPERATOR" else 0   # the unkeyed e-stop (which acts), reset and law switch
        ok &= 0.95 * int(sent[ch]) <= n - extra <= int(sent[ch])
        ok &= r.replayed > 0 or ch in ("RIG_FORCE", "RIG_JOINT_TARGET")   # no genuine ones to replay there
second = lambda names: [n for n in names if n.startswith(f"controller pid {second_pid} ")]
by_plant, by_controller = {s.second_source for s in states}, {s.second_source for s in status}
print(f"# second source named by the plant: {sorted(by_plant - {''})}, by the controller: {sorted(by_controller - {''})}; "
      f"refused as foreign by the plant: {counts(last_state, 'RIG_COMMAND').foreign} commands")
ok &= bool(second(by_plant)) and bool(second(by_controller)) and counts(last_state, "RIG_COMMAND").foreign > 100
modes = [k for k, _ in itertools.groupby(s.mode for s in status)]
estop = [k for k, _ in itertools.groupby(bool(s.fault & 64) for s in states)]
print(f"# controller modes {modes} (1 enabled, 2 fault, 3 e-stop, 0 disabled); plant e-stop {estop}")
# enabled until the e-stop (a fault from a stall on a loaded machine is allowed: only a genuine
# reset may clear it), e-stopped until the genuine reset, then disabled: never disabled before
ok &= modes[-2:] == [3, 0] and 0 not in modes[:-1] and estop == [False, True, False]
ok &= all(b != 1 for a, b in zip(modes, modes[1:]) if a == 2)   # nothing forged cleared a fault
sys.exit(not ok)
PY

# the probe scan, lockstep: the same states with and without the key (the seal is not in them)
scan=(--lockstep --duration 3 --set teleop.script=scenarios/probe-scan.csv --set controller.start_enabled=true)
bash "$here/scripts/launch.sh" probe --lcm-url "$(bus_url 7791)" --out "$w/scan" "${scan[@]}" > "$w/scan.out" 2>&1
bash "$here/scripts/launch.sh" probe --lcm-url "$(bus_url 7792)" --out "$w/scan-key" "${scan[@]}" --set "bus.auth_key=$w/bus.key" \
  > "$w/scan-key.out" 2>&1
digest() { sed -n 's/.*"state_digest":"\([0-9a-f]*\)".*/\1/p' "$1/plant.json"; }
echo "# probe scan: state digest $(digest "$w/scan") without the key, $(digest "$w/scan-key") with it"
check "the probe scan in lockstep gives the same states with the key" \
  test -n "$(digest "$w/scan")" -a "$(digest "$w/scan")" = "$(digest "$w/scan-key")"

# a bad key stops each process before it listens, naming the file; rig-operator too
head -c 16 /dev/urandom > "$w/short.key"; chmod 600 "$w/short.key"
for p in plant controller teleop; do
  out=$("$bin/rig-$p" --config "$here/config/probe-r1.yaml" --lcm-url "$url" --set "bus.auth_key=$w/short.key" 2>&1)
  rc=$?
  check "rig-$p refuses a 16-byte bus key: exit 2, names the file ($(head -c 160 <<<"$out"))" \
    bash -c "[ $rc = 2 ] && grep -q 'short.key: the bus key has 16 bytes' <<<'$out'"
done
out=$(op --key "$w/short.key" enable 2>&1); rc=$?
check "rig-operator refuses it too: exit 2, names the file" bash -c "[ $rc = 2 ] && grep -q 'short.key: the bus key' <<<'$out'"
chmod 644 "$w/bus.key"
out=$(op --key "$w/bus.key" enable 2>&1); rc=$?
check "and a key readable by others: exit 2, says chmod 600" bash -c "[ $rc = 2 ] && grep -q 'chmod 600' <<<'$out'"
finish
