#!/usr/bin/env bash
# Runs inside the vcan-run guest, chrooted into the host's root (tests/vm/init starts it):
# creates vcan0, routes multicast over lo, runs the job's script in its working directory with
# the host's environment, and writes the script's exit status to JOB/rc for the host.
#   guest.sh JOB
set -u
job=$1
say() { echo "vcan-run: $*" >&2; }

ip link add dev vcan0 type vcan &&
  ip link set vcan0 txqueuelen 1000 &&
  ip link set up vcan0 &&
  ip link set lo up &&
  ip route add 239.0.0.0/8 dev lo || { say "guest: cannot set up vcan0 and lo"; exit 1; }

# The host's exported variables, then VCANRUN_CWD, _SCRIPT, _ARGS, _TIMEOUT, _NONCE.
# shellcheck disable=SC1091
source "$job/env"
export VCANRUN_GUEST=1                      # scripts may test that they are in the guest
echo "@vcan-run-ready@$VCANRUN_NONCE" >&2   # the host turns this into the boot-time line
cd "$VCANRUN_CWD" || { say "guest: no directory $VCANRUN_CWD"; exit 1; }
timeout -k 5 "$VCANRUN_TIMEOUT" bash "$VCANRUN_SCRIPT" "${VCANRUN_ARGS[@]}" </dev/null
rc=$?
[ $rc = 124 ] && say "$VCANRUN_SCRIPT timed out after $VCANRUN_TIMEOUT s (killed in the guest)"
echo $rc >"$job/rc"
