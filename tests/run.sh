#!/usr/bin/env bash
# make test: every unit test binary (cmocka, TAP output) and every integration script, each
# counted; ends with the plain line "N passed, N failed[, N skipped]". Integration scripts exit
# 0 on success and print "ok - ...", "not ok - ..." or "ok - ... # SKIP why" for each check; a
# script that cannot run here at all prints its SKIP line and exits 77.
set -u
here=$(cd "$(dirname "$0")/.." && pwd)
cd "$here"
# the build under test (make test passes its own: build, or build/san for SAN=1); the scripts
# and the integration tests run the binaries of HILRIG_BIN
build=${HILRIG_BUILD:-$here/build}
export HILRIG_BIN=${HILRIG_BIN:-$build/bin}
passed=0 failed=0 skipped=0 failures=()

count() {   # count NAME < TAP-ish output: tallies ok / not ok lines, echoes failures
  local name=$1 line
  while IFS= read -r line; do
    case "$line" in
      "not ok"*) failed=$((failed + 1)); failures+=("$name: ${line#not ok }"); echo "  $line" ;;
      "ok"*"# SKIP"*) skipped=$((skipped + 1)); echo "  $line" ;;
      "ok"*) passed=$((passed + 1)) ;;
      "#"*) echo "  $line" ;;
    esac
  done
}

# Multicast needs a route; on a host without a default route add one on lo (root only).
if ! ip route get 239.255.76.67 >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ]; then ip link set lo up; ip route add 239.0.0.0/8 dev lo; else
    echo "tests: no multicast route; run: sudo ip route add 239.0.0.0/8 dev lo" >&2; fi
fi

echo "unit tests"
for t in "$build"/tests/test_*; do
  [ -x "$t" ] || continue
  name=$(basename "$t")
  out=$(CMOCKA_MESSAGE_OUTPUT=TAP "$t" 2>&1); rc=$?
  echo "$out" > "$build/tests/$name.out"
  before=$failed
  count "$name" <<<"$out"
  # a crash before any result line (sanitizer report, abort) is a failure too
  if [ $rc -ne 0 ] && [ $failed = $before ]; then
    failed=$((failed + 1)); failures+=("$name: exit status $rc"); echo "$out" | tail -20
  fi
  echo "  $name: $(grep -c '^ok' <<<"$out") ok, exit $rc"
done

echo "integration tests"
for t in tests/integration/*.sh; do
  name=$(basename "$t" .sh)
  start=$(date +%s)
  out=$(bash "$t" 2>&1); rc=$?
  mkdir -p "$build/tests" && echo "$out" > "$build/tests/$name.out"
  before=$failed
  count "$name" <<<"$out"
  # 77: the test could not run here and said why in its "# SKIP" line (automake's convention)
  if [ $rc = 77 ] && [ $failed = $before ] && grep -q '^ok .*# SKIP' <<<"$out"; then
    :
  elif [ $rc -ne 0 ] && [ $failed = $before ]; then
    failed=$((failed + 1)); failures+=("$name: exit status $rc"); echo "$out" | tail -20
  fi
  echo "  $name: $(grep -c '^ok' <<<"$out") ok, exit $rc, $(( $(date +%s) - start )) s"
done

if [ ${#failures[@]} -gt 0 ]; then
  echo "failures:"; printf '  %s\n' "${failures[@]}"
fi
echo "$passed passed, $failed failed$([ $skipped -gt 0 ] && echo ", $skipped skipped")"
[ $failed = 0 ]
