#!/usr/bin/env bash
# The 1 kHz path allocates nothing: under valgrind, the plant's and the controller's heap
# allocation counts for a 1.5 s lockstep run (1000 more ticks) exceed a 0.5 s run's by fewer than
# 10, so every allocation (LCM's included) is start-up or shut-down work: one per tick would add
# 1000, one per RIG_STATUS period 50. Not equal: since the processes say hello at start
# (rig/peers.h), the plant's start-up count varies by a few with the timing of that exchange
# (2819 or 2824 here, for either duration).
source "$(dirname "$0")/common.bash"
w=$(workdir no_alloc)
command -v valgrind >/dev/null || { notok "valgrind installed (scripts/install-deps.sh)"; finish; }
if nm "$bin/rig-plant" 2>/dev/null | grep -q __asan_init; then
  # ASan replaces malloc: valgrind would count nothing and the check could not fail
  skip "plant and controller allocate nothing per tick" "sanitizer build (make SAN=1)"; finish
fi
allocs() { sed -n 's/.*total heap usage: \([0-9,]*\) allocs.*/\1/p' "$1" | tr -d ,; }

for dur in 0.5 1.5; do
  url=$(bus_url 7717)
  cfg=(--config "$here/config/probe-r1.yaml" --lockstep --lcm-url "$url")
  valgrind --tool=memcheck "$bin/rig-controller" "${cfg[@]}" --set controller.start_enabled=true 2> "$w/controller-$dur.txt" &
  ctl=$!
  for _ in $(seq 100); do grep -q "ready on" "$w/controller-$dur.txt" && break; sleep 0.1; done
  valgrind --tool=memcheck "$bin/rig-plant" "${cfg[@]}" --set plant.duration_s=$dur 2> "$w/plant-$dur.txt"
  kill -TERM $ctl; wait $ctl
done
for p in plant controller; do
  a=$(allocs "$w/$p-0.5.txt") b=$(allocs "$w/$p-1.5.txt")
  echo "# $p: $a allocations for 500 ticks, $b for 1500"
  check "$p allocates nothing per tick (1000 more ticks: $((b - a)) more allocations, fewer than 10)" \
    test -n "$a" -a "${a:-0}" -gt 0 -a -n "$b" -a $((b - a)) -lt 10
done
finish
