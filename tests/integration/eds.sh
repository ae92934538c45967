#!/usr/bin/env bash
# The nodes' CiA 306 EDS files (docs/can.md), natively, with no CAN interface at all:
# - the shipped files read by lib/canopen (rig-eds) and by the python canopen package
#   (eds_python.py): every object and sub-index, type, access, PDO mapping, value, limit, name agree;
# - rig-plant --backend can refuses a bad EDS at start, before it opens the bus: exit 2 with one
#   line naming the key, the EDS's file:line, the node and the object, and neither the bus budget
#   (printed before the socket) nor the socket's error after it. With the shipped EDS the same
#   command gets past the check to the socket (here: no CAN in the kernel, or no such interface:
#   exit 1), which shows the check's place in the start-up;
# - rig-candrive refuses an EDS its dictionary is not (exit 2, one line naming the object and line),
#   and with the shipped one gets to its socket too.
source "$(dirname "$0")/common.bash"
w=$(workdir eds)
url=$(bus_url 7805)
drive=$here/config/eds/hilrig-drive.eds
gauges=$here/config/eds/hilrig-gauges.eds
speed=(--set plant.drive.speed.kp=0.551 --set plant.drive.speed.ki=4.0 --set plant.drive.speed.limit=24)

# --- two readers of the same files ------------------------------------------------------------
"$here/build/venv/bin/python" "$here/tests/integration/eds_python.py" "$bin/rig-eds" 1 "$drive" "$gauges"
fails=$((fails + $?))
"$here/build/venv/bin/python" "$here/tests/integration/eds_python.py" "$bin/rig-eds" 10 "$gauges"
fails=$((fails + $?))

# --- broken copies ------------------------------------------------------------------------------
# edit FILE SECTION OLD NEW: FILE := the shipped drive EDS with the first line OLD after [SECTION] replaced by NEW
edit() {
  awk -v sec="[$2]" -v old="$3" -v new="$4" '$0 == sec { f = 1 } f && $0 == old { print new; f = 0; next } { print }' \
    "$drive" > "$1"
}
# line_of FILE SECTION KEY: the line of the first KEY= after [SECTION] (the header's without KEY)
line_of() {
  awk -v sec="[$2]" -v key="$3" '$0 == sec { f = 1; if (key == "") { print NR; exit } }
    f && index($0, key "=") == 1 { print NR; exit }' "$1"
}
# drop_object FILE INDEX: FILE := the shipped drive EDS without object INDEX (its sections, its list entry renumbered)
drop_object() {
  python3 - "$drive" "$1" "$2" << 'PY'
import re, sys
src, dst, index = sys.argv[1], sys.argv[2], sys.argv[3].upper()
out, skip, entries = [], False, None
for line in open(src).read().split("\n"):
    m = re.match(r"^\[([0-9A-Fa-f]{4})(sub[0-9A-Fa-f]+)?\]$", line)
    if line.startswith("["):
        skip = bool(m) and m.group(1).upper() == index
    if skip:
        continue
    if re.match(r"^\d+=0x" + index + "$", line, re.I):
        continue
    out.append(line)
text = "\n".join(out)
def renumber(block):
    lines, n, res = block.group(0).split("\n"), 0, []
    for l in lines:
        if re.match(r"^\d+=0x", l):
            n += 1
            l = f"{n}={l.split('=')[1]}"
        res.append(l)
    return "\n".join(res).replace("SupportedObjects=" + re.search(r"SupportedObjects=(\d+)", block.group(0)).group(1),
                                  f"SupportedObjects={n}")
text = re.sub(r"\[(Mandatory|Optional|Manufacturer)Objects\]\n(?:[^\[\n][^\n]*\n)*", renumber, text)
open(dst, "w").write(text)
PY
}

edit "$w/ro.eds" 6060 "AccessType=rw" "AccessType=ro"
edit "$w/u8.eds" 6040 "DataType=0x0006" "DataType=0x0005"
edit "$w/nopdo.eds" 6064 "PDOMapping=1" "PDOMapping=0"
edit "$w/malformed.eds" 1017 "DataType=0x0006" "DataType 0x0006"
edit "$w/type.eds" 1017 "DataType=0x0006" "DataType=0x0042"
drop_object "$w/missing.eds" 1006
"$bin/rig-eds" "$w/missing.eds" > /dev/null || notok "missing.eds is a valid file but for 0x1006"

# expect_exit2 WHAT OUT PATTERN...: the command's stderr OUT: exit status 2 (in $rc), one line
# beginning with the process's name, every PATTERN in it, and neither the budget nor a socket
expect_exit2() {
  local what=$1 out=$2; shift 2
  local lines missing=""; lines=$(grep -cv "ready on" "$out")
  for p in "$@"; do grep -qF -- "$p" "$out" || missing+=" '$p'"; done
  echo "# $(grep -v 'ready on' "$out")"
  check "$what: exit 2 ($rc), one line ($lines), names: $*${missing:+ (missing$missing)}, before the bus" \
    test "$rc" = 2 -a "$lines" = 1 -a -z "$missing" -a -z "$(grep -e 'bus load' -e 'socket' "$out")"
}

plant() {   # plant OUT ARGS...: rig-plant --backend can on an interface that cannot be opened here
  local out=$1; shift
  timeout 60 "$bin/rig-plant" --config "$here/config/probe-r1.yaml" --backend can --iface hilrig-none --lcm-url "$url" \
    "${speed[@]}" "$@" > /dev/null 2> "$out"
  rc=$?
}

plant "$w/good.err"
grep -q "bus load" "$w/good.err" && grep -q "CAN interface hilrig-none" "$w/good.err"
check "rig-plant with the shipped EDS: past the check, the budget printed, then the socket refused (exit $rc)" \
  test $? = 0 -a $rc = 1

