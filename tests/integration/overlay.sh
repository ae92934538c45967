#!/usr/bin/env bash
# The strain-gauge video overlay on a rendered flexarm run (scripts/flexarm-video.sh: lockstep, a
# 1 rad hub step ramped over 1 s). The "true" arm has 4 modes; the overlay's estimator is the
# shipped rig file's 3-mode fit to 4 gauges, so its tip is an estimate, not a copy. rig-render
# draws the beam from the q_f the model publishes in RIG_STATE.aux.
#  - the overlay's tip (gauges only) vs the rendered true tip (rig-render's sidecar): within 3 px
#    in >= 95 % of frames; shifted by one frame (33 ms) the same check fails (it can fail);
#  - the same from a real-time run (lcm-logger's log.lcm, ticks missed on a loaded machine), and
#    there the rendered tip deflection is the plant's own logged v(L) at the frame's time;
#  - a video starting 200 ms into the log: --auto-offset finds 200 ms within one frame;
#  - the annotated video, read back with ffprobe/ffmpeg (not OpenCV): frame count, size, the
#    magenta tip disk at the true tip pixel, gauge 1's bar in the colour its logged strain gives;
#  - rig-render refuses a log of another number of modes, of other mode shapes, and one from
#    before the flexarm published q_f (each: its message, exit 1, no output file);
#  - unreadable video, a log without gauge data, times that do not overlap: the message, exit 1,
#    and no output file left;
#  - tools/plot/rig-plot.py writes its five PNGs.
source "$(dirname "$0")/common.bash"
w=$(workdir overlay)
url=$(bus_url 7740)
cfg=$here/config/flexarm.yaml
truth=(--set model.modes=4)
for tool in ffprobe ffmpeg; do command -v $tool >/dev/null || { skip "overlay" "$tool not installed"; finish; }; done

bash "$here/scripts/flexarm-video.sh" "$w/demo" --lcm-url "$url" --duration 3 --size 320x320 --snapshot 0.6 "${truth[@]}" \
  > "$w/demo.txt" || notok "scripts/flexarm-video.sh"
echo "# $(cat "$w/demo.txt")"
d=$w/demo
tip_check() {   # tip_check TIPS LO HI [DIR]: LO <= % of frames with the overlay tip within 3 px of DIR's true one <= HI
  python3 - "${4:-$d}/arm.avi.csv" "$1" "$2" "$3" <<'PY'
import csv, math, sys
true = {r["frame"]: r for r in csv.DictReader(open(sys.argv[1]))}
est = [r for r in csv.DictReader(open(sys.argv[2])) if r["tip_u"]]
err = [math.hypot(float(r["tip_u"]) - float(true[r["frame"]]["tip_u"]), float(r["tip_v"]) - float(true[r["frame"]]["tip_v"]))
       for r in est]
pct = 100 * sum(e <= 3 for e in err) / len(true)
print(f"# {len(err)} of {len(true)} frames: {pct:.1f} % within 3 px of the true tip, max error {max(err):.2f} px")
sys.exit(not float(sys.argv[3]) <= pct <= float(sys.argv[4]))
PY
}
check "overlay tip (gauges only) within 3 px of the rendered true tip in >= 95 % of frames" tip_check "$d/tips.csv" 95 100
"$bin/rig-overlay" --config "$cfg" --video "$d/arm.avi" --log "$d/run/states.lcm" --mapping "$d/arm.avi.mapping.yaml" \
  --offset-ms 33.3 --tips "$w/tips-late.csv" 2>/dev/null
check "... and with the log one frame (33 ms) late, < 95 % (the check can fail)" tip_check "$w/tips-late.csv" 0 94.9

