# Shared by the integration scripts: TAP-style checks and a private LCM bus per test.
# shellcheck shell=bash
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
bin=$here/build/bin
fails=0
ok()    { echo "ok - $*"; }
notok() { echo "not ok - $*"; fails=$((fails + 1)); }
skip()  { echo "ok - $1 # SKIP $2"; }
check() { local what=$1; shift; if "$@"; then ok "$what"; else notok "$what"; fi; }
# A port per test (ttl=0: never leaves the host) so parallel runs do not hear each other.
bus_url() { echo "udpm://239.255.76.67:$1?ttl=0"; }
workdir() { local d=$here/build/tests/work/$1; rm -rf "$d"; mkdir -p "$d"; echo "$d"; }
finish() { exit $((fails > 0)); }
