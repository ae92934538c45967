"""The EDS parser of lib/canopen (through rig-eds) against the python canopen package's (nobody here
wrote it): for each file, every object and sub-index, object type, data type, access type, PDO
mapping, value (with $NODEID = NODE) and limits must agree, both ways. One TAP line per file; exit
0 iff all agree.
    eds_python.py RIG_EDS NODE FILE..."""
import subprocess
import sys

import canopen
from canopen.objectdictionary import ODArray, ODRecord
from tap import check, finish

rig_eds, node = sys.argv[1], int(sys.argv[2])


def value_text(var, value):
    if value is None:
        return "-"
    if isinstance(value, bytes):
        return value.hex()
    if isinstance(value, bool):
        return str(int(value))
    return str(value)


def python_entries(path):
    """{(index, sub or '-'): fields} as rig-eds prints them."""
    od = canopen.import_od(path, node_id=node)
    out = {}

    def var_line(index, sub, var):
        value = var.value if getattr(var, "value", None) is not None else var.default
        return ("0x7", f"0x{var.data_type:04X}", var.access_type, str(int(var.pdo_mappable)),
                value_text(var, value), value_text(var, var.min), value_text(var, var.max), var.name)

    for obj in od.values():
        if isinstance(obj, (ODArray, ODRecord)):
            out[(obj.index, "-")] = ("0x8" if isinstance(obj, ODArray) else "0x9", "-", "-", "-", "-", "-", "-",
                                     obj.name)
            for sub, var in obj.subindices.items():
                out[(obj.index, str(sub))] = var_line(obj.index, sub, var)
        else:
            out[(obj.index, "0")] = var_line(obj.index, 0, obj)
    return out


def c_entries(path):
    text = subprocess.run([rig_eds, "--node", str(node), path], check=True, capture_output=True, text=True).stdout
    out = {}
    for line in text.splitlines():
        f = line.split("\t")
        out[(int(f[0], 16), f[1])] = tuple(f[2:])
    return out


for path in sys.argv[3:]:
    py, c = python_entries(path), c_entries(path)
    diff = []
    for key in sorted(set(py) | set(c), key=lambda k: (k[0], -1 if k[1] == "-" else int(k[1]))):
        a, b = c.get(key), py.get(key)
        if a != b:
            diff.append(f"0x{key[0]:04X}:{key[1]} rig-eds {a} python {b}")
    check(not diff and len(c) > 0, f"{path}: {len(c)} entries, rig-eds and python canopen agree on each "
                                   f"(type, access, PDO mapping, value with $NODEID={node}, limits, name)"
                                   + ("" if not diff else ": " + "; ".join(diff[:5])))
finish()
