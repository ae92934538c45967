#!/usr/bin/env bash
# The bounded decoders (core/msg: every message type) and the log readers under ASan + UBSan,
# whatever build make test tests:
#  (i)  tests/unit/test_msg_fuzz.c built here with -fsanitize=address,undefined
#       -fno-sanitize-recover from lib/core's msg, logread, seal (and what they use) and the
#       generated types:
#       at least 100 000 cases per message type and 100 000 logs, each against its reference (it says
#       how in its header); a sanitizer report aborts it.
#  (ii) rig-logcsv (every channel it prints), rig-summary and rig-logmerge built the same way,
#       run on damaged copies of a real run's log (hostile lengths, bit flips, bytes written,
#       cuts, in the events' data and headers): none dies or reports, each exits 0 or 1, and
#       every exit 1 says why on a line of its own (D8: they crashed, and replay.sh had nothing
#       to print).
source "$(dirname "$0")/common.bash"
w=$(workdir msg_fuzz)
url=$(bus_url 7720)
gen=$here/build/gen/c
[ -f "$gen/rig_state_t.c" ] || { notok "the generated types in $gen (make)"; finish; }
san=(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
cflags=(-std=c11 -D_GNU_SOURCE -O1 -g -w -I"$here/lib" -I"$here/tools" -I"$gen" $(pkg-config --cflags lcm cmocka libsodium yaml-0.1))
libs=($(pkg-config --libs lcm cmocka libsodium yaml-0.1) -lm -lpthread)
export ASAN_OPTIONS=detect_leaks=0:abort_on_error=0:exitcode=99 UBSAN_OPTIONS=print_stacktrace=1:exitcode=98

# the objects both parts link, once (two at a time: the machine's cores are shared): the whole
# core layer, which the tools' sources below may use any of
srcs=("$here"/lib/core/*.c "$gen"/*.c) objs=()
for src in "${srcs[@]}"; do objs+=("$w/$(basename "$src" .c).o"); done
for src in "${srcs[@]}"; do echo "gcc ${san[*]} ${cflags[*]} -c $src -o $w/$(basename "$src" .c).o"; done |
  xargs -P 2 -I{} sh -c '{}' 2> "$w/build.err" || { notok "sanitized objects build ($(head -1 "$w/build.err"))"; finish; }

gcc "${san[@]}" "${cflags[@]}" -I"$here" "$here/tests/unit/test_msg_fuzz.c" "${objs[@]}" "${libs[@]}" \
  -o "$w/test_msg_fuzz" 2>> "$w/build.err" || { notok "the sanitized fuzzer builds ($(head -1 "$w/build.err"))"; finish; }
start=$(date +%s%N)
"$w/test_msg_fuzz" > "$w/fuzz.out" 2>&1
rc=$?
grep '^# fuzz' "$w/fuzz.out"
echo "# sanitized fuzzer: exit $rc in $((($(date +%s%N) - start) / 1000000)) ms"
crashes=$(grep -c "ERROR: AddressSanitizer\|runtime error" "$w/fuzz.out")
echo "# sanitized fuzzer: $crashes crashes"
check "every message type's decoder and the log reader, 100 000 cases each under ASan+UBSan: no report, every reference holds" \
  bash -c "[ $rc = 0 ] && [ $crashes = 0 ] && [ \$(awk '/^# fuzz .*: [0-9]+ cases/ && \$4 >= 100000' '$w/fuzz.out' | wc -l) = 9 ] &&
           grep -q 'PASSED  \] 9 test' '$w/fuzz.out'"
[ $rc = 0 ] || sed -n '/ERROR\|runtime error\|FAILED\|\[  ERROR\|Failure/{p;q}' "$w/fuzz.out" | sed 's/^/# /'

# (ii) the tools
for t in logcsv summary logmerge; do
  gcc "${san[@]}" "${cflags[@]}" "$here/tools/$t.c" "${objs[@]}" "${libs[@]}" -o "$w/rig-$t" 2>> "$w/build.err" ||
    { notok "sanitized rig-$t builds ($(tail -1 "$w/build.err"))"; finish; }
done
bash "$here/scripts/launch.sh" probe-r1 --lockstep --out "$w/run" --lcm-url "$url" --duration 0.3 \
     --set controller.start_enabled=true > "$w/run.out" 2>&1 || notok "the run ($(tail -1 "$w/run.out"))"
logs=40
python3 - "$w/run/log.lcm" "$w" "$logs" <<'PY'
import random, struct, sys
src, w, count = sys.argv[1], sys.argv[2], int(sys.argv[3])
b = open(src, "rb").read()
events, off = [], 0
while off + 28 <= len(b):
    _, _, _, clen, dlen = struct.unpack(">IqqII", b[off:off + 28])
    events.append((off, clen, dlen))
    off += 28 + clen + dlen
rng = random.Random(0x5eed)
hostile = [-1, 2**31 - 1, -2**31, 0, 9, 17, 33, 161, 1 << 16]
for i in range(count):
    c = bytearray(b)
    for _ in range(rng.choice([1, 1, 2, 4])):
        off, clen, dlen = rng.choice(events)
        data = off + 28 + clen
        kind = rng.randrange(5)
        if kind == 0 and dlen >= 12:    # a hostile length somewhere in a message
            at = data + 8 + rng.randrange(dlen - 11)
            c[at:at + 4] = struct.pack(">i", rng.choice(hostile))
        elif kind == 1 and dlen > 8:    # bit flips
            for _ in range(rng.randrange(1, 5)):
                c[data + 8 + rng.randrange(dlen - 8)] ^= 1 << rng.randrange(8)
        elif kind == 2 and dlen > 8:    # a byte written, a terminator taken or added
            c[data + 8 + rng.randrange(dlen - 8)] = rng.choice([0, ord("x"), rng.randrange(256)])
        elif kind == 3:                 # a header length
            at = off + rng.choice([20, 24])
            c[at:at + 4] = struct.pack(">i", rng.choice(hostile + [dlen + 1, dlen - 1]))
        else:                           # a fingerprint
            c[data + rng.randrange(8)] ^= 1 << rng.randrange(8)
    if rng.randrange(4) == 0:
        c = c[:rng.randrange(len(c))]
    open(f"{w}/fuzz-{i}.lcm", "wb").write(c)
PY
runs=0 died=0 silent=0 refused=0
for i in $(seq 0 $((logs - 1))); do
  f=$w/fuzz-$i.lcm
  for cmd in "logcsv $f RIG_STATE" "logcsv $f RIG_COMMAND" "logcsv $f RIG_JOINT_TARGET" "logcsv $f RIG_STATUS" \
             "logcsv $f RIG_PROBE_TARGET" "summary --log $f" "logmerge $f $w/merged.lcm"; do
    read -r tool args <<< "$cmd"
    # shellcheck disable=SC2086
    "$w/rig-$tool" $args > /dev/null 2> "$w/tool.err"
    rc=$?
    runs=$((runs + 1))
    if [ $rc != 0 ] && [ $rc != 1 ] || grep -q "Sanitizer\|runtime error" "$w/tool.err"; then
      died=$((died + 1))
      echo "# rig-$cmd: exit $rc: $(grep -m1 "ERROR\|runtime error" "$w/tool.err")"
    elif [ $rc = 1 ]; then
      refused=$((refused + 1))
      grep -q "^rig-$tool: " "$w/tool.err" || { silent=$((silent + 1)); echo "# rig-$cmd: exit 1 with no reason"; }
    fi
  done
done
echo "# the tools on $logs damaged logs: $runs runs, $refused refused (exit 1, a reason given), $died crashes, $silent without a reason"
check "rig-logcsv, rig-summary, rig-logmerge under ASan+UBSan on $logs damaged logs: no crash, every refusal says why" \
  test $died = 0 -a $silent = 0 -a $refused -gt 0
finish
