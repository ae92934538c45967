#!/usr/bin/env bash
# Plays a run's log with lcm-logplayer onto an isolated LCM bus (a private port, ttl=0), a
# channel subset only; optionally into the controller in shadow mode, whose answers it compares
# with the recorded commands, and/or into the strain-gauge overlay.
#
#   scripts/replay.sh LOGDIR|LOG [--channels REGEX] [--lcm-url URL] [--speed S] [--out DIR]
#                     [--states STATES.lcm] [--all-states] [--shadow --config RIG.yaml [--set KEY=VALUE]...
#                     [--tolerance X]] [--overlay VIDEO [rig-overlay option]...]
# LOGDIR is a scripts/launch.sh folder: its log.lcm, with the states the logger missed put back
# from the plant's own states.lcm (lockstep runs) by rig-logmerge; a real-time log is played
# with only the states its controller took (not --all-states). --shadow: the controller of
# --config (repeat the run's --set; a launch.sh folder's run.args gives both) answers the replayed states on SHADOW_RIG_COMMAND; prints
# "replay: N commands compared, largest difference X (joint J, state seq S)" and exits 0 iff
# X <= --tolerance (default 0), no mode differs and every replayed state was answered.
# --overlay (last: the rest goes to rig-overlay, with --config) draws the replayed gauges on VIDEO.
# Files (the played log, shadow.lcm, the processes' logs) go to --out (default a temporary
# folder, removed after a success). Exit: 0 ok, 1 a difference or a failure, 2 bad usage or input.
# docs/replay.md says what a replay reproduces and why.
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
bin=${HILRIG_BIN:-$here/build/bin}
# shellcheck source=rig-lib.sh
source "$here/scripts/rig-lib.sh"

usage() { sed -n '2,18s/^# \{0,1\}//p' "$0"; exit "${1:-2}"; }
fail() { echo "replay: $*" >&2; exit 2; }
[ $# -ge 1 ] || usage 2
case "$1" in -h|--help) usage 0 ;; esac
input=$1; shift

url="udpm://239.255.76.67:7680?ttl=0" channels= speed=1 out= states= shadow=0 config= tolerance=0 all_states=0
sets=() overlay=()
while [ $# -gt 0 ]; do
  case "$1" in
    --channels|--lcm-url|--speed|--out|--states|--config|--set|--tolerance)
      [ $# -ge 2 ] || fail "$1 needs a value" ;;
  esac
  case "$1" in
    --channels) channels=$2; shift ;;
    --lcm-url) url=$2; shift ;;
    --speed) speed=$2; shift ;;
    --out) out=$2; shift ;;
    --states) states=$2; shift ;;
    --shadow) shadow=1 ;;
    --all-states) all_states=1 ;;
    --config) config=$2; shift ;;
    --set) sets+=(--set "$2"); shift ;;
    --tolerance) tolerance=$2; shift ;;
    --overlay) shift; [ $# -ge 1 ] || fail "--overlay needs a VIDEO"; overlay=(--video "$@"); break ;;
    -h|--help) usage 0 ;;
    *) echo "replay: unknown option '$1'" >&2; usage 2 ;;
  esac
  shift
