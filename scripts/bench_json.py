"""bench_json.py - a make bench section's figures: written to build/bench/NAME.json, and under KEY in
build/bench/bench.json when that exists (bench.sh's own sections write it first). Imported by the
sections' scripts (scripts/bench-scale.sh, scripts/bench-can.sh, scripts/bench-can-rt.sh) from their
Python, and cyclictest's histogram read once for all of them."""
import json
import os


def _write(path, data):
    with open(path, "w") as f:
        json.dump(data, f, indent=2)
        f.write("\n")


def save(out, name, key, data):
    _write(f"{out}/{name}.json", data)
    path = f"{out}/bench.json"
    merged = os.path.exists(path)
    if merged:
        bench = json.load(open(path))
        bench[key] = data
        _write(path, bench)
    print(f"bench: wrote {out}/{name}.json" + (f" and its '{key}' key in {path}" if merged else ""))


def cyclictest(path):
    """Quantiles from cyclictest's 1 us histogram (None: no file, or empty), with the rule of
    lib/core/timing.c: the bin holding the ceil(q*n)-th sample, capped by the exact max. Overflows
    count as >= max; late_over_500_us: the wake-ups over half a 1 ms period late."""
    try:
        lines = open(path).read().splitlines()
    except OSError:
        return None
    bins, overflow, mx = [], 0, None
    for l in lines:
        if l.startswith("# Max Latencies:"):
            mx = int(l.split(":")[1].split()[0])
        elif l.startswith("# Histogram Overflows:"):
            overflow = int(l.split(":")[1].split()[0])
        elif l and not l.startswith("#"):
            f = l.split()
            bins.append((int(f[0]), int(f[1])))
    n = sum(c for _, c in bins) + overflow
    if n == 0 or mx is None:
        return None
    def q(p):
        rank, seen = max(1, int(p * n + 0.999999)), 0
        for b, c in bins:
            seen += c
            if seen >= rank:
                return min(b, mx)
        return mx
    late = lambda us: sum(c for b, c in bins if b > us) + overflow   # overflows lie beyond every bin
    return {"count": n, "p50": q(0.5), "p99": q(0.99), "p999": q(0.999), "max": mx,
            "overflows": overflow, "late_over_500_us": late(500)}
