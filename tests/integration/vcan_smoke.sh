#!/usr/bin/env bash
# The vcan test environment, scripts/vcan-run.sh: inside it vcan0 carries a 1000-frame burst
# without loss, LCM udpm works on loopback and python-can reads vcan0 (tests/vm/smoke_checks.sh);
# it passes the script's arguments and output through and exits with its status; a script that
# hangs is killed at --timeout; a guest kernel panic is a failure, not a pass (qemu way).
# Natively (vcan here) or in qemu, whichever vcan-run finds; a skip only when neither works.
source "$(dirname "$0")/common.bash"
work=$(workdir vcan_smoke)
vcan_run=$here/scripts/vcan-run.sh

# vrun NAME [vcan-run ARGS...]: runs vcan-run with stdout in $work/NAME.out and stderr in
# $work/NAME.err; sets rc and secs (wall time).
vrun() {
  local name=$1 t0; shift
  t0=$(date +%s%N)
  "$vcan_run" "$@" >"$work/$name.out" 2>"$work/$name.err"; rc=$?
  secs=$(( ($(date +%s%N) - t0) / 1000000 ))
  secs="$((secs / 1000)).$((secs % 1000 / 100))"
}
# way NAME: how vcan-run ran NAME ("native vcan0 (...)" or "qemu, kernel K, boot N s").
way() { sed -n 's/^vcan-run: \(native vcan0.*\|qemu, kernel .*\)$/\1/p' "$work/$1.err" | head -1; }
show_err() { sed 's/^/# /' "$work/$1.err" | tail -${2:-15}; }

# The checks themselves, inside.
vrun checks --timeout 240 "$here/tests/vm/smoke_checks.sh" "$work"
if [ $rc = 77 ]; then
  skip "vcan" "$(sed -n 's/^vcan-run: skip: //p' "$work/checks.err" | head -1)"
  exit 0
fi
if [ $rc = 0 ] || grep -q '^\(not \)\{0,1\}ok - ' "$work/checks.out"; then
  ok "vcan-run came up: $(way checks); the checks took $secs s in all"
else
  notok "vcan-run did not run the checks (exit $rc after $secs s)"; show_err checks 30
fi
cat "$work/checks.out"
fails=$((fails + $(grep -c '^not ok' "$work/checks.out")))
n=$(grep -c '^ok - ' "$work/checks.out")
[ $rc = 0 ] && [ "$n" = 3 ] ||
  { notok "the checks inside: exit $rc, $n of 3 ok"; show_err checks 30; }

# The script's arguments and stdout come through unchanged, stderr apart; its status is ours.
cat >"$work/exit3.sh" <<'EOF'
printf '<%s>\n' "$@"
echo "to stderr" >&2
exit 3
EOF
vrun exit3 "$work/exit3.sh" "a b" "" 'c$d'
expected=$'<a b>\n<>\n<c$d>'
if [ $rc = 3 ] && [ "$(cat "$work/exit3.out")" = "$expected" ] && grep -qx 'to stderr' "$work/exit3.err"; then
  ok "a script exiting 3 makes vcan-run exit 3, its arguments and stdout unchanged ($(way exit3), $secs s)"
else
  notok "exit status / pass-through: exit $rc, stdout: $(tr '\n' '|' <"$work/exit3.out")"; show_err exit3
fi

# A script that hangs is killed at --timeout: 124 and a message naming it.
cat >"$work/hang.sh" <<'EOF'
echo started
sleep 600
echo "not killed"
EOF
vrun hang --timeout 5 "$work/hang.sh"
if [ $rc = 124 ] && grep -qx started "$work/hang.out" && ! grep -q 'not killed' "$work/hang.out" &&
   grep -q "hang.sh timed out after 5 s" "$work/hang.err"; then
  ok "a hanging script is killed at --timeout 5: exit 124, \"$(grep -m1 'timed out' "$work/hang.err")\" ($secs s)"
else
  notok "the hanging script: exit $rc after $secs s (want 124 and a message)"; show_err hang
fi

