#!/usr/bin/env bash
# vcan.sh's every check on the CAN bus that needs no kernel CAN: frames over UDP multicast in
# python-can's udp_multicast format (docs/can.md), natively on this host at the rig's 1 kHz, the
# group on this host only (ttl=0).
port=$((7897 + ${HILRIG_TEST_PORT_OFFSET:-0}))
exec bash "$(dirname "$0")/vcan.sh" --bus "udpmc://239.74.163.2:$port?ttl=0"
