"""The python-can arguments of a rig CAN bus name (lib/canopen/co_socket.h): a SocketCAN interface
("vcan0") or "udpmc://[GROUP][:PORT][?ttl=N]", python-can's udp_multicast interface (the rig's
defaults are python-can's: 239.74.163.2, 43113, ttl 1). For canopen.Network.connect(**bus_args(B))
and can.Bus(**bus_args(B))."""


def bus_args(bus):
    if not bus.startswith("udpmc://"):
        return {"interface": "socketcan", "channel": bus}
    rest, _, query = bus[len("udpmc://"):].partition("?")
    ttl = int(query[len("ttl="):]) if query.startswith("ttl=") else 1
    group, _, port = rest.partition(":")
    return {"interface": "udp_multicast", "channel": group or "239.74.163.2", "port": int(port or 43113),
            "hop_limit": ttl}
