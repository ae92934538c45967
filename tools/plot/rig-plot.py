#!/usr/bin/env python3
"""rig-plot: PNG plots of one run, from its LCM logs.

    build/venv/bin/python tools/plot/rig-plot.py RUN_DIR --config config/flexarm.yaml [--set K=V]...
                                                 [--out DIR] [--limit U] [--prefix P]

RUN_DIR is what scripts/launch.sh writes: log.lcm (lcm-logger: every channel, with the logger's
receive times), states.lcm (lockstep: every state, written by the plant) and controller.json.
States come from states.lcm when it is there (lossless), else from log.lcm. Writes to DIR
(default RUN_DIR/plots):

  tracking.png   each joint's position and target (and q_alpha for the alpha law), and the error
  actuation.png  what the actuators held (RIG_STATE.applied) and what the controller asked
                 (RIG_COMMAND), with the configured limits
  strain.png     the strain gauges, microstrain
  force.png      the force sensors, N
  orientation.png  a probe run (RIG_PROBE_TARGET in the log): the expert's and the robot's ZXZ
                 angles; the rotation error against the held target (the old figure) and, thin,
                 against the expert's motion; the joints' acceleration PSD with the 0.1-10 Hz and
                 90-110 Hz bands shaded (both from rig-scansummary --series --spectrum)
  timing.png     histogram of state -> command latency per tick as lcm-logger received them,
                 with the controller's own percentiles (controller.json: RIG_STATUS carries p50,
                 p99, p99.9 and max, not its histogram)

The configuration in effect (after --set) comes from `rig-controller --print-config`, the force
names from `rig-modal`. Reads logs with the generated Python types (build/gen/python) and its own
reader of the LCM log format; needs only matplotlib and numpy. Exit 0 ok, 1 bad input, 2 usage.
"""
import argparse
import json
import os
import struct
import subprocess
import sys
import tempfile

# From a source tree (tools/plot/) or installed (PREFIX/bin/rig-plot, the types in
# PREFIX/share/hilrig/python, the programs beside it).
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))
if os.path.isdir(os.path.join(ROOT, "build", "gen", "python")):
    BIN, TYPES = os.path.join(ROOT, "build", "bin"), os.path.join(ROOT, "build", "gen", "python")
else:
    BIN, TYPES = HERE, os.path.join(HERE, "..", "share", "hilrig", "python")
BIN = os.environ.get("HILRIG_BIN", BIN)
sys.path.insert(0, TYPES)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PROGRAM = "rig-plot"
SYNC = 0xEDA1DA01
HEADER = struct.Struct(">IqqII")   # sync, event number, timestamp (us), channel length, data length


def die(msg, code=1):
    print(f"{PROGRAM}: {msg}", file=sys.stderr)
    sys.exit(code)


def read_log(path):
    """(timestamp_us, channel, data) of every event of an LCM log file."""
    try:
        with open(path, "rb") as f:
            blob = f.read()
    except OSError as e:
        die(f"{path}: {e.strerror}")
    events, at = [], 0
    while at + HEADER.size <= len(blob):
        sync, _, stamp, clen, dlen = HEADER.unpack_from(blob, at)
        if sync != SYNC:
            die(f"{path}: no LCM sync word at byte {at} (not an LCM log, or damaged)")
        end = at + HEADER.size + clen + dlen
        if end > len(blob):
            print(f"{PROGRAM}: {path}: warning: ignored a torn last event", file=sys.stderr)
            break
        channel = blob[at + HEADER.size:at + HEADER.size + clen].decode("utf-8", "replace")
        events.append((stamp, channel, blob[at + HEADER.size + clen:end]))
        at = end
    if not events:
        die(f"{path}: no LCM events (not an LCM log?)")
    return events


def decode_all(events, channel, kind):
    out = []
    for stamp, ch, data in events:
        if ch == channel:
            try:
                out.append((stamp, kind.decode(data)))
            except ValueError as e:
                die(f"{channel}: does not decode as {kind.__name__} ({e}): another version of lcmtypes/?")
    return out


