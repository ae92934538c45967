"""An independent CANopen peer for rig-candrive: the Python `canopen` package (nobody here wrote it)
reads and writes the virtual drive's object dictionary by SDO (expedited, and segmented: the
identity strings 0x1008/0x1009/0x100A, the scratch domain 0x2110), follows its NMT states and walks
its CiA 402 state machine by SDO. Prints one TAP line per check; exit 0 iff all pass.
    canopen_peer.py BUS NODE      (BUS: vcan0, or udpmc://GROUP:PORT?ttl=N: can_bus.py)"""
import sys
import threading
import time

import canopen
from canopen.objectdictionary import ODVariable, VISIBLE_STRING

from can_bus import bus_args
from tap import check, finish

iface, node_id = sys.argv[1], int(sys.argv[2])


def u(data):
    return int.from_bytes(data, "little", signed=False)


def aborted(fn, code):
    """Runs FN; the SDO abort code it raised (None when it did not)."""
    try:
        fn()
    except canopen.SdoAbortedError as e:
        return e.code
    return None


net = canopen.Network()
net.connect(**bus_args(iface))
od = canopen.ObjectDictionary()   # only 0x1008, for python's own typed access (node.sdo[0x1008].raw)
device_name = ODVariable("Manufacturer device name", 0x1008, 0)
device_name.data_type = VISIBLE_STRING
device_name.access_type = "const"
od.add_object(device_name)
node = canopen.RemoteNode(node_id, od)
node.sdo.RESPONSE_TIMEOUT = 2.0          # the qemu guest is slow
net.add_node(node)
try:
    # NMT: reset communication -> boot-up -> pre-operational (heartbeat)
    # listen before asking: the drive answers within a millisecond, and the guest's python can
    # be slower than that to start waiting (wait_for_bootup would then miss it)
    bootup = threading.Event()
    node.nmt.add_heartbeat_callback(lambda state: state == 0 and bootup.set())   # boot-up: 0x00
    node.nmt.state = "RESET COMMUNICATION"
    booted = bootup.wait(10)
    check(booted, f"NMT reset communication: node {node_id} boots up")
    state = node.nmt.wait_for_heartbeat(5)
    check(state == "PRE-OPERATIONAL", f"heartbeat reports {state} after the boot-up")

    # SDO: identity, mode, heartbeat period, PDO mapping
    dev = u(node.sdo.upload(0x1000, 0))
    check(dev == 0x00020192, f"0x1000 device type 0x{dev:08X} = 0x00020192 (CiA 402 servo)")
    mode = node.sdo.upload(0x6060, 0)[0]
    check(mode == 9, f"0x6060 mode of operation {mode} = 9 (CSV, the rig file's)")
    node.sdo.download(0x6060, 0, bytes([10]))
    back = node.sdo.upload(0x6060, 0)[0], node.sdo.upload(0x6061, 0)[0]
    node.sdo.download(0x6060, 0, bytes([9]))
    check(back == (10, 10), f"0x6060 := 10 (CST) reads back {back[0]}, 0x6061 display {back[1]}")
    node.sdo.download(0x1017, 0, (50).to_bytes(2, "little"))
    hb = u(node.sdo.upload(0x1017, 0))
    t0 = time.monotonic()
    seen = []
    node.nmt.add_heartbeat_callback(lambda st: seen.append(time.monotonic()))
    time.sleep(2.0)
    rate = len(seen) / (time.monotonic() - t0)
    check(hb == 50 and 10 <= rate <= 30, f"0x1017 := 50 ms reads back {hb}; {rate:.1f} heartbeats/s (20 expected, +-10: guest jitter)")
    maps = {(i, s): u(node.sdo.upload(i, s)) for i, s in
            [(0x1600, 0), (0x1600, 1), (0x1600, 2), (0x1A00, 0), (0x1A00, 1), (0x1A00, 2), (0x1A01, 1), (0x1A01, 2),
             (0x1400, 1), (0x1800, 1), (0x1800, 2)]}
    want = {(0x1600, 0): 2, (0x1600, 1): 0x60400010, (0x1600, 2): 0x60FF0020, (0x1A00, 0): 2,
            (0x1A00, 1): 0x60410010, (0x1A00, 2): 0x60640020, (0x1A01, 1): 0x606C0020, (0x1A01, 2): 0x60770010,
            (0x1400, 1): 0x200 + node_id, (0x1800, 1): 0x180 + node_id, (0x1800, 2): 1}
    bad = {k: hex(v) for k, v in maps.items() if want[k] != v}
    check(not bad, f"PDO mapping read by SDO: RPDO1 0x6040+0x60FF, TPDO1 0x6041+0x6064, TPDO2 0x606C+0x6077 "
                   f"(differences: {bad or 'none'})")
    # a mapping change by the CiA 301 procedure (disable, count 0, entries, count, enable), then back
    off = aborted(lambda: node.sdo.download(0x1A01, 0, bytes([0])), None)       # still enabled: refused
    node.sdo.download(0x1801, 1, (0x80000000 | (0x280 + node_id)).to_bytes(4, "little"))
    node.sdo.download(0x1A01, 0, bytes([0]))
    node.sdo.download(0x1A01, 1, (0x606C0020).to_bytes(4, "little"))
    node.sdo.download(0x1A01, 0, bytes([1]))
    one = u(node.sdo.upload(0x1A01, 0))
    node.sdo.download(0x1A01, 0, bytes([0]))
    node.sdo.download(0x1A01, 2, (0x60770010).to_bytes(4, "little"))
    node.sdo.download(0x1A01, 0, bytes([2]))
    node.sdo.download(0x1801, 1, (0x280 + node_id).to_bytes(4, "little"))
    check(off == 0x08000022 and one == 1 and u(node.sdo.upload(0x1A01, 0)) == 2,
          f"mapping of an enabled TPDO refused (abort 0x{off or 0:08X} = 0x08000022), changed once disabled, restored")

    # refusals, with the CiA 301 abort codes
    codes = (aborted(lambda: node.sdo.download(0x6060, 0, bytes([1])), None),
             aborted(lambda: node.sdo.download(0x6041, 0, (0).to_bytes(2, "little")), None),
             aborted(lambda: node.sdo.upload(0x2000, 0), None),
             aborted(lambda: node.sdo.download(0x6060, 0, (9).to_bytes(2, "little")), None))
    check(codes == (0x06090030, 0x06010002, 0x06020000, 0x06070010),
          "refused: 0x6060 := 1 out of range (0x06090030), 0x6041 read-only (0x06010002), 0x2000 no object "
          f"(0x06020000), 2 bytes into a 1-byte object (0x06070010): got {[hex(c or 0) for c in codes]}")

    # segmented SDO: the drive's answers' command bytes, as sent (0x41: segmented upload, size given)
    answers = []
    net.subscribe(0x580 + node_id, lambda cob, data, ts: answers.append(data[0]))
    name = node.sdo.upload(0x1008, 0)
    first = answers[0] if answers else None
    check(name == b"hilrig virtual CiA 402 drive" and first == 0x41 and len(answers) == 1 + 4,
          f"0x1008 by segmented upload: {name!r} (answers {[hex(a) for a in answers]}: 0x41 + size, 4 segments)")
    raw = node.sdo[0x1008].raw
    versions = node.sdo.upload(0x1009, 0), node.sdo.upload(0x100A, 0)
    check(raw == "hilrig virtual CiA 402 drive" and versions == (b"none (virtual device)",
                                                                b"hilrig lib/canopen co_node (unversioned)"),
          f"node.sdo[0x1008].raw (VISIBLE_STRING) {raw!r}; 0x1009 {versions[0]!r}, 0x100A {versions[1]!r}")
    ro = aborted(lambda: node.sdo.download(0x1008, 0, b"another name"), None)
    check(ro == 0x06010002, f"0x1008 is read-only: a segmented download refused (abort 0x{ro or 0:08X} = 0x06010002)")

    # the scratch domain 0x2110 (up to 64 bytes): segmented both ways, expedited for 3 bytes
    pattern = bytes((37 * i + 11) & 0xFF for i in range(64))
    back = {}
    for n in (40, 64, 3, 0):
        node.sdo.download(0x2110, 0, pattern[:n])
        back[n] = node.sdo.upload(0x2110, 0)
    bad = {n: b.hex() for n, b in back.items() if b != pattern[:n]}
    check(not bad, f"0x2110 domain written and read back at 40, 64, 3 (expedited) and 0 bytes (differences: {bad or 'none'})")
    node.sdo.download(0x2110, 0, pattern[:20])
    long = aborted(lambda: node.sdo.download(0x2110, 0, pattern + b"!"), None)
    kept = node.sdo.upload(0x2110, 0)
    check(long == 0x06070012 and kept == pattern[:20],
          f"65 bytes into the 64-byte domain refused (abort 0x{long or 0:08X} = 0x06070012, length too high); "
          f"the 20 bytes before kept ({len(kept)} bytes read back)")

    # NMT start: operational by heartbeat
    node.nmt.state = "OPERATIONAL"
    time.sleep(0.3)
    state = node.nmt.wait_for_heartbeat(5)
    check(state == "OPERATIONAL", f"NMT start: heartbeat reports {state}")

    # CiA 402 by SDO on 0x6040, followed on 0x6041 (mask, value: CiA 402 table 30)
    states = {"Switch on disabled": (0x4F, 0x40), "Ready to switch on": (0x6F, 0x21), "Switched on": (0x6F, 0x23),
              "Operation enabled": (0x6F, 0x27)}

    def walk(controlword, name):
        node.sdo.download(0x6040, 0, controlword.to_bytes(2, "little"))
        mask, value = states[name]
        sw = 0
        for _ in range(50):
            sw = u(node.sdo.upload(0x6041, 0))
            if sw & mask == value:
                return True, sw
            time.sleep(0.02)
        return False, sw

    path = [(0x0000, "Switch on disabled"), (0x0006, "Ready to switch on"), (0x0007, "Switched on"),
            (0x000F, "Operation enabled"), (0x0007, "Switched on"), (0x0006, "Ready to switch on"),
            (0x0000, "Switch on disabled")]
    seen_sw = []
    ok = True
    for cw, name in path:
        good, sw = walk(cw, name)
        seen_sw.append(f"{cw:#06x}->{sw:#06x}")
        ok &= good
    check(ok, "CiA 402 by SDO: disabled -> ready -> switched on -> Operation enabled and back: " + ", ".join(seen_sw))
    node.nmt.state = "PRE-OPERATIONAL"
finally:
    net.disconnect()
finish()
