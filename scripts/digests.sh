#!/usr/bin/env bash
# The plant's state digest (FNV-1a of every state published) of closed-loop lockstep runs of
# every shipped rig: at rest on its defaults and in motion on its shipped scenarios. Two trees
# that give the same lines publish the same state streams, bit for bit: the check for a change
# that must not change behaviour (a refactor).
#
#   scripts/digests.sh [--repo DIR] [--port N] [--keep OUT]   one line a run: NAME rc=STATUS STATES DIGEST
# --keep OUT: leave each run's folder (its states.lcm) in OUT (for scripts/compare-states.py).
# DIR is the checkout whose scripts/launch.sh and build/bin run (default this one; an older
# checkout works as long as its launch.sh takes --lockstep --out --lcm-url --no-logger --no-teleop).
set -u
repo=$(cd "$(dirname "$0")/.." && pwd) port=7830 keep=
while [ $# -gt 0 ]; do
  case "$1" in
    --repo) repo=$(cd "$2" && pwd); shift ;;
    --port) port=$2; shift ;;
    --keep) keep=$2; shift ;;
    -h|--help) sed -n '2,10s/^# \{0,1\}//p' "$0"; exit 0 ;;
    *) echo "digests: unknown option '$1'" >&2; exit 2 ;;
  esac
  shift
done
if [ -n "$keep" ]; then out=$keep; mkdir -p "$out"; else
  out=$(mktemp -d /tmp/hilrig-digests.XXXXXX); trap 'rm -rf "$out"' EXIT; fi
run() {   # run NAME RIG ARGS...
  local name=$1 rig=$2; shift 2
  port=$((port + 1))
  bash "$repo/scripts/launch.sh" "$rig" --lockstep --out "$out/$name" --lcm-url "udpm://239.255.76.67:$port?ttl=0" \
    --no-logger --set controller.start_enabled=true "$@" > "$out/$name.out" 2>&1
  local rc=$?
  echo "$name rc=$rc $(sed -n 's/.*"states":\([0-9]*\).*/\1/p' "$out/$name/plant.json" 2>/dev/null)" \
       "$(sed -n 's/.*"state_digest":"\([0-9a-f]*\)".*/\1/p' "$out/$name/plant.json" 2>/dev/null)"
}
for cfg in "$repo"/config/*.yaml; do   # at rest, 2 s
  rig=$(basename "$cfg" .yaml) extra=(--no-teleop)
  [ "$rig" = probe-r1 ] && extra=()
  [ "$rig" = probe ] && extra=(--set teleop.script=scenarios/probe-scan.csv)
  run "$rig" "$rig" --duration 2.0 "${extra[@]}"
done
run probe-r1-step probe-r1 --duration 3
run probe-scan probe --duration 4 --set teleop.script=scenarios/probe-scan.csv
run exo2-step exo2 --duration 4 --no-teleop --set plant.scenario=scenarios/exo2-force-step.csv
run exo2-push exo2 --duration 4 --set plant.scenario=scenarios/exo2-push.csv \
  --set teleop.script=scenarios/exo2-reach-q0.csv --set model.initial.gamma=0 --set model.initial.delta=0
run flexarm-step flexarm --duration 3 --set teleop.script=scenarios/flexarm-step.csv --set model.dynamics=linear
run twolink-human twolink --duration 5 --no-teleop --set plant.scenario=scenarios/twolink-human.csv
run penducobot-ccw penducobot --duration 4 --no-teleop --set plant.scenario=scenarios/penducobot-ccw.csv \
  --set law.rttg.V0=1.0 --set law.rttg.speed_limit=1.0 --set law.rttg.filter_hz=0