def print_config(config, sets):
    cmd = [os.path.join(BIN, "rig-controller"), "--config", config, "--print-config"]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        die(r.stderr.strip() or f"{' '.join(cmd)} failed", 2)
    cfg = {}
    for line in r.stdout.splitlines():
        key, _, value = line.partition(" = ")
        cfg[key] = value
    for s in sets:   # law.* keys are not printed: take them from --set
        key, _, value = s.partition("=")
        cfg.setdefault(key, value)
    return cfg


def force_names(config, sets):
    cmd = [os.path.join(BIN, "rig-modal"), "--config", config]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, capture_output=True, text=True)
    try:
        return json.loads(r.stdout).get("forces", [])
    except ValueError:
        return []


def limits(cfg, override):
    """[(value, label)] of the actuators' limits the configuration gives."""
    if override is not None:
        return [(override, "--limit")]
    law = cfg.get("controller.law", "")
    found = []
    if law == "cascade":
        found.append((float(cfg["controller.speed.limit"]), "controller.speed.limit (voltage clamp)"))
    if law == "alpha" and float(cfg.get("law.alpha.torque_limit", "0") or 0) > 0:
        found.append((float(cfg["law.alpha.torque_limit"]), "law.alpha.torque_limit"))
    for key, label in (("model.actuator.transient_torque", "transient torque (saturation)"),
                       ("model.actuator.continuous_torque", "continuous torque")):
        if key in cfg:
            found.append((float(cfg[key]), label))
    return found


def states_of(run, events, channel):
    path = os.path.join(run, "states.lcm")
    import rig
    src = decode_all(read_log(path), channel, rig.state_t) if os.path.exists(path) else \
        decode_all(events, channel, rig.state_t)
    seen, out = set(), []
    for _, s in src:      # lockstep republishes a state while it waits: keep the first copy
        if s.seq not in seen:
            seen.add(s.seq)
            out.append(s)
    if len(out) < 2:
        die(f"{run}: fewer than two states on {channel}: nothing to plot")
    return out


def scan_figures(run, config, sets, prefix):
    """rig-scansummary's figures of a probe run: (summary JSON, per-state errors, acceleration PSD),
    or why there are none (a string)."""
    log, states = os.path.join(run, "log.lcm"), os.path.join(run, "states.lcm")
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [os.path.join(BIN, "rig-scansummary"), "--log", log, "--config", config, "--prefix", prefix,
               "--json", os.path.join(tmp, "s.json"), "--series", os.path.join(tmp, "series.csv"),
               "--spectrum", os.path.join(tmp, "spectrum.csv")]
        if os.path.exists(states):
            cmd += ["--states", states]
        for kv in sets:
            cmd += ["--set", kv]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            return (r.stderr.strip().splitlines() or [f"exit {r.returncode}"])[-1]
        with open(os.path.join(tmp, "s.json")) as f:
            summary = json.load(f)
        read = lambda name: np.genfromtxt(os.path.join(tmp, name), delimiter=",", names=True)  # noqa: E731
        return summary, read("series.csv"), read("spectrum.csv")