# a video that starts 200 ms into the log
"$bin/rig-render" --config "$cfg" "${truth[@]}" --log "$d/run/states.lcm" --out "$w/late.avi" --size 320x320 --start-ms 200 2>/dev/null
"$bin/rig-overlay" --config "$cfg" --video "$w/late.avi" --log "$d/run/states.lcm" --mapping "$w/late.avi.mapping.yaml" \
  --auto-offset --tips "$w/tips-auto.csv" 2> "$w/auto.txt"
found=$(sed -n 's/.*auto offset: .*: \([-+0-9.]*\) ms.*/\1/p' "$w/auto.txt")
echo "# $(head -1 "$w/auto.txt")"
check "auto offset ${found:-?} ms = 200 ms within one frame (33.3 ms)" \
  python3 -c "import sys; sys.exit(not abs(float('${found:-nan}') - 200) < 1000 / 30)"

# the annotated video, read back with ffmpeg
read -r vw vh vn < <(ffprobe -v error -count_frames -select_streams v:0 -show_entries stream=width,height,nb_read_frames \
  -of csv=p=0 "$d/annotated.avi" | tr ',' ' ')
echo "# annotated.avi: ${vw}x${vh}, $vn frames"
check "annotated video: 91 frames of 620x330 (320x320 + the 300 px panel, padded to 330 rows)" \
  test "$vw x $vh x $vn" = "620 x 330 x 91"
"$bin/rig-logcsv" "$d/run/states.lcm" RIG_STATE > "$w/states.csv"
check "pixels: the magenta tip disk at the true tip (frame 45), gauge 1's bar in its level's colour" \
  python3 - "$d" "$w/states.csv" <<'PY'
import csv, subprocess, sys
d, states = sys.argv[1], list(csv.DictReader(open(sys.argv[2])))
W, H = 620, 330
def frame(n):
    raw = subprocess.run(["ffmpeg", "-v", "error", "-i", f"{d}/annotated.avi", "-vf", f"select=eq(n\\,{n})", "-vframes", "1",
                          "-f", "rawvideo", "-pix_fmt", "bgr24", "-"], capture_output=True, check=True).stdout
    assert len(raw) == W * H * 3, len(raw)
    return lambda u, v: tuple(raw[3 * (v * W + u):3 * (v * W + u) + 3])
true = list(csv.DictReader(open(f"{d}/arm.avi.csv")))
ok = True
u, v = round(float(true[45]["tip_u"])), round(float(true[45]["tip_v"]))
b, g, r = frame(45)(u, v)
magenta = b > 170 and r > 170 and g < 110
print(f"# frame 45: true tip pixel ({u}, {v}) is BGR ({b}, {g}, {r}): {'magenta' if magenta else 'NOT magenta'}")
ok &= magenta
# gauge 1's bar: panel x 320, zero at +140, 80 px = range 1000 ue, rows 112..124
def strain1(t):   # the log's gauge 1 at log time t, linear between states
    for a, c in zip(states, states[1:]):
        ta, tc = int(a["utime"]) * 1e-6, int(c["utime"]) * 1e-6
        if ta <= t <= tc:
            return (float(a["strain0"]) + (t - ta) / (tc - ta) * (float(c["strain0"]) - float(a["strain0"]))) * 1e6
levels = {"green": (60, 180, 60), "amber": (0, 170, 255), "red": (40, 40, 230)}
def level(ue):
    return "green" if abs(ue) < 500 else "amber" if abs(ue) < 800 else "red"
# one frame per level the run reaches, whose bar reaches well past the probed pixel (6 px = 75 ue)
# and whose strain is 30 ue away from a level's edge
picked = {}
for n in range(len(true)):
    ue = strain1(n / 30)
    if abs(ue) > 150 and min(abs(abs(ue) - 500), abs(abs(ue) - 800)) > 30:
        picked.setdefault(level(ue), (n, ue))
