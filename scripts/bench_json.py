"""bench_json.py - a make bench section's figures: written to build/bench/NAME.json, and under KEY in
build/bench/bench.json when that exists (bench.sh's own sections write it first). Imported by the
sections' scripts (scripts/bench-scale.sh, scripts/bench-can.sh) from their Python."""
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