def save(fig, path):
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main():
    ap = argparse.ArgumentParser(prog=PROGRAM, description=__doc__.split("\n\n")[0])
    ap.add_argument("run", help="run folder (log.lcm, states.lcm, controller.json)")
    ap.add_argument("--config", required=True, help="the rig file the run used")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="as given to the run")
    ap.add_argument("--out", help="folder for the PNGs (default RUN/plots)")
    ap.add_argument("--limit", type=float, help="actuator limit to draw (instead of the configured ones)")
    ap.add_argument("--prefix", default="", help="channel prefix (rig.channel_prefix)")
    a = ap.parse_args()
    import rig

    log_path = os.path.join(a.run, "log.lcm")
    if not os.path.isfile(log_path):
        die(f"{a.run}: no log.lcm (a folder scripts/launch.sh wrote?)")
    cfg = print_config(a.config, a.set)
    events = read_log(log_path)
    ch = lambda name: a.prefix + name  # noqa: E731
    states = states_of(a.run, events, ch("RIG_STATE"))
    t0 = states[0].utime
    t = np.array([(s.utime - t0) * 1e-6 for s in states])
    names = list(states[0].joint_name)
    pos = np.array([s.position for s in states])
    applied = np.array([s.applied for s in states])
    targets = decode_all(events, ch("RIG_JOINT_TARGET"), rig.joint_target_t)
    commands = decode_all(events, ch("RIG_COMMAND"), rig.command_t)
    status = decode_all(events, ch("RIG_STATUS"), rig.status_t)
    out = a.out or os.path.join(a.run, "plots")
    os.makedirs(out, exist_ok=True)
    rig_name = cfg.get("rig.name", "?")
    written = []

    # --- tracking: position vs target, and the error ------------------------------------------
    fig, (ax, ex) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    for j, name in enumerate(names):
        ax.plot(t, pos[:, j], label=f"{name} position")
        if targets:
            tt = np.array([(m.utime - t0) * 1e-6 for _, m in targets])
            tp = np.array([m.position[j] for _, m in targets])
            order = np.argsort(tt, kind="stable")
            ax.step(tt[order], tp[order], where="post", ls="--", label=f"{name} target")
            ex.plot(t, np.interp(t, tt[order], tp[order]) - pos[:, j], label=f"{name}: target - position")
    if status and "q_alpha" in status[0][1].value_name:
        k = status[0][1].value_name.index("q_alpha")
        ts = [(m.utime - t0) * 1e-6 for _, m in status]
        ax.plot(ts, [m.value[k] for _, m in status], ":", label="q_alpha = theta + alpha v(L)/L (what the law tracks)")
    ax.set_ylabel("rad (m)")
    has_probe = any(chn == ch("RIG_PROBE_TARGET") for _, chn, _ in events)
    ax.set_title(f"{rig_name}: joint tracking" + ("" if targets else " (the expert's orientation: orientation.png)"
                                                    if has_probe else " (no targets in the log)"))
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    ex.set_xlabel("time (s)")
    ex.set_ylabel("error, rad (m)")
    ex.grid(alpha=0.3)
    if targets:
        ex.legend(fontsize=8)
    written.append(save(fig, os.path.join(out, "tracking.png")))

    # --- orientation (tele-echography): the expert's probe frame vs the robot's -----------------
    probe = decode_all(events, ch("RIG_PROBE_TARGET"), rig.probe_target_t)
    if probe and states[0].num_aux >= 3:
        tt = np.array([(m.utime - t0) * 1e-6 for _, m in probe])
        order = np.argsort(tt, kind="stable")
        tt = tt[order]
        want = np.array([[m.psi, m.theta, m.phi] for _, m in probe])[order]
        got = np.array([s.aux[:3] for s in states])
        held = np.clip(np.searchsorted(tt, t, side="right") - 1, 0, len(tt) - 1)   # the target in force
        def rot(e):   # ZXZ: R = Rz(psi) Rx(theta) Rz(phi), one per row of E
            p, th, ph = e[:, 0], e[:, 1], e[:, 2]
            cp, sp, ct, st, cf, sf = np.cos(p), np.sin(p), np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
            return np.stack([np.stack([cp * cf - sp * ct * sf, -cp * sf - sp * ct * cf, sp * st], -1),
                             np.stack([sp * cf + cp * ct * sf, -sp * sf + cp * ct * cf, -cp * st], -1),
                             np.stack([st * sf, st * cf, ct], -1)], -2)
        tr = np.einsum("nki,nki->n", rot(want[held]), rot(got))
        err = np.degrees(np.arccos(np.clip((tr - 1) / 2, -1, 1)))
        err[t < tt[0]] = np.nan
        scan = scan_figures(a.run, a.config, a.set, a.prefix)
        fig = plt.figure(figsize=(8, 9.5))
        grid = fig.add_gridspec(3, 1, height_ratios=[2, 1.3, 1.6])
        ax = fig.add_subplot(grid[0])
        ex = fig.add_subplot(grid[1], sharex=ax)
        for i, name in enumerate(("psi", "theta", "phi")):
            line, = ax.plot(t, np.degrees(got[:, i]), label=f"{name} achieved")
            ax.step(tt, np.degrees(want[:, i]), where="post", ls="--", color=line.get_color(), label=f"{name} expert")
        ax.set_ylabel("ZXZ angle (deg)")
        ax.set_title(f"{rig_name}: probe orientation, expert vs robot")
        ax.legend(fontsize=8, ncol=3)
        ax.grid(alpha=0.3)
        if isinstance(scan, str):
            ex.plot(t, err, label="vs the held target")
            ex.set_title(f"(rig-scansummary: {scan})", fontsize=8)
        else:
            summary, series, spectrum = scan
            track, held_old = summary["tracking_deg"], summary["orientation_error_deg"]
            ex.plot(series["t_s"], series["held_error_deg"], color="0.65", lw=1.2,
                    label=f"vs the held target (the old figure: RMS {held_old['rms']:.3f} deg from engagement)")
            ex.plot(series["t_s"], series["expert_error_deg"], color="C3", lw=0.6,
                    label=f"vs the expert's motion ({track['interpolation']}): RMS {track['expert']['rms']:.3f} deg, "
                          f"peak {track['expert']['max']:.3f} deg from {track['from_s']:.2f} s")
            ex.axvline(track["from_s"], color="k", ls=":", lw=0.8)
        ex.set_xlabel("time (s)")
        ex.set_ylabel("rotation error (deg)")
        ex.legend(fontsize=7, loc="upper right")
        ex.grid(alpha=0.3)
        sx = fig.add_subplot(grid[2])
        if not isinstance(scan, str):
            acc = summary["acceleration_spectrum"]
            lo, hi = acc["low_band_hz"], acc["high_band_hz"]
            sx.axvspan(*lo, color="C2", alpha=0.08, label=f"{lo[0]:g}-{lo[1]:g} Hz (the intended motion)")
            sx.axvspan(*hi, color="C3", alpha=0.2, label=f"{hi[0]:g}-{hi[1]:g} Hz (the 100 Hz stream)")
            ratio = {j["name"]: j["ratio"] for j in acc["joints"]}
            keep = spectrum["hz"] >= lo[0]
            for name in spectrum.dtype.names[1:]:
                if not name.startswith("R"):   # T is prismatic: another unit, another scale
                    continue
                psd = np.where(spectrum[name][keep] > 0, spectrum[name][keep], np.nan)
                sx.loglog(spectrum["hz"][keep], psd, lw=0.7,
                          label=f"{name}: 90-110 Hz / 0.1-10 Hz {ratio[name]:.3g}x" if ratio[name] is not None else name)
            sx.set_title(f"joint acceleration from {track['from_s']:.2f} s: PSD ({acc['window']} window, "
                         f"{acc['samples']} samples, FFT {acc['fft_points']})", fontsize=9)
            sx.legend(fontsize=7, loc="lower left")
        sx.set_xlabel("frequency (Hz)")
        sx.set_ylabel("(rad/s^2)^2 / Hz")
        sx.grid(alpha=0.3, which="both")
        written.append(save(fig, os.path.join(out, "orientation.png")))

    # --- actuation with its limits --------------------------------------------------------------
    fig, ax = plt.subplots(figsize=(8, 4))
    unit = {1: "N m", 2: "V", 3: "A", 4: "rad/s", 5: "rad"}.get(states[-1].applied_mode, "")
    for j, name in enumerate(names):
        if not np.all(np.isnan(applied[:, j])):
            ax.plot(t, applied[:, j], label=f"{name}: applied (RIG_STATE)")
    if commands:
        tc = [(m.utime - t0) * 1e-6 for _, m in commands]
        for j in range(commands[0][1].num_joints):
            ax.plot(tc, [m.value[j] if j < m.num_joints else np.nan for _, m in commands], lw=0.8, alpha=0.7,
                    label=f"{names[j] if j < len(names) else j}: commanded (RIG_COMMAND)")
    lims = limits(cfg, a.limit)
    for k, (v, label) in enumerate(lims):
        for sign in (1, -1):
            ax.axhline(sign * v, color=f"C{3 + k}", ls="--", lw=1, label=f"+-{v:g} {label}" if sign > 0 else None)
    ax.set_title(f"{rig_name}: actuation" + ("" if lims else " (no actuator limit configured)"))
    ax.set_xlabel("time (s)")
    ax.set_ylabel(unit)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    written.append(save(fig, os.path.join(out, "actuation.png")))

    # --- strains ---------------------------------------------------------------------------------
    fig, ax = plt.subplots(figsize=(8, 4))
    ns = states[0].num_strain
    strain = np.array([s.strain for s in states]) * 1e6 if ns else np.zeros((len(t), 0))
    for g in range(ns):
        x = cfg.get(f"model.gauge{g + 1}.position")
        ax.plot(t, strain[:, g], label=f"gauge {g + 1}" + (f" at x = {float(x):.3g} m" if x else ""))
    ax.set_title(f"{rig_name}: strain gauges" + ("" if ns else " (none in this rig)"))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("strain (microstrain)")
    ax.grid(alpha=0.3)
    if ns:
        ax.legend(fontsize=8)
    written.append(save(fig, os.path.join(out, "strain.png")))

    # --- contact / external force ---------------------------------------------------------------
    fig, ax = plt.subplots(figsize=(8, 4))
    nf = states[0].num_force
    fnames = force_names(a.config, a.set)
    force = np.array([s.force for s in states]) if nf else np.zeros((len(t), 0))
    for k in range(nf):
        ax.plot(t, force[:, k], label=fnames[k] if len(fnames) == nf else f"force {k + 1}")
    ax.set_title(f"{rig_name}: force sensors" + ("" if nf else " (none in this rig)"))
    ax.set_xlabel("time (s)")
    ax.set_ylabel("N")
    ax.grid(alpha=0.3)
    if nf:
        ax.legend(fontsize=8)
    written.append(save(fig, os.path.join(out, "force.png")))

    # --- loop timing -----------------------------------------------------------------------------
    fig, ax = plt.subplots(figsize=(8, 4))
    seen = {}
    for stamp, chn, data in events:   # the logger's receive time of each state's first copy
        if chn == ch("RIG_STATE"):
            s = rig.state_t.decode(data)
            seen.setdefault(s.seq, stamp)
    lat = np.array([stamp - seen[m.state_seq] for stamp, m in commands if m.state_seq in seen], dtype=float)
    if lat.size:
        hi = max(np.percentile(lat, 99.9) * 1.2, 50)
        ax.hist(np.clip(lat, 0, hi), bins=100, range=(0, hi), color="C0", alpha=0.8,
                label=f"state -> command, as lcm-logger received them ({lat.size} ticks; "
                      f"max {lat.max():.0f} us, clipped into the last bin)")
        ax.set_yscale("log")
    stats_path = os.path.join(a.run, "controller.json")
    if os.path.exists(stats_path):
        with open(stats_path) as f:
            stats = json.load(f)
        for k, (what, style) in enumerate((("compute", "-"), ("lateness", ":"))):
            q = stats.get(what, {})
            if q.get("count"):
                for n, (p, c) in enumerate((("p50", "C2"), ("p99", "C1"), ("p999", "C3"))):
                    ax.axvline(q[p], color=c, ls=style,
                               label=f"controller's own {what} {p} = {q[p]} us" + (" (max %d)" % q["max"] if n == 2 else ""))
    ax.set_title(f"{rig_name}: controller loop timing")
    ax.set_xlabel("microseconds")
    ax.set_ylabel("ticks")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    written.append(save(fig, os.path.join(out, "timing.png")))

    print(f"{PROGRAM}: {len(written)} plots in {out}: " + ", ".join(os.path.basename(w) for w in written))
    return 0


if __name__ == "__main__":
    sys.exit(main())