ok &= len(picked) >= 2
for want, (n, ue) in sorted(picked.items()):
    px = frame(n)(320 + 140 + (6 if ue > 0 else -6), 118)
    near = min(levels, key=lambda k: sum((p - q) ** 2 for p, q in zip(px, levels[k])))
    print(f"# frame {n}: gauge 1 {ue:+.0f} ue: bar pixel BGR {px} looks {near}, expected {want}")
    ok &= near == want
sys.exit(not ok)
PY

# a real-time run: rendered from lcm-logger's log, not the plant's own lockstep record
rt=$w/rt
bash "$here/scripts/flexarm-video.sh" "$rt" --real-time --lcm-url "$(bus_url 7741)" --duration 3 --size 320x320 \
  "${truth[@]}" > "$w/rt.txt" || notok "scripts/flexarm-video.sh --real-time"
echo "# $(cat "$w/rt.txt")"
echo "# real time: $(python3 -c "import json; d = json.load(open('$rt/run/plant.json')); print(f\"the plant published {d['states'] - d['missed']} states, missed {d['missed']} ticks, lateness p99 {d['lateness']['p99']} us\")")"
check "real time: overlay tip within 3 px of the rendered true tip in >= 95 % of frames" tip_check "$rt/tips.csv" 95 100 "$rt"
"$bin/rig-logcsv" "$rt/run/log.lcm" RIG_STATE > "$w/rt-states.csv"
check "real time: the rendered tip deflection is the logged v(L) (aux0) at each frame's time, to 1e-9 m" \
  python3 - "$rt/arm.avi.csv" "$w/rt-states.csv" <<'PY'
import bisect, csv, sys
frames, states = list(csv.DictReader(open(sys.argv[1]))), list(csv.DictReader(open(sys.argv[2])))
seen, t, v = set(), [], []
for s in states:                         # each state once, as the tools read them
    if s["seq"] in seen: continue
    seen.add(s["seq"]); t.append(int(s["utime"])); v.append(float(s["aux0"]))
t = [(x - t[0]) * 1e-6 for x in t]
err = 0
for f in frames:
    tl = int(f["frame"]) / 30
    b = min(max(bisect.bisect_left(t, tl), 1), len(t) - 1)
    w = (tl - t[b - 1]) / (t[b] - t[b - 1])
    err = max(err, abs(v[b - 1] + w * (v[b] - v[b - 1]) - float(f["tip_deflection"])))
print(f"# {len(frames)} frames, {len(t)} states: largest difference {err:.2e} m")
sys.exit(not err <= 1e-9)
PY

# rig-render refuses a log whose q_f it cannot draw with the model it is given
python3 - "$d/run/states.lcm" "$w/old.lcm" "$here/build/gen/python" <<'PY'
import struct, sys   # the run's states as a log from before q_f: aux = tip_deflection, tip_velocity
sys.path.insert(0, sys.argv[3])
from rig.state_t import state_t
blob, out, at = open(sys.argv[1], "rb").read(), open(sys.argv[2], "wb"), 0
while at + 28 <= len(blob):
    sync, num, utime, clen, dlen = struct.unpack_from(">IqqII", blob, at)
    channel, data = blob[at + 28:at + 28 + clen], blob[at + 28 + clen:at + 28 + clen + dlen]
    if channel == b"RIG_STATE":
        s = state_t.decode(data)
        s.num_aux, s.aux = 2, s.aux[:2]
        data = s.encode()
    out.write(struct.pack(">IqqII", sync, num, utime, clen, len(data)) + channel + data)
    at += 28 + clen + dlen
