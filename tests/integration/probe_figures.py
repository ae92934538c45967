#!/usr/bin/env python3
"""probe_figures.py: issue 17's tracking and spectrum figures of a probe run, computed here, apart
from rig-scansummary, and compared with its --json.

    build/venv/bin/python tests/integration/probe_figures.py --log LOG [--states STATES]
        [--prefix P] [--target-prefix P] [--engage-settle S] [--alpha RAD] [--window rect|hann]
        [--compare SUMMARY.json] [--label TEXT]

Nothing of the C code is called: the LCM log format is read here, the messages decoded with the
types generated from lcmtypes/ (build/gen/python), and the geometry is the seed's (probe.md, the
digest of docs/sources.md's probe) written out with quaternions (rig-scansummary uses matrices):
  - the robot's probe frame R_S = Rz(theta1) Rx(alpha) Rz(theta2) Rx(alpha) Rz(theta3) from the
    states' R1, R2, R3 positions; the expert's frame Rz(psi) Rx(theta) Rz(phi) from each target;
  - the engagement: the first state (at or after the first target) whose held target (the latest
    with utime <= its utime) is engaged and within 5 deg of the robot's frame;
  - the expert's motion between samples k and k+1: Catmull-Rom in the chart at sample k (the
    neighbours' rotation vectors relative to it, the cubic Hermite with tangents
    (p[k+1] - p[k-1]) / (t[k+1] - t[k-1]) and (p[k+2] - p[k]) / (t[k+2] - t[k]), the secant where a
    neighbour is missing), the last sample held after the stream ends;
  - RMS and peak of the angle to the robot's frame over the states from engagement + settle;
    the same against the held target;
  - the joint accelerations: the velocities on a uniform grid at the median step (numpy.interp),
    differenced, the mean removed, windowed, zero-padded to the next power of two, numpy.fft.rfft;
    the one-sided PSD's mean square in 90-110 Hz over that in 0.1-10 Hz, and in 10 Hz to the Nyquist
    frequency over 0.1-10 Hz (bins with both edges included), and peak |a|, |v|.
--compare: every figure against rig-scansummary's JSON, with the tolerances below; exit 1 on any
disagreement (each said on a line), 0 when all agree. The figures are printed as TAP comments.
"""
import argparse
import json
import math
import os
import struct
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "build", "gen", "python"))
import rig  # noqa: E402

SYNC = 0xEDA1DA01
HEADER = struct.Struct(">IqqII")   # sync, event number, timestamp, channel length, data length
ENGAGE = math.radians(5)
LOW, HIGH, BROADBAND_FROM = (0.1, 10.0), (90.0, 110.0), 10.0
# Tolerances. Both sides compute in double precision by different routes (quaternions here,
# matrices there; numpy's FFT there a radix-2 of its own), so they differ by rounding, ~1e-12; the
# JSON prints 9 significant digits, which leaves ~1e-9 relative. A disagreement is a different
# definition (a window, an interpolant, a sample more or less), which moves the figures by far more.
TOL_DEG = 1e-6          # tracking RMS and peak, absolute, degrees
TOL_REL = 1e-6          # spectrum ratios, band RMS, peaks, relative


def events(path):
    with open(path, "rb") as f:
        blob = f.read()
    at = 0
    while at + HEADER.size <= len(blob):
        sync, _, _, clen, dlen = HEADER.unpack_from(blob, at)
        if sync != SYNC:
            sys.exit(f"probe_figures: {path}: no LCM sync word at byte {at}")
        end = at + HEADER.size + clen + dlen
        if end > len(blob):
            break   # a torn last event
        yield blob[at + HEADER.size:at + HEADER.size + clen].decode(), blob[at + HEADER.size + clen:end]
        at = end


# --- quaternions (w, x, y, z), arrays of them on the last axis -------------------------------------
def qmul(a, b):
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], -1)


def qconj(a):
    return a * np.array([1, -1, -1, -1])


def about(axis, angle):
    angle = np.asarray(angle, dtype=float)
    q = np.zeros(angle.shape + (4,))
    q[..., 0] = np.cos(angle / 2)
    q[..., 1 + axis] = np.sin(angle / 2)
    return q


def qlog(q):
    """Rotation vector (axis * angle, angle in [0, pi]) of unit quaternions."""
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    angle = 2 * np.arctan2(s, q[..., 0])
    f = np.where(s > 0, angle / np.where(s > 0, s, 1), 2.0)
    return v * f[..., None]


def qexp(p):
    a = np.linalg.norm(p, axis=-1)
    f = np.where(a > 0, np.sin(a / 2) / np.where(a > 0, a, 1), 0.5)
    return np.concatenate([np.cos(a / 2)[..., None], p * f[..., None]], -1)


