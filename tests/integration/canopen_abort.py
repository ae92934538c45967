"""A drive that breaks off a segmented transfer, for the master's start-up: on python-can's raw
frames (no CANopen stack in between), node NODE boots up after the master's reset communication,
sends its heartbeat, answers the upload of 0x1008 with a segmented response of 28 bytes
(0x41 08 10 00 1C 00 00 00, CiA 301 7.2.4.3.5), then aborts at the first segment request with
0x08000020 (data cannot be transferred or stored).
    canopen_abort.py BUS NODE      runs until SIGTERM; prints what it did on stderr"""
import signal
import sys
import threading

import can

from can_bus import bus_args

bus_name, node = sys.argv[1], int(sys.argv[2])
bus = can.Bus(**bus_args(bus_name))
done = threading.Event()
signal.signal(signal.SIGTERM, lambda *a: done.set())


def send(cob, data):
    bus.send(can.Message(arbitration_id=cob, data=bytes(data), is_extended_id=False))


def heartbeat():
    while not done.wait(0.1):
        send(0x700 + node, [0x7F])   # pre-operational


threading.Thread(target=heartbeat, daemon=True).start()
print(f"canopen_abort: ready on {bus_name}: node {node}", file=sys.stderr, flush=True)
while not done.is_set():
    m = bus.recv(0.1)
    if m is None or m.is_error_frame:
        continue
    d = m.data
    if m.arbitration_id == 0x000 and len(d) == 2 and d[0] in (129, 130) and d[1] in (0, node):
        send(0x700 + node, [0x00])                                   # boot-up
        print("canopen_abort: booted", file=sys.stderr, flush=True)
    elif m.arbitration_id == 0x600 + node and len(d) == 8:
        if d[0] == 0x40 and d[1:4] == bytes([0x08, 0x10, 0x00]):   # initiate upload 0x1008:00
            send(0x580 + node, [0x41, 0x08, 0x10, 0x00, 28, 0, 0, 0])
            print("canopen_abort: 0x1008 upload initiated, 28 bytes", file=sys.stderr, flush=True)
        elif d[0] & 0xE0 == 0x60:                                    # upload segment request
            send(0x580 + node, [0x80, 0x08, 0x10, 0x00, 0x20, 0x00, 0x00, 0x08])
            print("canopen_abort: aborted at the first segment", file=sys.stderr, flush=True)
bus.shutdown()
