#!/usr/bin/env bash
# The expert live, real time, against the probe holder (plant + controller, probe law):
#  - at the terminal: rig-teleop --interactive in tmux; keys (send-keys) engage and turn psi by
#    10 deg; the screen (capture-pane) shows the streamed values, the link and the robot, which
#    follows to within 0.5 deg; q quits;
#  - on a gamepad: evdev events written into a FIFO given as --joystick (the device's own
#    format, struct input_event): A engages, the X stick at full for 1 s turns psi at
#    teleop.joystick.max_rate; the arm follows;
#  - without a terminal, --interactive refuses to start.
source "$(dirname "$0")/common.bash"
w=$(workdir teleop_live)
url=$(bus_url 7729)
command -v tmux >/dev/null || { skip "interactive teleop" "tmux not installed"; finish; }
# a state timeout of 0.5 s: this is about the keys and the gamepad, not timing (a loaded machine
# stalled the plant 68 ms once, past the default 50 ms: the controller faulted and the arm stopped)
sets=(--set controller.start_enabled=true --set controller.law=probe --set teleop.joystick.max_rate=0.17453292519943295
      --set controller.state_timeout_us=500000)
bash "$here/scripts/launch.sh" probe --no-teleop --lcm-url "$url" --duration 30 --out "$w/run" "${sets[@]}" &
rig=$!
session=hilrig-teleop-$$
trap 'tmux kill-session -t $session 2>/dev/null; kill $rig 2>/dev/null' EXIT
sleep 2
teleop=("$bin/rig-teleop" --config "$here/config/probe.yaml" --lcm-url "$url" "${sets[@]}")
tmux new-session -d -s $session -x 120 -y 14 "${teleop[*]} --interactive 2>$w/interactive.err"
screen() { tmux capture-pane -p -t $session 2>/dev/null; }
field() { screen | awk -v row="$1" -v key="$2" '$1 == row { for (i = 2; i < NF; i++) if ($i == key) print $(i + 1) }'; }
for i in $(seq 50); do [ -n "$(field robot psi)" ] && break; sleep 0.2; done
psi0=$(field streamed psi)
check "the screen shows the robot's orientation, the stream and the link" bash -c \
  "screen() { tmux capture-pane -p -t $session; }; screen | grep -q '^robot *psi' && screen | grep -q 'engage OFF' && screen | grep -q 'link *state live'"
tmux send-keys -t $session ' '
sleep 0.5   # engaged where the robot is (the law engages within 5 deg), then turn
tmux send-keys -t $session L L
tmux send-keys -t $session + + + +
sleep 2.5
screen > "$w/screen.txt"; sed 's/^/# /' "$w/screen.txt"
check "keys: engage ON, psi +10.00 deg, force 2 N streamed; the robot follows within 0.5 deg; controller engaged" \
  python3 - "$w/screen.txt" "$psi0" <<'PY'
import re, sys
s, psi0 = open(sys.argv[1]).read(), float(sys.argv[2])
num = lambda row, key: float(re.search(rf"^{row}\s.*?{key}\s+(-?[\d.]+)", s, re.M).group(1))
streamed, robot = num("streamed", "psi"), num("robot", "psi")
print(f"# psi streamed {psi0:.2f} -> {streamed:.2f} deg, robot {robot:.2f} deg, force {num('streamed', 'force')} N")
sys.exit(not (abs(streamed - psi0 - 10) < 0.005 and abs(robot - streamed) < 0.5 and "engage ON" in s
              and num("streamed", "force") == 2.0 and ", engaged" in s))
PY
tmux send-keys -t $session q
for i in $(seq 25); do tmux has-session -t $session 2>/dev/null || break; sleep 0.2; done
check "q quits: the session ends and says how many targets it streamed" bash -c \
  "! tmux has-session -t $session 2>/dev/null && grep -q 'quit after [0-9]* targets' '$w/interactive.err'"

out=$("${teleop[@]}" --interactive </dev/null 2>&1); rc=$?
check "--interactive without a terminal: exit 2, says it needs one" bash -c "[ $rc = 2 ] && grep -q 'needs a terminal' <<<'$out'"
out=$("$bin/rig-teleop" --config "$here/config/probe.yaml" --lcm-url "$url" --joystick /dev/input/nonexistent 2>&1); rc=$?
check "--joystick with a missing device: exit 2, names it" bash -c "[ $rc = 2 ] && grep -q '/dev/input/nonexistent: cannot open' <<<'$out'"

