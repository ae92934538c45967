#!/usr/bin/env python3
"""Independent prediction of the probe axis' step response, for step_prediction.sh.

Reads the effective configuration (`rig-plant --print-config` output) on stdin, and simulates
the linear closed loop with the same discrete gains and no saturation: the DC motor discretised
exactly (zero-order hold, matrix exponential of the augmented system), the cascade written out
from docs/tuning.md (position P(+I) -> joint speed reference; speed PI on the motor shaft).
No code is shared with the rig: this is the reference the rig is held to.

Prints one line: "t5_s=<s> overshoot_pct=<%> then q(t) samples as "t,q" lines, 1 per tick."""
import math
import sys

STEP = math.radians(10.0)
T0 = 0.1          # the demo script's step time
DURATION = 0.9    # up to the scan

def expm(m):
    """Matrix exponential by scaling and squaring of a Taylor series (small dense matrices)."""
    n = len(m)
    norm = max(sum(abs(x) for x in row) for row in m)
    s = max(0, int(math.ceil(math.log2(norm))) + 1) if norm > 0 else 0
    a = [[x / 2 ** s for x in row] for row in m]
    result = [[float(i == j) for j in range(n)] for i in range(n)]
    term = [row[:] for row in result]
    for k in range(1, 30):
        term = [[sum(term[i][l] * a[l][j] for l in range(n)) / k for j in range(n)] for i in range(n)]
        result = [[result[i][j] + term[i][j] for j in range(n)] for i in range(n)]
    for _ in range(s):
        result = [[sum(result[i][l] * result[l][j] for l in range(n)) for j in range(n)] for i in range(n)]
    return result

def main():
    cfg = {}
    for line in sys.stdin:
        key, _, value = line.partition(" = ")
        cfg[key.strip()] = value.strip()
    f = lambda k: float(cfg[k])
    R, L = f("model.motor.resistance"), f("model.motor.inductance")
    ke, kc, J, b = f("model.motor.back_emf"), f("model.motor.torque_constant"), f("model.motor.inertia"), f("model.motor.viscous_friction")
    ratio = -(f("model.transmission.pulley_in") / f("model.transmission.pulley_out")) * f("model.transmission.reducer")
    T = int(cfg["rig.period_us"]) * 1e-6
    kpq, kiq = f("controller.position.kp"), f("controller.position.ki")
    kpw, kiw = f("controller.speed.kp"), f("controller.speed.ki")
    if f("controller.position.kd") != 0:
        sys.exit("predict_step.py: kd != 0 is not modelled here")

    # x = (i, w_m, theta_m); augmented [[A, B], [0, 0]] * T gives (Ad, Bd) exactly
    aug = [[-R / L, -ke / L, 0, 1 / L], [kc / J, -b / J, 0, 0], [0, 1, 0, 0], [0, 0, 0, 0]]
    e = expm([[x * T for x in row] for row in aug])
    ad = [row[:3] for row in e[:3]]
    bd = [row[3] for row in e[:3]]

    x = [0.0, 0.0, 0.0]
    iq = iw = 0.0
    out = []
    for k in range(int(round((T0 + DURATION) / T)) + 1):
        t = k * T
        q, qdot = ratio * x[2], ratio * x[1]
        out.append((t, q))
        ref = STEP if t >= T0 - 1e-12 else 0.0
        e_q = ref - q
        iq += kiq * T * e_q
        w_ref = kpq * e_q + iq                  # joint rad/s
        e_w = w_ref / ratio - qdot / ratio      # motor rad/s
        iw += kiw * T * e_w
        u = kpw * e_w + iw
        x = [sum(ad[i][j] * x[j] for j in range(3)) + bd[i] * u for i in range(3)]

    after = [(t, q) for t, q in out if t >= T0 - 1e-12]
    outside = [i for i, (t, q) in enumerate(after) if abs(q - STEP) > 0.05 * STEP]
    t5 = (after[outside[-1] + 1][0] - T0) if outside else 0.0
    overshoot = max(0.0, max(q for _, q in after) - STEP) / STEP * 100
    print(f"t5_s={t5:.6f} overshoot_pct={overshoot:.6f}")
    for t, q in out:
        print(f"{t:.6f},{q:.17g}")

main()
