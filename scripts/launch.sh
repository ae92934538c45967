#!/usr/bin/env bash
# Runs one rig: lcm-logger, controller, teleop, then the plant (the clock) last, once the others
# are listening (teleop only when there is a script to stream). Stops everything on Ctrl-C /
# SIGTERM or when the plant ends, by PID; reports every child that failed and exits non-zero if
# one did.
#
#   scripts/launch.sh RIG [--lockstep] [--rt] [--out DIR] [--lcm-url URL] [--duration S]
#                         [--set KEY=VALUE]... [--scenario FILE.yaml] [--no-teleop] [--no-logger]
#                         [--restart controller] [--record-dir DIR]
#                         [--only plant|controller|teleop|logger]
# RIG is a name in config/ (probe) or a path to a YAML file. --only PART: that part alone, here
# (a rig across hosts: one part a host, the same rig file and options everywhere; docs/multihost.md).
# Logs go to DIR (default
# build/run/RIG, or ./hilrig-run/RIG when installed): log.lcm, one NAME.log per process, and
# plant.json / controller.json (timing, and the plant's digest of every state it published),
# and in lockstep states.lcm: every state, written by the plant itself. Each process also records
# what it publishes (--record; lib/core/record.h) into DIR/records (or --record-dir DIR):
# plant.lcm (real time; lockstep: states.lcm), controller.lcm (controller.N.lcm after a
# restart), teleop.lcm; at the end they are merged with lcm-logger's log (kept as bus.lcm) into
# log.lcm, with record.json (rig-logmerge --records). --restart controller: a
# controller that crashes is started again, disabled whatever controller.start_enabled says (it
# waits for the operator's enable; the plant holds zero until then).
#
# --only PART starts PART alone, with the files launch.sh writes for it (PART.log; plant.json and
# its record, states.lcm in lockstep; controller.json and records/controller.lcm; records/teleop.lcm;
# the logger's log.lcm and logger.log), and leaves every other part's files in DIR alone; it merges
# nothing (the other records are on the other hosts). Each process waits for its peers on the bus
# (--wait-peers: it says hello on RIG_HELLO until it has heard each, at most bus.peer_timeout_us, then
# exits 1 naming the URL and what it waited for), so the hosts can start in any order: the plant
# waits for the controller, and for teleop when the rig streams (teleop.script set and no
# --no-teleop); the controller for the plant; teleop for the controller and the plant. The logger
# waits for nobody. It stops on Ctrl-C / SIGTERM or when PART ends (the logger: on a signal).
set -u
# From a source tree (scripts/launch.sh) or installed (PREFIX/bin/rig-launch beside the binaries,
# rig files in PREFIX/share/hilrig/config).
self=$(cd "$(dirname "$0")" && pwd)
if [ -x "$self/../build/bin/rig-plant" ]; then
  bin=$self/../build/bin configs=$self/../config runs=$self/../build/run
else
  bin=$self configs=$self/../share/hilrig/config runs=$PWD/hilrig-run
fi
bin=${HILRIG_BIN:-$bin}
# shellcheck source=rig-lib.sh
source "$self/rig-lib.sh" 2>/dev/null || source "$self/../share/hilrig/rig-lib.sh" ||
  { echo "launch: rig-lib.sh not found beside $0" >&2; exit 1; }

usage() { sed -n '2,12s/^# \{0,1\}//p' "$0"; exit "${1:-2}"; }
[ $# -ge 1 ] || usage 2
case "$1" in -h|--help) usage 0 ;; esac
rig=$1; shift
config=$rig
[ -f "$config" ] || config=$configs/$rig.yaml
[ -f "$config" ] || { echo "launch: no rig config '$rig' (looked for $config)" >&2; exit 2; }
config=$(cd "$(dirname "$config")" && pwd)/$(basename "$config")   # absolute: run.args below
rig_name=$(basename "$config" .yaml)