def angle_between(a, b):
    d = qmul(qconj(a), b)
    return 2 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def robot_frame(q, alpha):
    """probe.md: R_S = Rz(theta1) Rx(alpha) Rz(theta2) Rx(alpha) Rz(theta3)."""
    qa = about(0, np.full(len(q), alpha))
    return qmul(qmul(qmul(qmul(about(2, q[:, 0]), qa), about(2, q[:, 1])), qa), about(2, q[:, 2]))


def expert_frame(e):
    """ZXZ: Rz(psi) Rx(theta) Rz(phi)."""
    return qmul(qmul(about(2, e[:, 0]), about(0, e[:, 1])), about(2, e[:, 2]))


def catmull_rom(tt, qt, t):
    """The expert's frame at times T between the samples (TT, QT), in the chart at the earlier one."""
    n = len(tt)
    k = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, n - 2)
    after = t >= tt[-1]
    km, kp, kpp = np.maximum(k - 1, 0), k + 1, np.minimum(k + 2, n - 1)
    rel = lambda j: qlog(qmul(qconj(qt[k]), qt[j]))  # noqa: E731
    p1, pm, pp = rel(kp), rel(km), rel(kpp)
    h = tt[kp] - tt[k]
    m0 = np.where((k > 0)[:, None], (p1 - pm) / (tt[kp] - tt[km])[:, None], p1 / h[:, None])
    m1 = np.where((k + 2 < n)[:, None], pp / (tt[kpp] - tt[k])[:, None], p1 / h[:, None])
    u = np.clip((t - tt[k]) / h, 0, 1)[:, None]
    p = (u * (u - 1) ** 2) * h[:, None] * m0 + (u * u * (3 - 2 * u)) * p1 + (u * u * (u - 1)) * h[:, None] * m1
    out = qmul(qt[k], qexp(p))
    out[after] = qt[-1]
    return out