PY
render_refuses() {   # render_refuses WHAT MESSAGE LOG ARGS...: the message, exit 1, no output file
  local what=$1 msg=$2 log=$3; shift 3
  rm -rf "$w/refused"; mkdir -p "$w/refused"
  "$bin/rig-render" --config "$cfg" "$@" --log "$log" --out "$w/refused/arm.avi" --size 320x320 2> "$w/refused.txt"
  local rc=$?
  echo "# $what: exit $rc: $(cut -c1-200 "$w/refused.txt")"
  if [ $rc = 1 ] && [ "$(wc -l < "$w/refused.txt")" = 1 ] && grep -qF "$msg" "$w/refused.txt" && [ -z "$(ls -A "$w/refused")" ]
  then ok "rig-render refuses $what: its error, exit 1, no output file"; else notok "rig-render refuses $what: its error, exit 1, no output file"; fi
}
render_refuses "the 4-mode log with the 3-mode model" "modal coordinates after tip_deflection" "$d/run/states.lcm"
render_refuses "the 4-mode log with other mode shapes (model.shapes=cf)" "mode shapes give" "$d/run/states.lcm" \
  "${truth[@]}" --set model.shapes=cf
render_refuses "a log from before q_f was published" "no modal coordinates" "$w/old.lcm" "${truth[@]}"
check "... while the log it was rewritten from, with its q_f, renders (exit 0)" \
  "$bin/rig-render" --config "$cfg" "${truth[@]}" --log "$d/run/states.lcm" --out "$w/again.avi" --size 320x320 \
  --duration 0.1 2>/dev/null

# bad inputs: message, exit 1, nothing written
echo "not a video" > "$w/bad.avi"
python3 - "$d/run/log.lcm" "$w/no-gauges.lcm" <<'PY'
import struct, sys   # the run's log without its RIG_STATE events
blob, out, at = open(sys.argv[1], "rb").read(), open(sys.argv[2], "wb"), 0
while at + 28 <= len(blob):
    _, _, _, clen, dlen = struct.unpack_from(">IqqII", blob, at)
    end = at + 28 + clen + dlen
    if blob[at + 28:at + 28 + clen] != b"RIG_STATE":
        out.write(blob[at:end])
    at = end
PY
bad_case() {   # bad_case WHAT MESSAGE ARGS...
  local what=$1 msg=$2; shift 2
  rm -rf "$w/bad-out"; mkdir -p "$w/bad-out"
  "$bin/rig-overlay" --config "$cfg" --mapping "$d/arm.avi.mapping.yaml" --out "$w/bad-out/o.avi" --snapshot "${snap:-1}" \
    --png "$w/bad-out/o.png" --tips "$w/bad-out/o.csv" "$@" > /dev/null 2> "$w/bad.txt"
  local rc=$?
  echo "# $what: exit $rc: $(head -1 "$w/bad.txt")"
  if [ $rc = 1 ] && [ "$(wc -l < "$w/bad.txt")" = 1 ] && grep -qF "$msg" "$w/bad.txt" && [ -z "$(ls -A "$w/bad-out")" ]
  then ok "$what: its error, exit 1, no output file"; else notok "$what: its error, exit 1, no output file"; fi
}
bad_case "unreadable video" "cannot read it as a video" --video "$w/bad.avi" --log "$d/run/states.lcm"
bad_case "missing video" "cannot read it as a video" --video "$w/missing.avi" --log "$d/run/states.lcm"
bad_case "log without gauge data" "no strain-gauge data" --video "$d/arm.avi" --log "$w/no-gauges.lcm"
bad_case "time ranges that do not overlap" "do not overlap in time" --video "$d/arm.avi" --log "$d/run/states.lcm" --offset-ms 5000
snap=9 bad_case "snapshot after the video's end" "after the video's last frame" --video "$d/arm.avi" --log "$d/run/states.lcm"

check "the snapshot PNG and the five plots exist and are PNG files" python3 - "$d" <<'PY'
import sys
d = sys.argv[1]
files = [f"{d}/snapshot.png"] + [f"{d}/plots/{n}.png" for n in ("tracking", "actuation", "strain", "force", "timing")]
good = [f for f in files if open(f, "rb").read(8) == b"\x89PNG\r\n\x1a\n"]
print(f"# {len(good)} of {len(files)} PNG files")
sys.exit(len(good) != len(files))
PY
finish
