#!/usr/bin/env bash
# lib/ in layers: scripts/check-layers.py holds the tree to its include rules (no layer includes
# a higher one, no process another's folder, no include cycle), and finds a planted breach.
source "$(dirname "$0")/common.bash"
w=$(workdir layers)
python3 "$here/scripts/check-layers.py" "$here" > "$w/tree.out"; rc=$?
sed -n 's/^\(#\|ok\|not ok\)/&/p' "$w/tree.out"
check "the tree passes (exit $rc)" test $rc = 0

# a small tree with a core header reaching up into rig/, a process reaching into another's
# folder, and two headers including each other
mkdir -p "$w/t/lib/core" "$w/t/lib/rig" "$w/t/plant" "$w/t/controller"
printf '#include "rig/cli.h"\n' > "$w/t/lib/core/bus.h"
printf '#include "core/bus.h"\n' > "$w/t/lib/rig/cli.h"
printf '#include "b.h"\n' > "$w/t/controller/a.h"
printf '#include "a.h"\n' > "$w/t/controller/b.h"
printf '#include "../controller/a.h"\n' > "$w/t/plant/main.c"
python3 "$here/scripts/check-layers.py" "$w/t" > "$w/bad.out"; rc=$?
check "a planted breach fails the check (exit $rc)" test $rc = 1
check "it names core including rig" grep -q 'lib/core/bus.h: layer core includes lib/rig/cli.h' "$w/bad.out"
check "it names the process reaching into another" grep -q 'plant/main.c: includes controller/a.h, outside' "$w/bad.out"
check "it finds both cycles" grep -q 'not ok - no include cycle (2 found)' "$w/bad.out"
finish