done
number='^[0-9]*\.?[0-9]+([eE][-+]?[0-9]+)?$'
[[ $speed =~ $number ]] && awk -v s="$speed" 'BEGIN { exit !(s > 0) }' || fail "--speed $speed: not a positive number"
[[ $tolerance =~ $number ]] || fail "--tolerance $tolerance: not a number >= 0"
case "$url" in udpm://*) ;; *) fail "--lcm-url $url: the replay needs a udpm:// bus" ;; esac
[ $shadow = 0 ] && [ ${#sets[@]} -gt 0 ] && [ ${#overlay[@]} = 0 ] && fail "--set goes with --shadow or --overlay"
# a scripts/launch.sh folder says what its processes were given: its config, --set, --scenario
if [ -z "$config" ] && [ -d "$input" ] && [ -f "$input/run.args" ]; then
  mapfile -t given < "$input/run.args"
  for ((i = 0; i + 1 < ${#given[@]}; i++)); do
    case ${given[$i]} in
      --config) config=${given[$((i + 1))]}; i=$((i + 1)) ;;
      --set|--scenario) sets+=("${given[$i]}" "${given[$((i + 1))]}"); i=$((i + 1)) ;;
    esac
  done
fi
if [ $shadow = 1 ] || [ ${#overlay[@]} -gt 0 ]; then
  [ -n "$config" ] || fail "--shadow and --overlay need the run's --config RIG.yaml (a run folder's run.args gives it)"
  [ -f "$config" ] || config=$here/config/$config.yaml
  [ -f "$config" ] || fail "--config: no rig config '$config'"
fi

# The log, and in a run folder the plant's own lossless record of the states beside it.
if [ -d "$input" ]; then
  log=$input/log.lcm
  [ -z "$states" ] && [ -f "$input/states.lcm" ] && states=$input/states.lcm
else
  log=$input
fi
[ -e "$log" ] || fail "$log: no such log"
[ -z "$states" ] || [ -f "$states" ] || fail "--states $states: no such file"

prefix=
if [ -n "$config" ]; then
  prefix=$("$bin/rig-controller" --config "$config" "${sets[@]}" --print-config | sed -n 's/^rig\.channel_prefix = //p') ||
    exit 2   # rig-controller said what is wrong with the config
fi
# A readable LCM log with states in it, every one of which decodes (rig-logcsv names the file,
# the event and what is wrong; a tool that died says nothing, so its status is the reason).
states_err=${TMPDIR:-/tmp}/replay.$$.err states_csv=${TMPDIR:-/tmp}/replay.$$.csv
"$bin/rig-logcsv" "$log" RIG_STATE --prefix "$prefix" >"$states_csv" 2>"$states_err"
states_rc=$?
first_state=$(sed -n 2p "$states_csv")
if [ $states_rc != 0 ] || [ -z "$first_state" ]; then
  reason=$(grep -v 'damaged at byte' "$states_err" | head -1)
  [ -n "$reason" ] || reason=$(head -1 "$states_err")
  if [ -z "$reason" ]; then
    reason="rig-logcsv exited with status $states_rc"
    [ $states_rc -gt 128 ] && reason="rig-logcsv died of signal $((states_rc - 128))"
    [ $states_rc = 0 ] && reason="no RIG_STATE in it"
  fi
  echo "replay: $log: not a log of a run: $reason" >&2
  rm -f "$states_err" "$states_csv"; exit 2
fi
rm -f "$states_err" "$states_csv"
# Lockstep states carry sim time from 0, real-time ones wall-clock time since 1970.
lockstep=()
[ "${first_state%%,*}" -lt 1000000000000 ] && lockstep=(--lockstep)

keep=1
[ -n "$out" ] || { out=$(mktemp -d "${TMPDIR:-/tmp}/replay.XXXXXX"); keep=0; }
mkdir -p "$out" || fail "--out $out: cannot create"
rm -f "$out/replay.lcm" "$out/shadow.lcm" "$out"/{controller,logger,overlay,logplayer,logmerge}.log

# In real time the run's controller skipped a state when it was late; the shadow gets the
# states it took (--all-states: every state in the log). docs/replay.md
merge=()
[ -n "$states" ] && merge+=(--states "$states")
[ ${#lockstep[@]} = 0 ] && [ $all_states = 0 ] && merge+=(--answered-only)
played=$log
if [ ${#merge[@]} -gt 0 ]; then
  "$bin/rig-logmerge" "$log" "$out/replay.lcm" "${merge[@]}" --prefix "$prefix" 2>"$out/logmerge.log" ||
    { sed 's/^/replay: /' "$out/logmerge.log" >&2; exit 2; }
  sed 's/^rig-logmerge: /replay: /' "$out/logmerge.log" >&2
  played=$out/replay.lcm
fi

# The logger can lose targets too, and nothing else has them: say so, the states that needed them
# cannot be answered as the run did (in lockstep the shadow waits for them, as the run did).
lost=$("$bin/rig-logcsv" "$played" RIG_JOINT_TARGET --prefix "$prefix" 2>/dev/null |
       awk -F, 'NR > 2 && $2 > p + 1 { g += $2 - p - 1 } { p = $2 } END { print g + 0 }')
[ "$lost" -gt 0 ] && echo "replay: $log misses $lost joint targets (gaps in their seq: the run's logger lost them)" >&2

# What to play: the controller's inputs for a shadow, the states for an overlay, else every
# channel of the rig (not LCM's own self-test messages).
if [ -z "$channels" ]; then
  channels="^${prefix}RIG_"
  [ ${#overlay[@]} -gt 0 ] && channels="^${prefix}RIG_STATE\$"
  [ $shadow = 1 ] && channels="^${prefix}(RIG_STATE|RIG_JOINT_TARGET|RIG_PROBE_TARGET|RIG_OPERATOR)\$"
fi

# The receivers get a large socket buffer: the player does not wait for anyone.
case "$url" in *\?*) rx_url="$url&recv_buf_size=4194304" ;; *) rx_url="$url?recv_buf_size=4194304" ;; esac

names=() pids=()
start() {   # start NAME CMD...: in the background, output to $out/NAME.log
  local name=$1; shift
  "$@" >"$out/$name.log" 2>&1 &
  names+=("$name"); pids+=($!)
}
stop() {    # stop PID: SIGTERM, then its status
  kill -TERM "$1" 2>/dev/null; wait "$1" 2>/dev/null
}
cleanup() {   # on exit: no process left behind; a temporary folder kept only after a failure
  local rc=$? p
  for p in "${pids[@]}"; do kill -TERM "$p" 2>/dev/null; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null; done
  if [ $keep = 1 ]; then echo "replay: files in $out" >&2
  elif [ $rc = 0 ]; then rm -rf "$out"
  else echo "replay: files kept in $out" >&2
  fi
}
trap cleanup EXIT
trap 'exit 1' INT TERM
started_fail() { echo "replay: $1 did not start; its output ($out/$1.log):" >&2; sed 's/^/  /' "$out/$1.log" >&2; exit 1; }

if [ $shadow = 1 ]; then
  # as scripts/launch.sh does: a logger that loses nothing runs before others when allowed
  prio=(); chrt -f 20 true 2>/dev/null && prio=(chrt -f 20)
  start logger "${prio[@]}" lcm-logger --lcm-url="$rx_url" --channel="^${prefix}SHADOW_RIG_(COMMAND|STATUS)\$" --quiet --force "$out/shadow.lcm"
  logger=${pids[-1]}
  bus_listening "$url" "$logger" || started_fail logger
  start controller "$bin/rig-controller" --config "$config" "${sets[@]}" --lcm-url "$rx_url" "${lockstep[@]}" --shadow
  controller=${pids[-1]}
  for ((i = 0; i < 200; i++)); do
    grep -q ": ready on" "$out/controller.log" 2>/dev/null && break
    kill -0 "$controller" 2>/dev/null || started_fail controller
    sleep 0.05
  done
  grep -q ": ready on" "$out/controller.log" || started_fail controller
fi
if [ ${#overlay[@]} -gt 0 ]; then
  start overlay "$bin/rig-overlay" --config "$config" "${sets[@]}" --lcm-url "$rx_url" "${overlay[@]}"
  overlay_pid=${pids[-1]}
  bus_listening "$url" "$overlay_pid" || started_fail overlay
fi

echo "replay: playing $played (${lockstep:+lockstep, }channels $channels) on $url at speed $speed" >&2
lcm-logplayer "$played" -l "$url" -e "$channels" -s "$speed" >"$out/logplayer.log" 2>&1
rc=$?
[ $rc = 0 ] || { echo "replay: lcm-logplayer failed ($rc): $(tail -n 3 "$out/logplayer.log")" >&2; exit 1; }

status=0
if [ ${#overlay[@]} -gt 0 ]; then   # the overlay ends with its video
  wait "$overlay_pid"; orc=$?
  tail -n 1 "$out/overlay.log" | sed 's/^/replay: /' >&2
  [ $orc = 0 ] || { echo "replay: rig-overlay failed ($orc); see $out/overlay.log" >&2; status=1; }
fi
[ $shadow = 1 ] || exit $status

# Let the shadow answer what is queued, then stop it, and the logger once it has written all.
file_settled "$out/shadow.lcm"
stop "$controller"
file_settled "$out/shadow.lcm"
stop "$logger"
published=$(sed -n 's/^rig-controller: shadow: \([0-9]*\) commands.*/\1/p' "$out/controller.log")
[ -n "$published" ] || { echo "replay: the shadow controller did not end cleanly; see $out/controller.log" >&2; exit 1; }
"$bin/rig-logcsv" "$log" RIG_COMMAND --prefix "$prefix" >"$out/recorded.csv" || exit 1
"$bin/rig-logcsv" "$out/shadow.lcm" RIG_COMMAND --prefix "${prefix}SHADOW_" >"$out/shadow.csv" 2>/dev/null ||
  { echo "replay: the shadow controller published no command ($out/controller.log)" >&2; exit 1; }
"$bin/rig-logcsv" "$played" RIG_STATE --prefix "$prefix" | cut -d, -f2 >"$out/played_seq.csv" || exit 1

# Each recorded command against the shadow's answer to the same state (the first of each: a
# lockstep resend is answered with the same bytes). Values are %.17g, so equal text = same bits.
awk -F, -v tol="$tolerance" -v published="$published" -v played="$played" '
  FILENAME == ARGV[1] { if (FNR > 1) replayed[$1] = 1; next }
  FILENAME == ARGV[2] { if (FNR > 1 && !($3 in shadow)) { shadow[$3] = $0; shadows++ } next }
  FNR == 1 { for (i = 5; i <= NF; i++) { joint[i] = $i; sub(/\.value$/, "", joint[i]) } next }
  $3 in seen { next }
  { seen[$3] = 1; recorded++ }
  !($3 in shadow) { if ($3 in replayed) unanswered++; else unplayed++; if (first_missing == "") first_missing = $3; next }
  {
    if (!compared++) first_compared = $3
    matched[$3] = 1
    n = split(shadow[$3], s, ",")
    if (s[4] != $4) { if (!modes++) mode_at = sprintf("state seq %s: recorded mode %s, shadow %s", $3, $4, s[4]); next }
    same = (s[1] == $1)
    for (i = 5; i <= NF; i++) {
      if (s[i] == $i) continue
      same = 0
      d = (s[i] ~ /nan/ || $i ~ /nan/) ? "inf" : (s[i] - $i < 0 ? $i - s[i] : s[i] - $i)
      if (d == "inf" || (worst != "inf" && d > worst + 0)) { worst = d; worst_joint = joint[i]; worst_seq = $3 }
    }
    identical += same
  }
  END {
    if (worst == "") { worst = 0; worst_joint = joint[5]; worst_seq = first_compared }
    printf "replay: %d commands compared, largest difference %.6g (joint %s, state seq %s); %d bit-identical\n",
           compared, worst == "inf" ? "inf" : worst, worst_joint, worst_seq, identical
    if (modes) printf "replay: %d commands in another mode (first at %s)\n", modes, mode_at
    missing = unplayed + unanswered
    if (missing) {
      lost = published - shadows   # answered, but not in the shadow log
      if (lost > unanswered) lost = unanswered
      if (lost < 0) lost = 0
      printf "replay: %d recorded commands had no shadow counterpart (first at state seq %s):", missing, first_missing
      if (unplayed) printf " %d answer states not in %s (the logger dropped them; a lockstep run folder puts them back from states.lcm);", unplayed, played
      if (lost) printf " %d were answered but the shadow logger missed them;", lost
      if (unanswered - lost) printf " %d states were played but not answered (see controller.log: a promised target that never came, or states arriving faster than it answers);", unanswered - lost
      printf "\n"
    }
    extra = 0
    for (k in shadow) if (!(k in matched) && !(k in seen)) extra++
    if (extra) printf "replay: %d shadow commands have no recorded counterpart (the run'\''s logger missed them, or in real time its controller skipped those states)\n", extra
    bad = compared == 0 || modes > 0 || unanswered > 0 || worst == "inf" || worst > tol + 0
    exit bad
  }' "$out/played_seq.csv" "$out/shadow.csv" "$out/recorded.csv"
[ $? = 0 ] && exit $status
exit 1
