#!/usr/bin/env python3
"""probe-scan.py [--speed S] [--duration T]: an expert's probe scan for config/probe.yaml, as CSV on stdout.

    python3 scripts/probe-scan.py > config/scenarios/probe-scan.csv              (the shipped scan)
    python3 scripts/probe-scan.py --speed 1.8 > config/scenarios/probe-scan-fast.csv

The scan starts at the robot's rest orientation (theta1 = theta3 = 0, theta2 = 90 deg through the
direct model R = Rz(theta1) Rx(alpha) Rz(theta2) Rx(alpha) Rz(theta3), alpha = 22.5 deg), holds it
for 0.5 s, then sweeps psi by +-25 deg (period 6 s / S) and theta by +-8 deg (period 3 s / S), the
sweep's amplitude ramped from 0 to full over 0.5 s .. 1 s; phi stays. Engaged from the start, 3 N
from 2 s, 100 rows a second. S changes the sweep's speed only: the start, the engagement and the
force timeline stay. Speed 1 writes the shipped probe-scan.csv byte for byte.
"""
import argparse
import math

ALPHA = math.radians(22.5)
RATE_HZ = 100
HOLD_S, RAMP_S = 0.5, 0.5        # rest, then the sweep's amplitude ramped in over RAMP_S
PSI_AMP, PSI_PERIOD = math.radians(25), 6.0
THETA_AMP, THETA_PERIOD = math.radians(8), 3.0
FORCE_N, FORCE_FROM_S = 3.0, 2.0


def rest_orientation():
    """ZXZ angles (psi, theta, phi) of Rz(0) Rx(alpha) Rz(pi/2) Rx(alpha) Rz(0)."""
    ca, sa = math.cos(ALPHA), math.sin(ALPHA)
    rx = [[1, 0, 0], [0, ca, -sa], [0, sa, ca]]
    rz90 = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
    mul = lambda a, b: [[sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3)] for i in range(3)]  # noqa: E731
    r = mul(mul(rx, rz90), rx)
    # R = Rz(psi) Rx(theta) Rz(phi): r22 = cos theta, (r02, -r12) ~ (sin psi, cos psi), (r20, r21) ~ (sin phi, cos phi)
    return math.atan2(r[0][2], -r[1][2]), math.acos(r[2][2]), math.atan2(r[2][0], r[2][1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--speed", type=float, default=1.0, help="the sweep's speed, times the shipped scan's (default 1)")
    ap.add_argument("--duration", type=float, default=8.0, help="seconds (default 8)")
    a = ap.parse_args()
    if not a.speed > 0 or not a.duration > 0:
        ap.error("--speed and --duration must be > 0")
    psi0, theta0, phi0 = rest_orientation()
    if a.speed == 1:
        print("# An expert's probe scan for config/probe.yaml (rad, rad, rad, N, 0/1): start at the robot's\n"
              "# rest orientation (theta2 = 90 deg), engage, sweep psi by +-25 deg and theta by +-8 deg over\n"
              "# 6 s, press with 3 N from 2 s. ZXZ angles: R = Rz(psi) Rx(theta) Rz(phi).")
    else:
        print(f"# An expert's probe scan for config/probe.yaml (rad, rad, rad, N, 0/1), probe-scan.csv {a.speed:g} times\n"
              f"# faster (scripts/probe-scan.py --speed {a.speed:g}): start at the robot's rest orientation (theta2 =\n"
              f"# 90 deg), engage, sweep psi by +-25 deg and theta by +-8 deg over {PSI_PERIOD / a.speed:g} s, press with\n"
              f"# 3 N from 2 s. ZXZ angles: R = Rz(psi) Rx(theta) Rz(phi).")
    print("time,psi,theta,phi,force,engage")
    for n in range(int(round(a.duration * RATE_HZ)) + 1):
        t = n / RATE_HZ
        ramp = min(max((t - HOLD_S) / RAMP_S, 0.0), 1.0)
        psi = psi0 + ramp * PSI_AMP * math.sin(2 * math.pi * a.speed * t / PSI_PERIOD)
        theta = theta0 + ramp * THETA_AMP * math.sin(2 * math.pi * a.speed * t / THETA_PERIOD)
        force = FORCE_N if t >= FORCE_FROM_S - 1e-9 else 0.0
        print(f"{t:.2f},{psi:.12f},{theta:.12f},{phi0:.12f},{force:.1f},1")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