plant "$w/ro.err" --set "can.joint.R1.eds=$w/ro.eds"
expect_exit2 "rig-plant, 0x6060 read-only" "$w/ro.err" "rig-plant: " "can.joint.R1.eds: $w/ro.eds:$(line_of "$w/ro.eds" 6060 AccessType): [6060] AccessType=ro: node 1: 0x6060:0 (Modes of operation) is not writable: the master writes it by SDO (9)"
plant "$w/u8.err" --set "can.joint.R1.eds=$w/u8.eds"
expect_exit2 "rig-plant, 0x6040 UNSIGNED8 where 16 bits are mapped" "$w/u8.err" "$w/u8.eds:$(line_of "$w/u8.eds" 6040 DataType): [6040] DataType=0x0005: node 1: 0x6040:0 (Controlword) is UNSIGNED8, 1 byte, and 2 bytes are mapped: the master maps it in RPDO1 (written by PDO)"
plant "$w/nopdo.err" --set "can.joint.R1.eds=$w/nopdo.eds"
expect_exit2 "rig-plant, 0x6064 not mappable" "$w/nopdo.err" "$w/nopdo.eds:$(line_of "$w/nopdo.eds" 6064 PDOMapping): [6064] PDOMapping=0: node 1: 0x6064:0 (Position actual value) may not be mapped to a PDO: the master maps it in TPDO1 (read by PDO)"
plant "$w/missing.err" --set "can.joint.R1.eds=$w/missing.eds"
expect_exit2 "rig-plant, no 0x1006" "$w/missing.err" "$w/missing.eds:$(line_of "$w/missing.eds" OptionalObjects ''): [OptionalObjects]: node 1: 0x1006:0 (communication cycle period): not in the EDS: the master writes it by SDO (0x3E8)"
drop_object "$w/real.eds" 2100   # a real drive's: no lockstep object
plant "$w/real.err" --set "can.joint.R1.eds=$w/real.eds"
check "rig-plant in real time with a drive without 0x2100: past the check (exit $rc)" test $rc = 1
plant "$w/real.err" --lockstep --set "can.joint.R1.eds=$w/real.eds"
expect_exit2 "rig-plant --lockstep, no 0x2100 (a real drive)" "$w/real.err" "$w/real.eds:$(line_of "$w/real.eds" ManufacturerObjects ''): [ManufacturerObjects]: node 1: 0x2100:0 (manufacturer-specific object): not in the EDS: the master writes it by SDO (1) (--lockstep needs rig-candrive's lockstep object 0x2100: a real drive runs in real time)"
plant "$w/malformed.err" --set "can.joint.R1.eds=$w/malformed.eds"
expect_exit2 "rig-plant, a malformed line" "$w/malformed.err" "can.joint.R1.eds: $w/malformed.eds:$(line_of "$drive" 1017 DataType): DataType 0x0006: neither [SECTION] nor KEY=VALUE"
plant "$w/type.err" --set "can.joint.R1.eds=$w/type.eds"
expect_exit2 "rig-plant, an unknown data type" "$w/type.err" "$w/type.eds:$(line_of "$w/type.eds" 1017 DataType): [1017] DataType=0x0042: not a data type of CiA 301"
plant "$w/none.err" --set "can.joint.R1.eds=$w/none.eds"
expect_exit2 "rig-plant, no such file (the config engine's error)" "$w/none.err" "--set: can.joint.R1.eds = $w/none.eds: value names no readable file ($w/none.eds: No such file or directory)"

# --- rig-candrive ---------------------------------------------------------------------------------
candrive() {   # candrive OUT ARGS...
  local out=$1; shift
  timeout 60 "$bin/rig-candrive" --config "$here/config/probe-r1.yaml" --iface hilrig-none "${speed[@]}" "$@" \
    > /dev/null 2> "$out"
  rc=$?
}
candrive "$w/cd-good.err"
check "rig-candrive with the shipped EDS: past the check to its socket (exit $rc)" \
  test $rc = 1 -a -n "$(grep 'CAN interface hilrig-none' "$w/cd-good.err")"
candrive "$w/cd-ro.err" --eds "$w/ro.eds"
expect_exit2 "rig-candrive --eds, 0x6060 read-only" "$w/cd-ro.err" "rig-candrive: --eds: $w/ro.eds:$(line_of "$w/ro.eds" 6060 AccessType): [6060] AccessType=ro: node 1: 0x6060:0 (Modes of operation): the node's dictionary has it read-write"
edit "$w/cob.eds" 1400sub1 'DefaultValue=$NODEID+0x200' 'DefaultValue=$NODEID+0x300'
candrive "$w/cd-cob.err" --set "can.joint.R1.eds=$w/cob.eds"
expect_exit2 "rig-candrive, an RPDO COB-ID it does not have" "$w/cd-cob.err" "rig-candrive: can.joint.R1.eds: $w/cob.eds:$(line_of "$w/cob.eds" 1400sub1 DefaultValue): [1400sub1] DefaultValue=\$NODEID+0x300: node 1: 0x1400:1 (RPDO1 communication parameter / COB-ID used by RPDO): the node's dictionary holds 513 (0x201)"
candrive "$w/cd-missing.err" --eds "$w/missing.eds"
expect_exit2 "rig-candrive, an object of its dictionary not in the EDS" "$w/cd-missing.err" "$w/missing.eds:$(line_of "$w/missing.eds" OptionalObjects ''): [OptionalObjects]: node 1: 0x1006:0 (communication cycle period): in the node's dictionary, not in the EDS"
finish
