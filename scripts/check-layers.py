#!/usr/bin/env python3
"""check-layers.py [ROOT]: the include rules of the tree, as TAP lines ("ok - ..." / "not ok - ...").

lib/ is in layers, each a folder; a file may include its own layer and those below it:
    core      bus, tick, timing, messages, config, the log reader, errors, capacities
    sim       models (sim/models), integration, scenario, measurement, linear algebra
    canopen   the CANopen objects, master and node
    rig       the rig file, the CAN unit mapping, the command line
    laws      the controller's laws (the overlay and lawbench link them too)
A process folder (plant, controller, teleop) or a tool includes lib/ and its own folder, never
another process's; tests may include anything. Every quoted include that names a folder must
resolve, and the include graph has no cycle. Exit status 1 when a rule is broken.
"""
import os
import re
import sys

ALLOWED = {
    "core": {"core"},
    "sim": {"core", "sim"},
    "canopen": {"core", "canopen"},
    "rig": {"core", "sim", "canopen", "rig"},
    "laws": {"core", "sim", "rig", "laws"},
}
PROCESSES = ("plant", "controller", "teleop")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def sources(root):
    for top in ("lib", "plant", "controller", "teleop", "tools", "tests"):
        for d, _, files in os.walk(os.path.join(root, top)):
            for f in files:
                if f.endswith((".c", ".h", ".cc", ".hh")):
                    yield os.path.relpath(os.path.join(d, f), root)


def resolve(root, path, name):
    """The repository path an include names, or None (a generated LCM type, a system header)."""
    for base in (os.path.dirname(path), "lib", ".", "tools"):
        cand = os.path.normpath(os.path.join(base, name))
        if os.path.isfile(os.path.join(root, cand)):
            return cand
    return None


def layer(path):
    parts = path.split(os.sep)
    return parts[1] if parts[0] == "lib" and len(parts) > 2 else None


def main(root):
    broken = []
    graph = {}
    files = sorted(sources(root))
    for path in files:
        text = open(os.path.join(root, path), encoding="utf-8", errors="replace").read()
        graph[path] = []
        for name in INCLUDE.findall(text):
            target = resolve(root, path, name)
            if target is None:
                if "/" in name:
                    broken.append(f"{path}: #include \"{name}\" names no file in the tree")
                continue
            graph[path].append(target)
            top, target_top = path.split(os.sep)[0], target.split(os.sep)[0]
            if top == "lib":
                here, there = layer(path), layer(target)
                if here not in ALLOWED:
                    broken.append(f"{path}: lib/ files live in a layer folder ({', '.join(ALLOWED)})")
                elif there not in ALLOWED[here]:
                    broken.append(f"{path}: layer {here} includes {target} (layer {there or target_top}); "
                                  f"{here} may include {', '.join(sorted(ALLOWED[here]))}")
                elif name != os.path.relpath(target, "lib"):
                    broken.append(f"{path}: #include \"{name}\" should name its folder: "
                                  f"\"{os.path.relpath(target, 'lib')}\"")
            elif top in PROCESSES or top == "tools":
                own = os.path.dirname(path)
                if target_top != "lib" and not (target.startswith(own + os.sep) or target_top == "tools"
                                                 and top == "tools" and os.path.dirname(target) == "tools"):
                    broken.append(f"{path}: includes {target}, outside lib/ and its own folder")
                elif target_top == "lib" and name != os.path.relpath(target, "lib"):
                    broken.append(f"{path}: #include \"{name}\" should name its folder: "
                                  f"\"{os.path.relpath(target, 'lib')}\"")
    print(f"# {len(files)} files, {sum(map(len, graph.values()))} includes within the tree")
    for b in broken:
        print(f"# {b}")
    print(("ok" if not broken else "not ok") + f" - includes follow the layers ({len(broken)} broken)")

    cycles = []
    state = {}

    def visit(node, stack):
        state[node] = 1
        stack.append(node)
        for nxt in graph.get(node, ()):
            if state.get(nxt) == 1:
                cycles.append(stack[stack.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, stack)
        stack.pop()
        state[node] = 2

    for node in graph:
        if node not in state:
            visit(node, [])
    for c in cycles:
        print("# include cycle: " + " -> ".join(c))
    print(("ok" if not cycles else "not ok") + f" - no include cycle ({len(cycles)} found)")
    return 1 if broken or cycles else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..")))