# the gamepad: struct input_event { struct timeval; u16 type, code; s32 value } into a FIFO
mkfifo "$w/js"
python3 - "$w/js" > "$w/js.out" <<'PY' &
import os, struct, sys, time
fd = os.open(sys.argv[1], os.O_RDWR)   # does not wait for the reader
ev = lambda t, c, v: os.write(fd, struct.pack("llHHi", 0, 0, t, c, v))
time.sleep(2.0)                        # rig-teleop has the robot's orientation by then
ev(1, 0x130, 1); ev(1, 0x130, 0); ev(0, 0, 0)    # BTN_SOUTH press, release: engage
time.sleep(0.5)
ev(3, 0x00, 32767); ev(0, 0, 0)        # ABS_X full right
time.sleep(1.0)
ev(3, 0x00, 0); ev(0, 0, 0)            # centred
time.sleep(2.5)
print("done")
os.close(fd)
PY
writer=$!
"${teleop[@]}" --joystick "$w/js" > "$w/js-teleop.out" 2>&1 &
jst=$!
wait $writer
sleep 0.3
kill $jst 2>/dev/null; wait $jst
kill $rig; wait $rig
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_PROBE_TARGET > "$w/targets.csv"
"$bin/rig-logcsv" "$w/run/log.lcm" RIG_STATE > "$w/states.csv"
check "joystick: 1 s of full X turns psi by 10 deg (max_rate 10 deg/s) +- 0.5 deg, engaged; the arm follows within 0.5 deg" \
  python3 - "$w" <<'PY'
import csv, math, sys
w = sys.argv[1]
t = list(csv.DictReader(open(f"{w}/targets.csv")))
seq0 = [i for i, r in enumerate(t) if r["seq"] == "0"]   # the joystick stream is the last one started
js = t[seq0[-1]:]
psi = [math.degrees(float(r["psi"])) for r in js]
turned = psi[-1] - psi[0]
s = list(csv.DictReader(open(f"{w}/states.csv")))[-1]
robot = math.degrees(float(s["aux0"]))
print(f"# joystick stream: {len(js)} targets, psi {psi[0]:.2f} -> {psi[-1]:.2f} deg (turned {turned:.2f}), engage {js[-1]['engage']}; robot psi {robot:.2f} deg")
sys.exit(not (abs(turned - 10) < 0.5 and js[-1]["engage"] == "1" and abs(robot - psi[-1]) < 0.5))
PY
# the plant dies under a live stream (issue 12, D4): the teleop says so within the state timeout
# (0.5 s here) and 100 ms, holds (streams nothing) and does not end
bash "$here/scripts/launch.sh" probe --no-teleop --no-logger --lcm-url "$url" --duration 30 --out "$w/run2" "${sets[@]}" &
rig=$!
for _ in $(seq 100); do grep -q ": ready on" "$w/run2/plant.log" 2>/dev/null && break; sleep 0.1; done
mkfifo "$w/js2"
exec {js2}<>"$w/js2"   # a gamepad that sends nothing
"${teleop[@]}" --joystick "$w/js2" 2> >(while IFS= read -r l; do echo "${EPOCHREALTIME/./} $l"; done > "$w/js2.err") &
jst=$!
sleep 1.5
t_kill=${EPOCHREALTIME/./}
kill -KILL "$(pgrep -P $rig -x rig-plant)"
sleep 1
kill -0 $jst 2>/dev/null; alive=$?
kill $jst 2>/dev/null; wait $jst
exec {js2}>&-
said=$(awk -v t="$t_kill" '/no state from the plant/ { print ($1 - t) / 1000; exit }' "$w/js2.err")
echo "# live teleop: said ${said:-nothing} ms after the plant's death: $(grep -o 'no state.*' "$w/js2.err")"
check "joystick, the plant dies: said on stderr within the timeout and 100 ms, the teleop holds (it does not end)" \
  bash -c "[ -n '$said' ] && [ $alive = 0 ] && awk 'BEGIN { exit !($said >= 500 && $said <= 600) }'"
wait $rig
finish
