"""CiA 402 drives the project did not write, for its CAN master: python canopen's LocalNode (its
SDO server, NMT slave with heartbeat, and PDO maps) built from an EDS, one per node, with a
CSV drive behind each written here: in Operation enabled the actual velocity is the target
(0x60FF -> 0x606C) and the position integrates it over the SYNC period the master configures
(0x1006), else both hold still; the CiA 402 state machine follows the controlword from the RPDO.
The application's part is what CiA 301 leaves to it: the boot-up after a reset (python canopen's
NMT slave changes state on a command but says nothing), PRE-OPERATIONAL after it (which starts
canopen's heartbeat at 0x1017), and at each SYNC the TPDOs of the maps the master configured.

    canopen_drive.py BUS EDS NODE... [--stats FILE]
Runs until SIGTERM; then writes FILE (JSON): per node the SDO writes it was given (index:sub ->
value), SYNCs, RPDOs, TPDOs sent, NMT states seen, CiA 402 states passed."""
import json
import signal
import sys
import threading

import canopen

from can_bus import bus_args

args = sys.argv[1:]
stats_path = None
if "--stats" in args:
    i = args.index("--stats")
    stats_path = args[i + 1]
    del args[i:i + 2]
bus, eds, node_ids = args[0], args[1], [int(x) for x in args[2:]]

# CiA 402 (table 30): statusword of each state; the controlword's command bits (mask, value)
SOD, RTSO, SO, OE, FAULT = "Switch on disabled", "Ready to switch on", "Switched on", "Operation enabled", "Fault"
STATUSWORD = {SOD: 0x0240, RTSO: 0x0231, SO: 0x0233, OE: 0x0237, FAULT: 0x0218}


def next_state(state, cw):
    shutdown, switch_on, enable = (cw & 0x87) == 0x06, (cw & 0x8F) == 0x07, (cw & 0x8F) == 0x0F
    disable_voltage, quick_stop = (cw & 0x82) == 0x00, (cw & 0x86) == 0x02
    if state == FAULT:
        return SOD if cw & 0x80 else FAULT
    if disable_voltage or quick_stop:
        return SOD
    if state == SOD:
        return RTSO if shutdown else SOD
    if state == RTSO:
        return SO if switch_on else OE if enable else RTSO
    if state == SO:
        return OE if enable else RTSO if shutdown else SO
    if state == OE:
        return SO if switch_on else RTSO if shutdown else OE
    return state


class Drive:
    def __init__(self, net, node_id):
        self.node = canopen.LocalNode(node_id, canopen.import_od(eds, node_id))
        self.id = node_id
        self.state, self.position = SOD, 0
        self.writes, self.states, self.nmt = {}, [SOD], []
        self.syncs = self.rpdos = self.tpdos = 0
        self.pdo_ready = False
        net.add_node(self.node)
        self.node.add_write_callback(self.on_write)
        net.subscribe(0x000, self.on_nmt)
        self.set(0x6041, 0, STATUSWORD[SOD], 2)

    def get(self, index, sub, signed=False):
        return int.from_bytes(self.node.get_data(index, sub), "little", signed=signed)

    def set(self, index, sub, value, size, signed=False):
        self.node.set_data(index, sub, value.to_bytes(size, "little", signed=signed))

    def on_write(self, index, subindex, od, data):
        self.writes[f"0x{index:04X}:{subindex:02X}"] = int.from_bytes(data, "little")

    def on_nmt(self, can_id, data, timestamp):
        cmd, target = data[0], data[1]
        if target not in (0, self.id):
            return
        if cmd in (129, 130):    # reset node / communication: boot-up, then pre-operational
            self.pdo_ready = False
            self.node.nmt.send_command(130)
            self.node.nmt.state = "PRE-OPERATIONAL"
        elif cmd == 1:           # start: the maps the master wrote by SDO, read from the dictionary
            self.node.tpdo.read(from_od=False)
            self.node.rpdo.read(from_od=False)
            for m in self.node.rpdo.map.values():
                m.add_callback(self.on_rpdo)
            self.pdo_ready = True
        self.nmt.append(self.node.nmt.state)

    def on_rpdo(self, pdo_map):
        for var in pdo_map:
            self.node.set_data(var.index, var.subindex, var.get_data())
        self.rpdos += 1

    def on_sync(self):
        """The cycle that ended, then this SYNC's TPDOs (as a drive samples at the SYNC)."""
        self.syncs += 1
        new = next_state(self.state, self.get(0x6040, 0))
        if new != self.state:
            self.states.append(new)
        self.state = new
        velocity = self.get(0x60FF, 0, signed=True) if self.state == OE else 0
        period_s = self.get(0x1006, 0) * 1e-6
        self.position += round(velocity * period_s)
        self.set(0x6041, 0, STATUSWORD[self.state], 2)
        self.set(0x6064, 0, self.position, 4, signed=True)
        self.set(0x606C, 0, velocity, 4, signed=True)
        if self.node.nmt.state != "OPERATIONAL" or not self.pdo_ready:
            return
        for m in self.node.tpdo.map.values():
            if m.enabled:
                for var in m:
                    var.set_data(self.node.get_data(var.index, var.subindex))
                m.transmit()
                self.tpdos += 1


net = canopen.Network()
net.connect(**bus_args(bus))
drives = [Drive(net, n) for n in node_ids]
lock = threading.Lock()


def on_sync(can_id, data, timestamp):
    with lock:
        for d in drives:
            d.on_sync()


net.subscribe(0x080, on_sync)
for d in drives:   # as after power-on: boot-up, pre-operational
    d.node.nmt.send_command(130)
    d.node.nmt.state = "PRE-OPERATIONAL"
print(f"canopen_drive: ready on {bus}: nodes {node_ids} from {eds}", file=sys.stderr, flush=True)
done = threading.Event()
signal.signal(signal.SIGTERM, lambda *a: done.set())
signal.signal(signal.SIGINT, lambda *a: done.set())
done.wait()
net.disconnect()
if stats_path:
    json.dump({str(d.id): {"writes": d.writes, "syncs": d.syncs, "rpdos": d.rpdos, "tpdos": d.tpdos,
                           "nmt": d.nmt, "states": d.states, "position": d.position} for d in drives},
              open(stats_path, "w"), indent=1)
