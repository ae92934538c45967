#!/usr/bin/env python3
"""Two trees' lockstep runs compared state by state in every field of the older RIG_STATE: for a
change of the message types, where the state digests (over the encoding) must change but the
states must not. Each tree decodes its own states with its own generated Python types.

  scripts/compare-states.py OLD_RUNS NEW_RUNS OLD_REPO/build/gen/python NEW_REPO/build/gen/python

OLD_RUNS and NEW_RUNS hold one folder a run, each with the plant's states.lcm (scripts/digests.sh
--keep DIR leaves them there). Prints a line a run; exit 0 when every run is identical."""
import importlib, os, struct, sys
old_dir, new_dir, old_gen, new_gen = sys.argv[1:5]
def load(gen):
    for m in [k for k in sys.modules if k == "rig" or k.startswith("rig.")]: del sys.modules[m]
    sys.path.insert(0, gen); mod = importlib.import_module("rig.state_t"); sys.path.pop(0)
    return mod.state_t
Old, New = load(old_gen), load(new_gen)
def states(path, T):
    blob, at, out = open(path, "rb").read(), 0, []
    while at + 28 <= len(blob):
        _, _, _, clen, dlen = struct.unpack_from(">IqqII", blob, at)
        out.append(T.decode(blob[at + 28 + clen:at + 28 + clen + dlen])); at += 28 + clen + dlen
    return out
fields = [f for f in Old.__slots__]
allsame = True
for name in sorted(os.listdir(old_dir)):
    p = f"{old_dir}/{name}/states.lcm"
    if not os.path.exists(p): continue
    a, b = states(p, Old), states(f"{new_dir}/{name}/states.lcm", New)
    diff = [(i, f) for i, (x, y) in enumerate(zip(a, b)) for f in fields if repr(getattr(x, f)) != repr(getattr(y, f))]
    same = len(a) == len(b) and not diff
    allsame &= same
    print(f"{name}: {len(a)} / {len(b)} states, {len(fields)} fields: {'identical' if same else diff[:3]}")
print("ALL IDENTICAL" if allsame else "DIFFERENT")
sys.exit(not allsame)