out=$runs/$rig_name url=${LCM_DEFAULT_URL:-udpm://239.255.76.67:7667?ttl=0}
common=() teleop=1 logger=1 restart="" record_dir="" only="" only_given=0
while [ $# -gt 0 ]; do
  case "$1" in
    --lockstep|--rt) common+=("$1") ;;
    --out) out=$2; shift ;;
    --lcm-url) url=$2; shift ;;
    --duration) common+=(--set "plant.duration_s=$2"); shift ;;
    --set) common+=(--set "$2"); shift ;;
    --scenario) common+=(--scenario "$2"); shift ;;
    --no-teleop) teleop=0 ;;
    --no-logger) logger=0 ;;
    --restart)
      [ "${2:-}" = controller ] || { echo "launch: --restart: only 'controller' can be restarted (got '${2:-}')" >&2; exit 2; }
      restart=$2; shift ;;
    --record-dir) record_dir=$2; shift ;;
    --only) only=${2:-} only_given=1; [ $# -ge 2 ] && shift ;;
    -h|--help) usage 0 ;;
    *) echo "launch: unknown option '$1'" >&2; usage 2 ;;
  esac
  shift
done
if [ $only_given = 1 ]; then
  case "$only" in
    plant|controller|teleop|logger) ;;
    *) echo "launch: --only: '$only' is not a part of a rig (plant, controller, teleop or logger)" >&2; exit 2 ;;
  esac
  [ "$only" = teleop ] && [ $teleop = 0 ] &&
    { echo "launch: --only teleop with --no-teleop: nothing to run" >&2; exit 2; }
  [ "$only" = logger ] && [ $logger = 0 ] &&
    { echo "launch: --only logger with --no-logger: nothing to run" >&2; exit 2; }
  [ -n "$restart" ] && [ "$only" != controller ] &&
    { echo "launch: --restart controller with --only $only: the controller runs elsewhere" >&2; exit 2; }
