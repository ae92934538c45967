#!/usr/bin/env bash
# The build's rules: make installs nothing (a missing package is named with the command that
# installs it, even under -n); each set of flags links into its own bin folder (SAN=1 leaves
# build/bin alone) and the tests run the build being tested; the tree cites nothing outside itself.
source "$(dirname "$0")/common.bash"
w=$(workdir build_rules)
# a make of its own, not the jobserver or the goals of a `make test` that runs this script
mk() { env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL -u HILRIG_DEPS_RAN make -C "$here" --no-print-directory "$@"; }

# --- no side effects: a machine where libsodium looks missing ----------------------------------
# pkg-config fails for libsodium only; apt-get, dpkg-query and sudo record that they were called
# (install-deps.sh asks dpkg-query first), so any run of install-deps shows in the record.
fake=$w/path record=$w/install.record
mkdir -p "$fake"
real_pkg_config=$(command -v pkg-config)
cat > "$fake/pkg-config" <<EOF
#!/bin/sh
for a in "\$@"; do [ "\$a" = libsodium ] && exit 1; done
exec $real_pkg_config "\$@"
EOF
for c in apt-get dpkg-query sudo; do printf '#!/bin/sh\necho "%s $*" >> %s\nexit 1\n' "$c" "$record" > "$fake/$c"; done
chmod +x "$fake"/*
: > "$record"
missing() { PATH=$fake:$PATH PKG_CONFIG_PATH=$w/empty mk "$@"; }

missing -n all > "$w/all.out" 2>&1; rc=$?
check "make -n all stops when libsodium is missing (exit $rc)" test $rc != 0
check "it names libsodium" grep -q 'missing: libsodium' "$w/all.out"
check "it names the command that installs it" grep -q 'make deps (runs scripts/install-deps.sh' "$w/all.out"
check "make -n all ran nothing that installs" test ! -s "$record"

missing -n test > "$w/test.out" 2>&1; rc=$?
check "make -n test names libsodium and make deps (exit $rc)" \
  grep -q 'missing libsodium.*; test installs them first: make deps' "$w/test.out"
check "make -n test prints install-deps as the step it would run" grep -qx 'bash scripts/install-deps.sh' "$w/test.out"
check "then a new make for test, printed, not run" grep -q '^make --no-print-directory test HILRIG_DEPS_RAN=1$' "$w/test.out"
check "make -n test ran nothing that installs" test ! -s "$record"
missing -n rig-operator > "$w/one.out" 2>&1; rc=$?
check "make -n rig-operator stops and names libsodium (exit $rc)" grep -q 'missing: libsodium' "$w/one.out"
check "make -n rig-operator ran nothing that installs" test ! -s "$record"
sed 's/^/# /' "$record"

# --- a complete machine: no install-deps step at all ----------------------------------------
complete=$(mk -s -n test 2>&1 | grep -c 'install-deps')
if mk -n test 2>&1 | grep -q '^make: missing'; then
  skip "make -n test on a complete machine prints no install-deps line" \
    "this machine lacks $(mk -n test 2>&1 | sed -n 's/^make: missing \([^;]*\);.*/\1/p')"
else
  check "make -n test on a complete machine prints no install-deps line ($complete)" test "$complete" = 0
  check "make -n all on a complete machine prints no install-deps line" \
    test "$(mk -n all 2>&1 | grep -c install-deps)" = 0
fi

# --- SAN=1 builds into build/san/bin, build/bin keeps the normal build ------------------------
# in a small copy of the tree (the Makefile, the types, lib/core, one tool): the Makefile's rules
# in full, but an ASan build of a handful of files, not of the whole library
m=$w/mini prog=rig-operator
mkdir -p "$m/lib" "$m/tools"
cp -r "$here/Makefile" "$here/lcmtypes" "$m/" && cp -r "$here/lib/core" "$m/lib/" && cp "$here/tools/operator.c" "$here/tools/one_shot.h" "$m/tools/"
mini() { env -u MAKEFLAGS -u MFLAGS -u MAKELEVEL make -C "$m" --no-print-directory -s "$@"; }
mini -j2 "$prog" > "$w/normal.out" 2>&1 || notok "make $prog: $(tail -1 "$w/normal.out")"
before=$(md5sum < "$m/build/bin/$prog")
mini -j2 SAN=1 "$prog" > "$w/san.out" 2>&1; rc=$?
check "make SAN=1 $prog builds (exit $rc)" test $rc = 0
check "build/bin/$prog is unchanged by make SAN=1" test "$(md5sum < "$m/build/bin/$prog")" = "$before"
check "build/bin/$prog is not ASan-linked" sh -c "! nm '$m/build/bin/$prog' | grep -q __asan_init"
check "build/san/bin/$prog is ASan-linked" sh -c "nm '$m/build/san/bin/$prog' 2>/dev/null | grep -q __asan_init"
mini "$prog" > "$w/again.out" 2>&1
check "and make $prog afterwards has nothing to relink" test "$(md5sum < "$m/build/bin/$prog")" = "$before"
mk -n SAN=1 test > "$w/santest.out" 2>&1
check "make SAN=1 test runs the tests on build/san" \
  grep -q "HILRIG_BUILD=$here/build/san HILRIG_BIN=$here/build/san/bin bash tests/run.sh" "$w/santest.out"
check "and its unit tests link into build/san/tests" grep -q -- "-o build/san/tests/test_" "$w/santest.out"
check "the integration tests run HILRIG_BIN's binaries" \
  test "$(HILRIG_BIN=/x bash -c "source '$here/tests/integration/common.bash'; echo \$bin")" = /x
check "scripts/launch.sh runs HILRIG_BIN's binaries" grep -q '^bin=${HILRIG_BIN:-$bin}' "$here/scripts/launch.sh"

# --- the tree cites nothing outside itself ---------------------------------------------------
# the project's source documents are summarised in docs/ (docs/sources.md); no file points
# at the material it was built from, outside the repository
outside='\.\./shared|(^|[^a-z_])shared/(reference|seeds|design)|(^|[^[:alnum:]_.-])/work/'
git -C "$here" grep --untracked -nE "$outside" -- . ':!tests/integration/build_rules.sh' > "$w/outside.out"
sed 's/^/# /' "$w/outside.out" | head -20
check "no file cites a path outside the repository ($(wc -l < "$w/outside.out") found)" test ! -s "$w/outside.out"
finish