def figures(a):
    chs, cht = a.prefix + "RIG_STATE", (a.target_prefix if a.target_prefix is not None else a.prefix) + "RIG_PROBE_TARGET"
    states = {}
    for ch, data in events(a.states or a.log):
        if ch == chs:
            s = rig.state_t.decode(data)
            states.setdefault(s.seq, s)
    st = sorted(states.values(), key=lambda s: (s.utime, s.seq))
    targets = [(m.utime, i, m) for i, m in
               enumerate(rig.probe_target_t.decode(d) for ch, d in events(a.log) if ch == cht)]
    targets.sort(key=lambda x: (x[0], x[1]))
    dedup = {}
    for u, _, m in targets:   # of targets dated alike the later one stands
        dedup[u] = m
    tg = [dedup[u] for u in sorted(dedup)]
    names = list(st[0].joint_name)
    ridx = [names.index(n) for n in ("R1", "R2", "R3")]
    us = np.array([s.utime for s in st], dtype=np.int64)
    q = np.array([[s.position[j] for j in ridx] for s in st])
    vel = np.array([list(s.velocity) for s in st])
    ut = np.array([m.utime for m in tg], dtype=np.int64)
    tt = (ut - ut[0]) * 1e-6
    ts = (us - ut[0]) * 1e-6
    qt = expert_frame(np.array([[m.psi, m.theta, m.phi] for m in tg]))
    engage = np.array([bool(m.engage) for m in tg])
    qr = robot_frame(q, a.alpha)
    valid = us >= ut[0]
    held = np.clip(np.searchsorted(ut, us, side="right") - 1, 0, len(ut) - 1)
    e_held = angle_between(qt[held], qr)
    gate = valid & engage[held] & (e_held < ENGAGE)
    if not gate.any():
        sys.exit("probe_figures: never engaged")
    engaged = us[np.argmax(gate)]
    win = valid & (us >= engaged + round(a.engage_settle * 1e6))
    e_exp = angle_between(catmull_rom(tt, qt, ts[win]), qr[win])
    out = {"from_s": (engaged - us[0]) * 1e-6 + a.engage_settle, "states": int(win.sum()),
           "expert": {"rms": math.degrees(math.sqrt(np.mean(e_exp ** 2))), "max": math.degrees(e_exp.max())},
           "held": {"rms": math.degrees(math.sqrt(np.mean(e_held[win] ** 2))), "max": math.degrees(e_held[win].max())}}
    # the spectrum over the same states
    i0 = np.argmax(win)
    u, v = us[i0:], vel[i0:]
    period = int(np.sort(np.diff(u))[(len(u) - 2) // 2])   # the median step (the lower middle one)
    grid = u[0] + period * np.arange((u[-1] - u[0]) // period + 1)
    dt = period * 1e-6
    joints = []
    for j, name in enumerate(names):
        vg = np.interp(grid, u, v[:, j])
        acc = np.diff(vg) / dt
        n = len(acc)
        nfft = 1 << (n - 1).bit_length()
        w = np.hanning(n) if a.window == "hann" else np.ones(n)
        X = np.fft.rfft((acc - acc.mean()) * w, nfft)
        psd = np.abs(X) ** 2 * dt / np.sum(w * w)
        psd[1:-1] *= 2   # one-sided: every bin but 0 and NFFT/2 twice
        f = np.fft.rfftfreq(nfft, dt)
        df = 1 / (nfft * dt)
        band = lambda lo, hi: psd[(f >= lo) & (f <= hi)].sum() * df  # noqa: E731
        lo, hi, bb = band(*LOW), band(*HIGH), band(BROADBAND_FROM, 0.5 / dt)
        joints.append({"name": name, "ratio": hi / lo if lo > 0 else None, "low_rms": math.sqrt(lo),
                       "high_rms": math.sqrt(hi), "broadband_ratio": bb / lo if lo > 0 else None,
                       "broadband_rms": math.sqrt(bb), "peak_acceleration": float(np.abs(acc).max()),
                       "peak_velocity": float(np.abs(v[:, j]).max())})
    worst = lambda key: max(joints, key=lambda x: x[key] if x[key] is not None else math.inf)["name"]  # noqa: E731
    spectrum = {"samples": n, "fft_points": nfft, "joints": joints, "worst": worst("ratio"),
                "worst_broadband": worst("broadband_ratio")}
    return out, spectrum


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--log", required=True)
    ap.add_argument("--states")
    ap.add_argument("--prefix", default="")
    ap.add_argument("--target-prefix")
    ap.add_argument("--engage-settle", type=float, default=1.5)
    ap.add_argument("--alpha", type=float, default=math.radians(22.5), help="rad (the seed's: 22.5 deg)")
    ap.add_argument("--window", choices=("rect", "hann"), default="rect")
    ap.add_argument("--compare", help="rig-scansummary's --json of the same logs")
    ap.add_argument("--label", default="")
    a = ap.parse_args()
    track, spec = figures(a)
    label = f"{a.label}: " if a.label else ""
    print(f"# {label}vs the expert's motion from {track['from_s']:.2f} s ({track['states']} states): "
          f"RMS {track['expert']['rms']:.3f} deg, peak {track['expert']['max']:.3f} deg; held: RMS "
          f"{track['held']['rms']:.3f} deg, peak {track['held']['max']:.3f} deg")
    print(f"# {label}acceleration 90-110 Hz / 0.1-10 Hz ({a.window}, {spec['samples']} samples, FFT "
          f"{spec['fft_points']}): " + ", ".join(
              f"{j['name']} {j['ratio']:.3g}x (peak {j['peak_acceleration']:.3g}/s^2, {j['peak_velocity']:.3g}/s)"
              for j in spec["joints"]) + f"; worst {spec['worst']}; above 10 Hz: " +
          ", ".join(f"{j['name']} {j['broadband_ratio']:.3g}x" for j in spec["joints"]))
    if not a.compare:
        return 0
    with open(a.compare) as f:
        c = json.load(f)
    ct, cs = c["tracking_deg"], c["acceleration_spectrum"]
    bad = []

    def close(what, mine, theirs, tol, rel):
        if mine is None or theirs is None:
            ok = mine is None and theirs is None
        else:
            ok = abs(mine - theirs) <= tol * (max(abs(theirs), 1e-300) if rel else 1)
        if not ok:
            bad.append(f"{what}: Python {mine!r}, rig-scansummary {theirs!r} (tolerance {tol:g}{' relative' if rel else ''})")

    close("tracking from_s", track["from_s"], ct["from_s"], 1e-6, False)
    close("tracking states", track["states"], ct["states"], 0, False)
    for k in ("expert", "held"):
        for m in ("rms", "max"):
            close(f"{k} {m} (deg)", track[k][m], ct[k][m], TOL_DEG, False)
    close("spectrum samples", spec["samples"], cs["samples"], 0, False)
    close("spectrum fft_points", spec["fft_points"], cs["fft_points"], 0, False)
    if cs["window"] != a.window:
        bad.append(f"window: Python {a.window}, rig-scansummary {cs['window']}")
    for key in ("worst", "worst_broadband"):
        if spec[key] != cs[key]:
            bad.append(f"{key} joint: Python {spec[key]}, rig-scansummary {cs[key]}")
    theirs = {j["name"]: j for j in cs["joints"]}
    for j in spec["joints"]:
        t = theirs.get(j["name"])
        if t is None:
            bad.append(f"joint {j['name']}: not in rig-scansummary's JSON")
            continue
        for m in ("ratio", "low_rms", "high_rms", "broadband_ratio", "broadband_rms", "peak_acceleration",
                  "peak_velocity"):
            close(f"{j['name']} {m}", j[m], t[m], TOL_REL, True)
    for b in bad:
        print(f"# disagree: {label}{b}")
    n = 8 + 7 * len(spec["joints"])
    print(f"# {label}rig-scansummary and this agree on {n - len(bad)} of {n} figures "
          f"(tracking within {TOL_DEG:g} deg, spectrum within {TOL_REL:g} relative)")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