fi
common+=(--config "$config" --lcm-url "$url")
mkdir -p "$out"
record_dir=${record_dir:-$out/records}
mkdir -p "$record_dir" || { echo "launch: --record-dir $record_dir: cannot create" >&2; exit 1; }
case "$only" in
  "")
    rm -f "$out"/*.log "$out/log.lcm" "$out/states.lcm"
    find "$record_dir" -maxdepth 1 -name '*.lcm' -type f -delete ;;   # a previous run's (a FIFO placed there is kept)
  # one part: its own files only (another part may run beside it with the same DIR)
  plant)
    rm -f "$out/plant.log" "$out/plant.json" "$out/states.lcm"
    find "$record_dir" -maxdepth 1 -name plant.lcm -type f -delete ;;
  controller)
    rm -f "$out/controller.log" "$out/controller.json"
    find "$record_dir" -maxdepth 1 -name 'controller*.lcm' -type f -delete ;;
  teleop) rm -f "$out/teleop.log"; find "$record_dir" -maxdepth 1 -name teleop.lcm -type f -delete ;;
  logger) rm -f "$out/logger.log" "$out/log.lcm" ;;
esac
# what the processes were given (one argument per line), so that a replay can take the same
# configuration (scripts/replay.sh RUN --shadow)
for ((i = 0; i < ${#common[@]}; i++)); do
  case ${common[$i]} in --lcm-url) i=$((i + 1)) ;; *) printf '%s\n' "${common[$i]}" ;; esac
done > "$out/run.args"

names=() pids=()
declare -A status   # exit status by pid, once reaped
start() {   # start NAME CMD...: in the background, output to $out/NAME.log
  local name=$1; shift
  "$@" >"$out/$name.log" 2>&1 &
  names+=("$name"); pids+=($!)
}
# The logger's output goes through a relay, not straight to its file: on a full disk that file is
# lost with the log (its reason with it), and lcm-logger goes on after a failed write that is not
# ENOSPC. The relay keeps logger.log as before, says each of its errors on our stderr as it comes,
# and ends with status 1 if there was one (issue 12, D12).
logger_relay() {   # logger_relay FILE < the logger's output
  local line bad=0
  while IFS= read -r line; do
    printf '%s\n' "$line" >> "$1" 2>/dev/null
    [ "$line" = "Logger exiting" ] && continue
    echo "launch: logger: $line" >&2
    bad=1
  done
  return $bad
}
stop_all() {
  local i
  for i in "${!pids[@]}"; do [ "${names[$i]}" = logger ] || kill -TERM "${pids[$i]}" 2>/dev/null; done
  for i in "${!pids[@]}"; do [ "${names[$i]}" = logger ] || wait "${pids[$i]}" 2>/dev/null; done
  # The logger last, once its file has stopped growing: on SIGTERM it drops what it has not
  # written yet (it flushes every 100 ms).
  for i in "${!pids[@]}"; do
    [ "${names[$i]}" = logger ] || continue
    file_settled "$out/log.lcm"
    kill -TERM "${pids[$i]}" 2>/dev/null; wait "${pids[$i]}" 2>/dev/null
  done
}
trap 'echo "launch: stopping" >&2; stopped=1' INT TERM
stopped=0

wait_ready() {   # wait_ready NAME [N]: until its log says "ready" more than N times (0), it dies, or 10 s pass
  local name=$1 before=${2:-0} i n
  for ((i = 0; i < 200; i++)); do
    n=$(grep -c ": ready on" "$out/$name.log" 2>/dev/null)
    [ "${n:-0}" -gt "$before" ] && return 0
    kill -0 "${pids[-1]}" 2>/dev/null || return 1
    sleep 0.05
  done
  return 1
}

# What runs here: everything, or --only's part, which then waits for its peers on the bus itself.
run_logger=$logger run_controller=1 run_teleop=$teleop run_plant=1
peers_controller=() peers_teleop=() peers_plant=()
if [ -n "$only" ]; then
  run_logger=0 run_controller=0 run_teleop=0 run_plant=0
  printf -v "run_$only" 1
  peers_controller=(--wait-peers plant) peers_teleop=(--wait-peers controller,plant)
  peers_plant=(--wait-peers controller)
  if [ "$only" = plant ] && [ $teleop = 1 ]; then   # the rig streams: its teleop.script, after --set and --scenario
    script=$("$bin/rig-controller" "${common[@]}" --print-config 2>/dev/null | sed -n 's/^teleop\.script = //p')
    [ -n "$script" ] && peers_plant=(--wait-peers controller,teleop)
  fi
fi

failed=0 streaming=0
# the rig's channels are its prefix + RIG_*: the logger takes those, not another rig's on the same bus
# (LCM anchors a subscription's regex at both ends)
prefix=$("$bin/rig-controller" "${common[@]}" --print-config 2>/dev/null | sed -n 's/^rig\.channel_prefix = //p')
if [ $run_logger = 1 ]; then
  # The logger must lose nothing: a lockstep run bursts states faster than a starved logger
  # reads them, so give its socket a large receive buffer (capped by net.core.rmem_max).
  log_url=$url
  case "$url" in udpm://*\?*) log_url="$url&recv_buf_size=4194304" ;; udpm://*) log_url="$url?recv_buf_size=4194304" ;; esac
  # ... and let it run before anything else on a loaded machine when the system allows it.
  prio=(); chrt -f 20 true 2>/dev/null && prio=(chrt -f 20)
  # a pipe held open at both ends here (a fifo opened read-write does not block), so that only
  # the logger holds its write end once we let go: the relay ends when the logger does
  relay_dir=$(mktemp -d) && mkfifo "$relay_dir/logger" && exec {relay_w}<>"$relay_dir/logger" {relay_r}<"$relay_dir/logger" ||
    { echo "launch: cannot make the logger's relay" >&2; exit 1; }
  rm -rf "$relay_dir"
  : > "$out/logger.log"
  logger_relay "$out/logger.log" <&$relay_r {relay_w}>&- & relay=$!
  "${prio[@]}" lcm-logger --lcm-url="$log_url" --channel="$(sed 's/[][\.*^$+?(){}|]/\\&/g' <<<"$prefix")RIG_.*" --quiet \
    --force "$out/log.lcm" >&$relay_w 2>&1 {relay_r}<&- &
  names+=(logger); pids+=($!)
  exec {relay_w}>&- {relay_r}<&-
  bus_listening "$url" "${pids[-1]}" || failed=1
fi
# Each part once the one before is listening ("ready on"); --only's part waits for its peers itself
# (up to bus.peer_timeout_us, which may be longer than wait_ready's 10 s)
if [ $run_controller = 1 ]; then
  start controller "$bin/rig-controller" "${common[@]}" --stats "$out/controller.json" \
    --record "$record_dir/controller.lcm" "${peers_controller[@]}"
  [ -n "$only" ] || wait_ready controller || failed=1
fi
if [ $run_teleop = 1 ] && [ $failed = 0 ]; then
  # --optional: a rig without a script (teleop.script empty, the shipped default of most rigs)
  # launches without a stream, driven by rig-operator or a live teleop; teleop says so and ends
  start teleop "$bin/rig-teleop" "${common[@]}" --optional --record "$record_dir/teleop.lcm" "${peers_teleop[@]}"
  if [ -n "$only" ] || wait_ready teleop; then
    streaming=1
  else
    pid=${pids[-1]} rc=1
    kill -0 "$pid" 2>/dev/null || { wait "$pid"; rc=$?; status[$pid]=$rc; }
    if [ $rc = 0 ] && grep -q "nothing to stream" "$out/teleop.log"; then
      echo "launch: no teleop stream: $(sed -n 's/^rig-teleop: nothing to stream: //p' "$out/teleop.log")" >&2
    else
      failed=1
    fi
  fi
fi
record=(--record "$record_dir/plant.lcm")   # every state, written by the plant itself, lossless
# lockstep: the clock starts once the controller and the stream's teleop have heard each other
# (rig/peers.h: the controller then knows from when the stream is owed); --only's plant waits
# for the peers --only names
peers=("${peers_plant[@]}")
case " ${common[*]} " in *" --lockstep "*)
  record=(--record "$out/states.lcm")
  if [ -z "$only" ]; then peers=(--wait-peers controller); [ $streaming = 1 ] && peers=(--wait-peers controller,teleop); fi ;;
esac
[ $run_plant = 1 ] && [ $failed = 0 ] &&
  start plant "$bin/rig-plant" "${common[@]}" --stats "$out/plant.json" "${record[@]}" "${peers[@]}"

declare -A restarted   # pids of crashed controllers started again (not a failure of the run)
started_at=$SECONDS
restart_controller() {   # restart_controller PID RC: start it again, disabled; 1 when it cannot be
  local before
  # a bad configuration stays bad, and a controller crashing at once would only crash again
  if [ "$2" = 2 ] || [ $((SECONDS - started_at)) -lt 2 ]; then
    echo "launch: controller (pid $1) ended with status $2; not restarting it (bad configuration, or it crashed within 2 s of its start)" >&2
    return 1
  fi
  restarted[$1]=1
  # no --wait-peers: the plant has been there since the first start (it may say hello no more)
  before=$(grep -c ": ready on" "$out/controller.log" 2>/dev/null || true)
  "$bin/rig-controller" "${common[@]}" --stats "$out/controller.json" --set controller.start_enabled=false \
    --record "$record_dir/controller.$((${#pids[@]})).lcm" \
    >> "$out/controller.log" 2>&1 &
  names+=(controller); pids+=($!)
  started_at=$SECONDS
  echo "launch: controller (pid $1) ended with status $2; restarted as pid $! DISABLED (controller.start_enabled is" \
    "ignored): it waits for the operator's enable (rig-operator enable)" >&2
  wait_ready controller "$before"
}

# Wait for the plant to end (--only: its part), or a signal, or any child to fail.
while [ $failed = 0 ] && [ $stopped = 0 ]; do
  wait -n 2>/dev/null
  for i in "${!pids[@]}"; do
    pid=${pids[$i]}
    [ -n "${status[$pid]:-}" ] && continue
    if ! kill -0 "$pid" 2>/dev/null; then
      wait "$pid"; rc=$?
      status[$pid]=$rc
      if [ "${names[$i]}" = controller ] && [ "$restart" = controller ] && [ $stopped = 0 ]; then
        restart_controller "$pid" "$rc" || failed=1
        continue
      fi
      [ $rc -ne 0 ] && failed=1
      [ "${names[$i]}" = "${only:-plant}" ] && stopped=1
    fi
  done
done
stop_all

rc_all=0
for i in "${!pids[@]}"; do
  pid=${pids[$i]} name=${names[$i]}
  if [ -z "${status[$pid]:-}" ]; then wait "$pid" 2>/dev/null; status[$pid]=$?; fi
  rc=${status[$pid]}
  [ -n "${restarted[$pid]:-}" ] && continue   # said when it was restarted
  # stopped by us with SIGTERM (143) is a clean end for everything but a child that failed first
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 143 ]; then
    echo "launch: $name (pid $pid) failed with status $rc; last lines of $out/$name.log:" >&2
    if [ -s "$out/$name.log" ]; then tail -n 5 "$out/$name.log" | sed 's/^/  /' >&2; else echo "  (empty: a full disk? anything it said is above)" >&2; fi
    rc_all=1
  fi
done
if [ -n "${relay:-}" ] && ! wait "$relay"; then   # the logger said something other than its goodbye
  echo "launch: logger failed: the log may miss events (its errors above, launch: logger: ...)" >&2
  rc_all=1
fi
[ $failed = 1 ] && [ $rc_all = 0 ] && { echo "launch: a process did not start; see $out/*.log" >&2; rc_all=1; }
if [ "$only" = teleop ] && grep -q "nothing to stream" "$out/teleop.log" 2>/dev/null; then
  echo "launch: no teleop stream: $(sed -n 's/^rig-teleop: nothing to stream: //p' "$out/teleop.log")" >&2
fi
# --only: the other parts' records are on their hosts; nothing to merge here
[ -n "$only" ] && exit $rc_all

# One run, one log: the processes' records (in lockstep the plant's is states.lcm, kept as it is)
# and what only the logger heard (other publishers, a lockstep plant's resends) into log.lcm, by
# the time each was sent (their seals'), each publication once; the logger's own log kept as
# bus.lcm; record.json says per channel what it holds and where each file ends. Without a logger
# (--no-logger), the records alone. The plant's first: at an equal time a state goes first.
records=()
case " ${common[*]} " in *" --lockstep "*) [ -s "$out/states.lcm" ] && records+=("$out/states.lcm") ;; esac
[ -s "$record_dir/plant.lcm" ] && records+=("$record_dir/plant.lcm")
for f in "$record_dir"/*.lcm; do [ -s "$f" ] && [ "$f" != "$record_dir/plant.lcm" ] && records+=("$f"); done
if [ ${#records[@]} -gt 0 ]; then
  bus_log=()
  [ -f "$out/log.lcm" ] && mv -f "$out/log.lcm" "$out/bus.lcm" && bus_log=(--log "$out/bus.lcm")
  if ! "$bin/rig-logmerge" --records "$out/log.lcm" "${bus_log[@]}" --json "$out/record.json" --prefix "$prefix" \
    --keep-damaged "${records[@]}" 2> "$out/logmerge.log"; then
    sed 's/^/launch: /' "$out/logmerge.log" >&2
    echo "launch: the records could not be merged: the logger's log is $out/bus.lcm" >&2
    [ -f "$out/bus.lcm" ] && cp "$out/bus.lcm" "$out/log.lcm"
    rc_all=1
  fi
fi
exit $rc_all