# The native way, tried where vcan exists: in the guest (qemu way) with vcan0 and the multicast
# route removed first, vcan-run must create both, run the script there, exit with its status
# and remove both again. Refuses outside the guest, where it would take this machine's vcan0.
cat >"$work/native_probe.sh" <<'EOF'
echo "inside: vcan0 $(ip -d -o link show dev vcan0 2>/dev/null | grep -qw vcan && echo up), route $(ip -o route get 239.255.76.67 2>/dev/null | grep -o 'dev lo')"
exit 5
EOF
cat >"$work/native.sh" <<EOF
[ "\${VCANRUN_GUEST:-}" = 1 ] || { echo "not in the vcan-run guest: refusing" >&2; exit 0; }
ip link del dev vcan0 && ip route del 239.0.0.0/8 dev lo || exit 1
VCAN_RUN_MODE=native "$vcan_run" "$work/native_probe.sh"
echo "status \$?"
echo "after: vcan0 \$(ip -o link show dev vcan0 2>/dev/null | wc -l), routes \$(ip route show 239.0.0.0/8 | wc -l)"
EOF
VCAN_RUN_MODE=qemu vrun native --timeout 60 "$work/native.sh"
expected=$'inside: vcan0 up, route dev lo\nstatus 5\nafter: vcan0 0, routes 0'
if [ $rc = 77 ]; then
  skip "the native way (tried in the guest)" "$(sed -n 's/^vcan-run: skip: //p' "$work/native.err" | head -1)"
elif [ $rc = 0 ] && [ "$(cat "$work/native.out")" = "$expected" ] &&
     grep -q '^vcan-run: native vcan0 (created)' "$work/native.err"; then
  ok "the native way (in the guest): creates vcan0 and the route, exits 5 with the script, removes both ($secs s)"
else
  notok "the native way (in the guest): exit $rc, stdout: $(tr '\n' '|' <"$work/native.out")"; show_err native
fi

# qemu way: a guest kernel panic (sysrq c) is a failure with a message, never the script's status.
# The script refuses to run outside the guest, where it would crash this machine.
cat >"$work/panic.sh" <<'EOF'
[ "${VCANRUN_GUEST:-}" = 1 ] || { echo "not in the vcan-run guest: refusing to panic" >&2; exit 0; }
echo "panicking the guest"
echo c >/proc/sysrq-trigger
sleep 30
exit 0
EOF
VCAN_RUN_MODE=qemu vrun panic --timeout 60 "$work/panic.sh"
if [ $rc = 77 ]; then
  skip "a guest panic is a failure" "$(sed -n 's/^vcan-run: skip: //p' "$work/panic.err" | head -1)"
elif [ $rc = 125 ] && grep -q 'Kernel panic' "$work/panic.err" &&
     grep -q "without the script's result" "$work/panic.err"; then
  ok "a guest kernel panic makes vcan-run exit 125: \"$(grep -m1 -o 'Kernel panic[^:]*' "$work/panic.err")\" ($secs s)"
else
  notok "the guest panic: exit $rc after $secs s (want 125 and a message)"; show_err panic
fi

# qemu way: a guest that hangs (a panic that does not reboot) is killed at --timeout plus
# VCAN_RUN_GRACE_S, here 1 + 12 s: a failure with a message.
sed 's|^echo c >|echo 0 >/proc/sys/kernel/panic; echo c >|' "$work/panic.sh" >"$work/freeze.sh"
VCAN_RUN_MODE=qemu VCAN_RUN_GRACE_S=12 vrun freeze --timeout 1 "$work/freeze.sh"
if [ $rc = 77 ]; then
  skip "a hung guest is a failure" "$(sed -n 's/^vcan-run: skip: //p' "$work/freeze.err" | head -1)"
elif [ $rc = 125 ] && grep -q 'qemu killed after .*the guest hung' "$work/freeze.err"; then
  ok "a hung guest is killed: vcan-run exits 125, \"$(grep -m1 -o 'qemu killed.*' "$work/freeze.err")\" ($secs s)"
else
  notok "the hung guest: exit $rc after $secs s (want 125 and a message)"; show_err freeze
fi
finish
